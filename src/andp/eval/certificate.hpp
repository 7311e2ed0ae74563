#pragma once
// Stability certificate of a trained ANDP (and of the SEDS and LPV-DS baselines, which have the same form) in
// two parts: (a) the proof from the systems' matrices (stability_proof.hpp) and (b) the numerical check of
// the implementation, RK4 rollouts from random starts (stability_check.hpp). It PASSES exactly when the
// proof's premise holds, the check agrees with it and the check is not vacuous. Convergence times from
// random starts are in convergence_times.hpp.
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "andp/eval/check_starts.hpp"
#include "andp/eval/convergence_times.hpp"
#include "andp/eval/stability_check.hpp"
#include "andp/eval/stability_proof.hpp"
#include "andp/methods/andp/andp_model.hpp"

namespace andp {

// A certificate is refused as vacuous (it would prove nothing) when its radius is below kMinRelativeRadius x
// |x*|_inf (a start box collapsed onto the attractor), when the start box is below kMinBoxToDataScale of the
// data scale the network was normalised on, or when mu, sigma, the step or the horizon leave double's
// normal range (a model with eps = 1e300).
inline constexpr double kMinRelativeRadius = 1e-6;
inline constexpr double kMinBoxToDataScale = 1e-3;
// The numerical check's budget: at most kCheckStepsPerRollout steps per rollout and kCheckStepBudget over
// all its rollouts (about 50 s for 1000 starts of a small state ANDP, at 0.5 us per batched RK4 step).
// Where the horizon needs more (a tiny mu makes the guaranteed time, and with it the horizon, huge; a huge
// sigma the step tiny), the rollouts stop at the budget; starts not within the radius by then make the
// certificate NOT CHECKED (over_budget), never PASSED, instead of an integration of hours.
// StabilityCheckConfig::max_steps, when set, replaces the per-rollout budget.
inline constexpr double kCheckStepsPerRollout = 1e5;
inline constexpr double kCheckStepBudget = 1e8;

struct Certificate {
  MatrixCertificate matrices;
  StabilityCheck empirical;
  // The premise holds, the numerical check agrees with the proof and the check is not vacuous (see
  // kMinRelativeRadius).
  bool passed = false;
  // The rollouts were capped by kCheckStepBudget (or max_steps) short of the horizon and some start had not
  // reached the radius, with no defect seen: neither PASSED nor FAILED; `reason` says what it would need.
  bool over_budget = false;
  std::string reason;  // why it failed (empty when passed)
};

Certificate certify(const std::shared_ptr<const AndpModel>& model, const Mat& data,
                    const StabilityCheckConfig& cfg);
// The same with the rollouts run on `policy`, a field built on `model` -- for an image ANDP, the policy with
// one image fixed (FixedImageField): the matrix part holds for every image, the rollouts test one.
// Throws std::invalid_argument when the policy's controlled_dim differs from the model's.
Certificate certify(const AndpModel& model, VelocityField& policy, const Mat& data,
                    const StabilityCheckConfig& cfg);
// The SEDS certificate: part (a) from certify_matrices(SedsModel), part (b) the same RK4 check.
Certificate certify(const std::shared_ptr<const SedsModel>& model, const Mat& data,
                    const StabilityCheckConfig& cfg);
// The LPV-DS certificate: part (a) from certify_matrices(LpvdsModel), part (b) the same RK4 check.
Certificate certify(const std::shared_ptr<const LpvdsModel>& model, const Mat& data,
                    const StabilityCheckConfig& cfg);
// Fills farthest_start, radius and guaranteed_time of `c` for starts in cfg's box around `data`.
void add_guaranteed_time(MatrixCertificate& c, const Mat& data, const Vec& attractor,
                         const StabilityCheckConfig& cfg);

nlohmann::json to_json(const Certificate& c);
std::string to_text(const Certificate& c);

}  // namespace andp
