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

}  // namespace andp
