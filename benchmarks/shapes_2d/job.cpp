#include "shapes_2d/shapes_2d.hpp"

#include <memory>

#include "andp/data/prepare.hpp"
#include "andp/data/synthetic_shapes.hpp"
#include "andp/io/method_data.hpp"
#include "andp/plot/plot.hpp"
#include "support/figure_data.hpp"
#include "support/recipe.hpp"
#include "support/saved_models.hpp"

namespace andp::bench::shapes_2d {
namespace {

// A job's demos: 4 to train on (velocities estimated, prepared) and 3 held out, of the same shape.
struct Demos {
  PreparedData data;
  DemoSet test_set;
  VelocityConfig velocity;
};

Demos make_demos(const std::string& shape, uint64_t seed) {
  ShapeConfig sc;
  sc.name = shape;
  sc.seed = seed;
  VelocityConfig vc;
  PreparedData data = prepare(make_synthetic_shape(sc), 2, vc);
  sc.demos = 3;
  sc.seed = seed + 500;  // held-out demos of the same shape
  DemoSet test_set = make_synthetic_shape(sc);
  estimate_velocities(test_set, 2, vc);
  return {std::move(data), std::move(test_set), vc};
}

// The registry's method data: every state (with its time, for the DMP), or for SEDS and LPV-DS every
// seds_subsample-th, as in the LPV-DS protocol.
MethodData method_data(const Settings& s, const Method& method, const PreparedData& data) {
  const MethodData all = state_method_data(data);
  if (method.name != "seds" && method.name != "lpvds") return all;
  MethodData md = all;
  const int m = static_cast<int>((data.x.cols() + s.seds_subsample - 1) / s.seds_subsample);
  md.x.resize(2, m);
  md.xdot.resize(2, m);
  md.t.resize(m);
  md.demo_of_sample.resize(m);
  for (int c = 0; c < m; ++c) {
    md.x.col(c) = all.x.col(c * s.seds_subsample);
    md.xdot.col(c) = all.xdot.col(c * s.seds_subsample);
    md.t(c) = all.t(c * s.seds_subsample);
    md.demo_of_sample[c] = all.demo_of_sample[c * s.seds_subsample];
  }
  return md;
}

// --save-models: <shape>_seed<i>_<method>.json beside the demos it was trained and scored on.
void save_fit(const DriverOptions& o, const Job& job, const Method& method, const MethodConfig& mc,
              const MethodFit& fit, const Demos& demos) {
  const std::string stem = job.shape + "_seed" + std::to_string(job.seed);
  const DemoSet& train_set = demos.data.demos;
  nlohmann::json training =
      method_training(method.name, mc, fit.training ? summary_json(*fit.training) : fit.summary,
                      nlohmann::json(demos.velocity));
  training["data"] = {
      {"source", stem + "_train.csv"}, {"demos", train_set.demos.size()}, {"held_out", stem + "_test.csv"}};
  save_driver_model(o, stem + "_" + job.method,
                    driver_model_file(fit.model, demos.data.x, train_set.state_names, std::move(training)));
  save_driver_demos(o, stem + "_train", train_set);
  save_driver_demos(o, stem + "_test", demos.test_set);
}

// The field with the held-out demos and the rollouts from their starts: a picture and its data.
void save_field_figure(const DriverOptions& o, const Job& job, VelocityField& policy, const DemoSet& test_set,
                       const EvaluationReport& on_test) {
  std::vector<Mat> demos, rollouts;
  for (size_t d = 0; d < test_set.demos.size(); ++d) {
    demos.push_back(test_set.demos[d].x);
    rollouts.push_back(on_test.demos[d].rollout);
  }
  plot::FieldPlotConfig pc;
  pc.width = 600;
  pc.height = 540;
  pc.title = job.shape + ": " + job.method + " (held-out demos, rollouts)";
  const std::string stem = "field_" + job.shape + "_" + job.method;
  plot::save_png(o.out_dir + "/" + stem + ".png", plot::plot_field(policy, demos, rollouts, pc));
  write_field_csv(figure_data_path(o.out_dir, stem), policy, demos, rollouts, pc);
}

}  // namespace

nlohmann::json run_job(const Settings& s, const Job& job, const DriverOptions& o) {
  const uint64_t seed = run_seed(o.seed, job.seed);
  const Demos demos = make_demos(job.shape, seed);
  const PreparedData& data = demos.data;
  // "andp_eps0.01" is the registry's andp with another eps_fraction.
  const bool eps_variant = job.method == "andp_eps0.01";
  const Method& method = find_method(eps_variant ? "andp" : job.method);
  MethodConfig mc = method_config(Recipe{s.learner, s.trainer, s.seds, s.lpvds, s.dmp}, seed);
  if (eps_variant) mc.learner.eps_fraction = 0.01;
  const MethodFit fit = method.train(method_data(s, method, data), mc, nullptr);
  if (saving_models(o)) save_fit(o, job, method, mc, fit, demos);
  const std::unique_ptr<VelocityField> policy = fit.model->make_policy();
  Mat lyapunov_factor;  // ANDP: V = |R (x - x*)|^2 with the model's metric R; empty: |x - x*|^2
  const nlohmann::json extra = stability_extras(fit, lyapunov_factor);
  EvaluationConfig ec;
  const EvaluationReport on_train = evaluate_on_demos(*policy, data.demos, data.attractor, ec);
  const EvaluationReport on_test = evaluate_on_demos(*policy, demos.test_set, data.attractor, ec);
  const StabilityCheck far = far_check(s, *policy, data.x, data.attractor, seed, lyapunov_factor);
  // A DMP has no field over the plane to draw.
  if (job.seed == 0 && !dynamic_cast<const LiftedField*>(policy.get()))
    save_field_figure(o, job, *policy, demos.test_set, on_test);
  return nlohmann::json{{"shape", job.shape},
                        {"method", job.method},
                        {"seed", seed},
                        {"train_seconds", fit.seconds},
                        {"train", score_json(on_train)},
                        {"test", score_json(on_test)},
                        {"far", to_json(far)},
                        {"extra", extra}};
}

}  // namespace andp::bench::shapes_2d
