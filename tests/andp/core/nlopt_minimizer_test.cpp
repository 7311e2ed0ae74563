// The NLopt wrapper shared by the trainer and SEDS: it minimises, honours its evaluation budget (hard when
// asked), its bounds and a stop requested by the function, and rejects bad settings by name.
#include "andp/core/nlopt_minimizer.hpp"

#include <gtest/gtest.h>

namespace andp {
namespace {

// Rosenbrock in 2-D, minimum 0 at (1, 1).
double rosenbrock(const double* x, double* g) {
  const double a = 1 - x[0], b = x[1] - x[0] * x[0];
  if (g) {
    g[0] = -2 * a - 400 * x[0] * b;
    g[1] = 200 * b;
  }
  return a * a + 100 * b * b;
}

TEST(NloptMinimizer, LbfgsFindsTheRosenbrockMinimum) {
  int calls = 0;
  auto f = [&](const double* x, double* g, bool*) {
    ++calls;
    return rosenbrock(x, g);
  };
  NloptSettings s;
  s.max_evals = 500;
  s.ftol_rel = 1e-14;
  const NloptOutcome out = nlopt_minimize(f, Vec::Constant(2, -1.2), s);
  EXPECT_NEAR(out.x[0], 1.0, 1e-5);
  EXPECT_NEAR(out.x[1], 1.0, 1e-5);
  EXPECT_EQ(out.evaluations, calls);
  EXPECT_FALSE(out.stop_requested);
  EXPECT_EQ(out.stop_reason.rfind("lbfgs: converged", 0), 0u) << out.stop_reason;
}

TEST(NloptMinimizer, HardEvaluationLimitIsNeverExceeded) {
  int calls = 0;
  auto f = [&](const double* x, double* g, bool*) {
    ++calls;
    return rosenbrock(x, g);
  };
  NloptSettings s;
  s.max_evals = 7;
  s.hard_eval_limit = true;
  s.name = "seds";
  const NloptOutcome out = nlopt_minimize(f, Vec::Constant(2, -1.2), s);
  EXPECT_EQ(calls, 7);
  EXPECT_EQ(out.evaluations, 7);
  EXPECT_FALSE(out.stop_requested);
  // NLopt's L-BFGS reports a stop inside its line search as a failure, not as a forced stop.
  EXPECT_EQ(out.stop_reason.rfind("seds", 0), 0u) << out.stop_reason;
}

TEST(NloptMinimizer, StopRequestedByTheFunctionEndsTheRun) {
  int calls = 0;
  auto f = [&](const double* x, double* g, bool* stop) {
    *stop = ++calls >= 3;
    return rosenbrock(x, g);
  };
  NloptSettings s;
  s.max_evals = 1000;
  s.ftol_rel = 1e-14;
  const NloptOutcome out = nlopt_minimize(f, Vec::Constant(2, -1.2), s);
  EXPECT_TRUE(out.stop_requested);
  EXPECT_EQ(out.evaluations, calls);
  // Ended long before the minimum (1, 1), which the same run without the stop reaches.
  EXPECT_TRUE(out.x.allFinite());
  EXPECT_GT((out.x - Vec::Ones(2)).norm(), 0.1);
}

TEST(NloptMinimizer, BoundsAndOtherAlgorithmsAreHonoured) {
  auto f = [](const double* x, double* g, bool*) { return rosenbrock(x, g); };
  NloptSettings s;
  s.algorithm = "LD_MMA";
  s.name = "mma";
  s.max_evals = 400;
  s.ftol_rel = 1e-12;
  s.lower = Vec::Constant(2, -2.0);
  s.upper = Vec::Constant(2, 0.5);  // the unconstrained minimum (1, 1) is outside: the optimum is at x0 = 0.5
  const NloptOutcome out = nlopt_minimize(f, Vec::Constant(2, -1.2), s);
  EXPECT_LE(out.x.maxCoeff(), 0.5);
  EXPECT_NEAR(out.x[0], 0.5, 1e-4);
  EXPECT_NEAR(out.x[1], 0.25, 1e-4);
  EXPECT_EQ(out.stop_reason.rfind("mma: ", 0), 0u);
}

TEST(NloptMinimizer, RejectsBadSettingsByName) {
  auto f = [](const double* x, double* g, bool*) { return rosenbrock(x, g); };
  NloptSettings s;
  s.algorithm = "LD_LBGFS";
  try {
    nlopt_minimize(f, Vec::Zero(2), s);
    FAIL() << "an unknown algorithm must be rejected";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("LD_LBGFS"), std::string::npos);
  }
  s = NloptSettings{};
  s.lower = Vec::Zero(3);
  EXPECT_THROW(nlopt_minimize(f, Vec::Zero(2), s), std::invalid_argument);
  s = NloptSettings{};
  s.max_evals = 0;
  EXPECT_THROW(nlopt_minimize(f, Vec::Zero(2), s), std::invalid_argument);
}

}  // namespace
}  // namespace andp
