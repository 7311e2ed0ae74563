#include "andp/learn/learner.hpp"

#include <algorithm>
#include <ostream>
#include <sstream>
#include <stdexcept>

namespace andp {
namespace {

void check_data(const Mat& x, const Mat& xdot, const Vec& attractor) {
  if (x.cols() != xdot.cols() || x.cols() < 2)
    throw std::invalid_argument("learner: x and xdot need the same number (>= 2) of samples");
  if (xdot.rows() < 1 || xdot.rows() > x.rows() || attractor.size() != xdot.rows())
    throw std::invalid_argument("learner: xdot has d_c rows (<= state rows) and the attractor d_c entries");
  if (!x.allFinite() || !xdot.allFinite() || !attractor.allFinite())
    throw std::invalid_argument("learner: the data contain NaN or Inf");
}

std::vector<int> layer_sizes(int in, const std::vector<int>& hidden, int out) {
  std::vector<int> layers{in};
  layers.insert(layers.end(), hidden.begin(), hidden.end());
  layers.push_back(out);
  return layers;
}

}  // namespace

CorrectiveSamples add_corrective_samples(const Mat& x, const Mat& xdot, const Vec& attractor, int copies,
                                         double noise, double gain, uint64_t seed) {
  if (copies < 0 || !(noise >= 0) || !(gain >= 0))
    throw std::invalid_argument(
        "learner: corrective_copies, corrective_noise and corrective_gain must be >= 0");
  const int m = static_cast<int>(x.cols()), dc = static_cast<int>(xdot.rows());
  CorrectiveSamples out{Mat(x.rows(), m * (copies + 1)), Mat(dc, m * (copies + 1))};
  out.x.leftCols(m) = x;
  out.xdot.leftCols(m) = xdot;
  if (copies == 0) return out;
  const Vec mean = x.topRows(dc).rowwise().mean();
  const Vec std = (x.topRows(dc).colwise() - mean).array().square().rowwise().mean().sqrt().matrix();
  const double rate = estimate_convergence_rate(x.topRows(dc), xdot, attractor);
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);  // its own stream: the network's init is unchanged
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int c = 1; c <= copies; ++c)
    for (int s = 0; s < m; ++s) {
      const int k = c * m + s;
      out.x.col(k) = x.col(s);
      Vec shift(dc);
      for (int d = 0; d < dc; ++d) shift[d] = noise * std[d] * n01(rng);
      out.x.col(k).head(dc) += shift;
      out.xdot.col(k) = xdot.col(s) - gain * rate * shift;
    }
  return out;
}

SampleTimes sample_times(const DemoSet& set) {
  Eigen::Index m = 0;
  for (const auto& demo : set.demos) m += demo.samples();
  SampleTimes out{Vec(m), std::vector<int>(m)};
  Eigen::Index column = 0;
  for (size_t k = 0; k < set.demos.size(); ++k) {
    const Demonstration& demo = set.demos[k];
    out.t.segment(column, demo.samples()) = demo.t;
    std::fill(out.demo_of_sample.begin() + column, out.demo_of_sample.begin() + column + demo.samples(),
              static_cast<int>(k));
    column += demo.samples();
  }
  return out;
}

