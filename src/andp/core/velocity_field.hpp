#pragma once
// The interface every learned policy of the suite implements (ANDP, behaviour cloning, SEDS, LPV-DS), so that
// rollouts, metrics, plots and experiment drivers work with any of them.
#include "andp/core/types.hpp"

namespace andp {

// A first-order autonomous system xdot_c = f(x) over a state x = [x_c, x_nc].
// evaluate() is the control-loop call: implementations own a preallocated workspace and must not touch the
// heap in it. Not thread-safe: give each thread its own copy.
class VelocityField {
 public:
  virtual ~VelocityField() = default;
  virtual int state_dim() const = 0;       // dimension of the full state x
  virtual int controlled_dim() const = 0;  // d_c: the first d_c entries of x are controlled
  virtual void evaluate(const ConstVecRef& x, VecRef xdot_c) = 0;
  // The point the controlled state converges to, if the field has one (ANDP, SEDS); empty otherwise.
  virtual Vec attractor() const { return Vec(); }
};

// A policy whose state holds more than the demonstrated coordinates (a DMP: its position, scaled velocity,
// phase and start). The first demo_dim() entries of its state are the ones demos record and rollouts are
// compared on; a rollout from a demo state x0 starts at lift(x0); attractor() is the target of those
// entries (demo_dim() values). Its velocity at a demo state is not defined, so the velocity-field metrics
// do not apply to it.
class LiftedField : public VelocityField {
 public:
  virtual int demo_dim() const = 0;
  // state (state_dim() entries) <- the start of a rollout from x0 (demo_dim() entries); no allocation.
  virtual void lift(const ConstVecRef& x0, VecRef state) const = 0;
};

// A field's demo coordinates: demo_dim() of a LiftedField, state_dim() otherwise.
inline int demo_dim(const VelocityField& field) {
  const auto* lifted = dynamic_cast<const LiftedField*>(&field);
  return lifted ? lifted->demo_dim() : field.state_dim();
}

// The state a rollout from demo state x0 starts at: x0, or lift(x0) for a LiftedField. Allocates.
inline Vec rollout_start(const VelocityField& field, const ConstVecRef& x0) {
  const auto* lifted = dynamic_cast<const LiftedField*>(&field);
  if (!lifted) return x0;
  Vec state(field.state_dim());
  lifted->lift(x0, state);
  return state;
}

}  // namespace andp
