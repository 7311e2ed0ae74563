#pragma once
// Rollouts of many starts at once, for the stability check and the convergence times: a d x lanes() matrix
// holds one state per column, and a lane whose start is done takes the next start. Both steppers advance
// the lanes through integrator_update, the update every rollout of the suite uses.
#include "andp/eval/rollout.hpp"
#include "andp/methods/andp/andp_model.hpp"

namespace andp {

// Advances columns [0, n) of a d x lanes() state matrix by one integrator step.
class BatchStepper {
 public:
  virtual ~BatchStepper() = default;
  virtual int lanes() const = 0;
  virtual void step(Mat& x, int n, double h) = 0;
};

// Any field, one lane: integrate_step.
class FieldStepper final : public BatchStepper {
 public:
  FieldStepper(VelocityField& field, Integrator integrator);
  int lanes() const override { return 1; }
  void step(Mat& x, int n, double h) override;

 private:
  VelocityField& field_;
  Integrator integrator_;
  RolloutWorkspace ws_;
};

// The lanes of a state ANDP's batched rollouts: enough that AndpModel::forward runs at its batched speed.
inline constexpr int kAndpLanes = 256;

// A state ANDP, many lanes through the batched AndpModel::forward: the update of integrate_step on
// AndpStatePolicy, several times faster per start. Throws std::invalid_argument for an image ANDP (its
// network does not see the state).
class AndpStepper final : public BatchStepper {
 public:
  AndpStepper(const AndpModel& model, Integrator integrator, int lanes);
  int lanes() const override { return ws_.capacity; }
  void step(Mat& x, int n, double h) override;

 private:
  const AndpModel& model_;
  Integrator integrator_;
  int dc_;
  AndpWorkspace ws_;
  Mat stage_, k1_, k2_, k3_, k4_;
};

}  // namespace andp