Learned<AndpModel> train_andp(const Mat& x, const Mat& xdot, const Vec& attractor, const LearnerConfig& lc,
                              const TrainerConfig& tc, std::ostream* log, const SampleTimes& times) {
  check_data(x, xdot, attractor);
  if (lc.rollout_weight > 0 &&
      (times.t.size() != x.cols() || static_cast<Eigen::Index>(times.demo_of_sample.size()) != x.cols()))
    throw std::invalid_argument(
        "learner: the rollout loss (rollout_weight > 0) needs every sample's time and demo: train from "
        "demonstrations, pass the times and demos with the arrays, or set rollout_weight to 0");
  const int d = static_cast<int>(x.rows()), dc = static_cast<int>(xdot.rows());
  MlpConfig mc;
  mc.layers = layer_sizes(d, lc.hidden, lc.num_systems);
  mc.activation = lc.activation;
  mc.input_radius = lc.input_radius;
  auto mlp = std::make_unique<Mlp>(mc);
  mlp->fit_input_normalization(x);
  AndpConfig ac;
  ac.state_dim = d;
  ac.controlled_dim = dc;
  ac.num_systems = lc.num_systems;
  ac.learned_metric = lc.learned_metric;
  auto model = std::make_shared<AndpModel>(ac, std::move(mlp), attractor);
  if (log) *log << "[andp] " << describe(lc) << "\n";
  const CorrectiveSamples data = add_corrective_samples(x, xdot, attractor, lc.corrective_copies,
                                                        lc.corrective_noise, lc.corrective_gain, lc.seed);
  const Mat xc = data.x.topRows(dc);
  const Mat demo_xc = x.topRows(dc);
  const RolloutDemos demos{demo_xc, x, 0, times.t, times.demo_of_sample};
  RolloutTerm rollout;
  if (lc.rollout_weight > 0) {
    rollout.demos = &demos;
    rollout.config.steps = lc.rollout_steps;
    rollout.config.stride = lc.rollout_stride;
    rollout.config.weight = lc.rollout_weight;
  }
  return fit_andp(model, xc, data.x, data.xdot, lc.eps_fraction, lc.loss_weighting, lc.seed, tc, log, "andp",
                  {lc.direction_weight, lc.relative_weight}, rollout);
}

Learned<AndpModel> fit_andp(std::shared_ptr<AndpModel> model, const Mat& xc, const Mat& net_in,
                            const Mat& xdot, double eps_fraction, const std::string& loss_weighting,
                            uint64_t seed, const TrainerConfig& tc, std::ostream* log, const std::string& tag,
                            const RegressionTerms& terms, const RolloutTerm& rollout) {
  std::mt19937_64 rng(seed);
  model->initialize(estimate_convergence_rate(xc, xdot, model->attractor()), eps_fraction, rng);
  if (log)
    *log << "[" << tag << "] params=" << model->num_params() << " eps=" << model->config().eps << "\n[" << tag
         << "] " << describe(tc) << "\n";
  RegressionObjective objective(*model, xc, net_in, xdot, velocity_dimension_weights(xdot, loss_weighting),
                                kObjectiveChunk, tc.batch_parts, tc.precision);
  objective.set_terms(terms);
  if (!rollout.demos) return train_model(model, objective, tc, log);
  const RolloutDemos& demos = *rollout.demos;
  const Mat centred = demos.xc.colwise() - demos.xc.rowwise().mean();
  RolloutLossObjective with_rollout(objective, *model, demos,
                                    velocity_dimension_weights(centred, loss_weighting), rollout.config);
  return train_model(model, with_rollout, tc, log);
}

Learned<BcModel> train_bc(const Mat& x, const Mat& xdot, const Vec& attractor, const LearnerConfig& lc,
                          const TrainerConfig& tc, std::ostream* log) {
  check_data(x, xdot, attractor);
  const int d = static_cast<int>(x.rows()), dc = static_cast<int>(xdot.rows());
  MlpConfig mc;
  mc.layers = layer_sizes(d, lc.hidden, dc);
  mc.activation = lc.activation;
  auto mlp = std::make_unique<Mlp>(mc);
  mlp->fit_input_normalization(x);
  auto model = std::make_shared<BcModel>(d, dc, std::move(mlp), bc_output_scale(xdot), attractor);
  std::mt19937_64 rng(lc.seed);
  model->initialize(rng);
  if (log)
    *log << "[bc] " << describe(lc) << " params=" << model->num_params() << "\n[bc] " << describe(tc) << "\n";
  const Mat xc = x.topRows(dc);  // not read by BC: its network sees the whole state
  RegressionObjective objective(*model, xc, x, xdot, velocity_dimension_weights(xdot, lc.loss_weighting),
                                kObjectiveChunk, tc.batch_parts, tc.precision);
  return train_model(model, objective, tc, log);
}

}  // namespace andp
