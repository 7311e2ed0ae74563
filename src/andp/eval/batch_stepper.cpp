#include "andp/eval/batch_stepper.hpp"

#include <stdexcept>

namespace andp {

FieldStepper::FieldStepper(VelocityField& field, Integrator integrator)
    : field_(field), integrator_(integrator), ws_(field) {}

void FieldStepper::step(Mat& x, int n, double h) {
  for (int c = 0; c < n; ++c) integrate_step(field_, integrator_, h, x.col(c), ws_);
}

AndpStepper::AndpStepper(const AndpModel& model, Integrator integrator, int lanes)
    : model_(model),
      integrator_(integrator),
      dc_(model.config().controlled_dim),
      ws_(model, lanes),
      stage_(model.config().state_dim, lanes),
      k1_(dc_, lanes),
      k2_(dc_, lanes),
      k3_(dc_, lanes),
      k4_(dc_, lanes) {
  if (model.network().input_dim() != model.config().state_dim)
    throw std::invalid_argument("andp: a state policy needs a network whose input is the full state");
}

void AndpStepper::step(Mat& x, int n, double h) {
  const auto velocity = [this, n](const auto& states, auto& k) {
    model_.forward(states.topRows(dc_), states, ws_);
    k = ws_.velocity.leftCols(n);
  };
  integrator_update(integrator_, h, velocity, x.leftCols(n), stage_.leftCols(n), k1_.leftCols(n),
                    k2_.leftCols(n), k3_.leftCols(n), k4_.leftCols(n));
}

}  // namespace andp
