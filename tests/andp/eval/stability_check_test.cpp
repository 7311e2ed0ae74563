// The numerical check of part (b) (eval/stability_check.hpp): its tolerance and that it catches an
// unstable field. The check as part of the certificate is tested in certificate_test.cpp.
#include "andp/eval/stability_check.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "andp/eval/stability_proof.hpp"

namespace andp {
namespace {

TEST(StabilityCheck, ToleranceIsTheRk4LocalErrorBound) {
  // 2 delta + delta^2 with delta = e^c - (1 + c + c^2/2 + c^3/6 + c^4/24).
  const double c = kStepResolution;
  const double delta = std::exp(c) - (1 + c + c * c / 2 + c * c * c / 6 + c * c * c * c / 24);
  EXPECT_NEAR(v_increase_tolerance(Integrator::kRk4, c), 2 * delta + delta * delta, 1e-12);
  EXPECT_NEAR(v_increase_tolerance(Integrator::kRk4, c), 1.698e-5, 1e-8);
  EXPECT_NEAR(v_increase_tolerance(Integrator::kEuler, 0.1),
              2 * (std::exp(0.1) - 1.1) + std::pow(std::exp(0.1) - 1.1, 2), 1e-14);
  EXPECT_EQ(v_increase_tolerance(Integrator::kRk4, 0.0), 1e-12);  // the rounding floor
}

TEST(StabilityCheck, EmpiricalCheckCatchesAnUnstableField) {
  // A field that pushes away from the attractor: the check must report it, not pass it.
  struct Repeller final : VelocityField {
    int state_dim() const override { return 2; }
    int controlled_dim() const override { return 2; }
    void evaluate(const ConstVecRef& x, VecRef v) override { v = 0.5 * x; }
  } repeller;
  Mat data = Mat::Random(2, 10);
  StabilityCheckConfig cfg;
  cfg.starts = 20;
  cfg.horizon = 5;
  const StabilityCheck e = check_stability(repeller, data, Vec::Zero(2), cfg);
  EXPECT_EQ(e.converged, 0);
  EXPECT_EQ(e.monotone, 0);
  EXPECT_GT(e.worst_v_increase, 0);
}

}  // namespace
}  // namespace andp
