#pragma once
// AdamW (Loshchilov & Hutter): Adam moments with bias correction and weight decay decoupled from the
// gradient, applied where the objective's decay mask is 1. One step per mini-batch gradient; the trainer's
// Adam stage (trainer.cpp) drives it over shuffled mini-batches.
#include <cmath>

#include "andp/core/types.hpp"

namespace andp {

struct AdamSettings {
  double learning_rate = 1e-3;
  double weight_decay = 0;
  double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
};

class AdamW {
 public:
  AdamW(Eigen::Index num_params, const AdamSettings& settings);
  // One update of p from the gradient g at p; mask (1 = decayed) has p's size. Defined here, inlined into
  // the caller: compiled out of line, GCC (-march=native, FMA contraction) rounds the update differently.
  void step(const Vec& g, const Vec& mask, Vec* p) {
    ++step_;
    m_ = s_.beta1 * m_ + (1 - s_.beta1) * g;
    v_ = s_.beta2 * v_ + (1 - s_.beta2) * g.cwiseProduct(g);
    const double c1 = 1 - std::pow(s_.beta1, step_), c2 = 1 - std::pow(s_.beta2, step_);
    p->array() -= s_.learning_rate * ((m_.array() / c1) / ((v_.array() / c2).sqrt() + s_.eps) +
                                      s_.weight_decay * mask.array() * p->array());
  }
  long steps() const { return step_; }

 private:
  AdamSettings s_;
  Vec m_, v_;
  long step_ = 0;
};

}  // namespace andp
