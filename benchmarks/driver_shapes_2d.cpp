// 2-D benchmark on synthetic LASA-like shapes: ANDP against the behaviour-cloning baseline and SEDS.
// Each job trains one method on 4 demos of one shape (one seed), scores it on the training demos and on 3
// held-out demos of the same shape, and rolls it out from random starts in a box 3x the data's extent.
#include <CLI/CLI.hpp>
#include <iostream>

#include "andp/data/prepare.hpp"
#include "andp/data/synthetic_shapes.hpp"
#include "andp/eval/certificate.hpp"
#include "andp/eval/evaluation.hpp"
#include "andp/io/method_registry.hpp"
#include "andp/learn/learner.hpp"
#include "andp/methods/lpvds/lpvds.hpp"
#include "andp/methods/seds/seds.hpp"
#include "andp/plot/plot.hpp"
#include "support/driver.hpp"
#include "support/figure_data.hpp"
#include "support/recipe.hpp"
#include "support/saved_models.hpp"

using namespace andp;
using andp::bench::Table;

namespace {

struct Job {
  std::string shape, method;
  int seed;
};

// The seed of run `index` (its demos and its training) from the driver's base seed.
uint64_t run_seed(uint64_t base, int index) { return base + 1000 * static_cast<uint64_t>(index); }

struct Settings {
  std::vector<std::string> shapes;
  // "andp_eps0.01": the same ANDP with a 10x lower floor on its convergence rate, to measure what the
  // default eps_fraction (0.1) buys far from the data and costs on it.
  std::vector<std::string> methods = {"andp", "andp_eps0.01", "bc", "seds", "lpvds"};
  int seeds = 5;  // training seeds per shape (and method): a result must hold on each
  int far_starts = 500;
  double far_horizon = 40.0;  // s: 10x a demo's duration
  LearnerConfig learner;
  TrainerConfig trainer;
  SedsConfig seds;
  LpvdsConfig lpvds;
  int seds_subsample = 2;  // SEDS and LPV-DS fit every 2nd sample, as in the LPV-DS protocol
};

nlohmann::json settings_json(const Settings& s) {
  return {
      {"shapes", s.shapes},
      {"methods", s.methods},
      {"seeds", s.seeds},
      {"far_starts", s.far_starts},
      {"far_horizon_s", s.far_horizon},
      {"learner", nlohmann::json(s.learner)},
      {"trainer", nlohmann::json(s.trainer)},
      {"seds",
       {{"components", s.seds.components}, {"max_evals", s.seds.max_evals}, {"subsample", s.seds_subsample}}},
      {"lpvds", nlohmann::json(s.lpvds)},
      {"demos", {{"train", 4}, {"test", 3}, {"samples", 1000}, {"duration_s", 4.0}}}};
}

nlohmann::json score_json(const EvaluationReport& r) {
  return {
      {"seds_error", r.seds_error}, {"velocity_rmse", r.velocity_rmse},   {"dtw_per_point", r.dtw_per_point},
      {"frechet", r.frechet},       {"final_distance", r.final_distance}, {"converged", r.converged},
      {"demos", r.demos.size()}};
}

double get(const nlohmann::json& j, const char* a, const char* b) { return j.at(a).at(b).get<double>(); }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"2-D benchmark on synthetic shapes: ANDP vs behaviour cloning vs SEDS vs LPV-DS"};
  bench::DriverOptions options;
  return bench::run_driver(argc, argv, app, options, [&](const bench::DriverOptions& o) {
    auto s = std::make_shared<Settings>();
    s->shapes = synthetic_shape_names();
    // The same fits as the LASA and stability-sweep drivers (support/recipe.hpp).
    const bench::Recipe recipe = bench::standard_recipe(o.quick);
    s->learner = recipe.learner;
    s->trainer = recipe.trainer;
    s->seds = recipe.seds;
    s->lpvds = recipe.lpvds;
    if (o.quick) {
      s->shapes = {"angle", "sine"};
      s->seeds = 1;
      s->far_starts = 100;
    }
    auto jobs = std::make_shared<std::vector<Job>>();
    for (const auto& shape : s->shapes)
      for (int seed = 0; seed < s->seeds; ++seed)
        for (const auto& m : s->methods) jobs->push_back({shape, m, seed});

    bench::DriverSpec spec;
    spec.name = "shapes_2d";
    spec.title = "2-D synthetic shapes: ANDP vs behaviour cloning vs SEDS vs LPV-DS";
    spec.config = settings_json(*s);
    spec.num_jobs = static_cast<int>(jobs->size());
    spec.may_shard = true;
    spec.run_job = [s, jobs, &o](int k) {
      const Job& job = (*jobs)[k];
      const uint64_t seed = run_seed(o.seed, job.seed);
      ShapeConfig sc;
      sc.name = job.shape;
      sc.seed = seed;
      VelocityConfig vc;
      const PreparedData data = prepare(make_synthetic_shape(sc), 2, vc);
      const DemoSet& train_set = data.demos;
      const Vec& attractor = data.attractor;
      sc.demos = 3;
      sc.seed = seed + 500;  // held-out demos of the same shape
      DemoSet test_set = make_synthetic_shape(sc);
      estimate_velocities(test_set, 2, vc);

      std::unique_ptr<VelocityField> policy;
      double seconds = 0;
      nlohmann::json extra = nlohmann::json::object();
      Mat lyapunov_factor;  // ANDP: V = |R (x - x*)|^2 with the model's metric R; empty: |x - x*|^2
      // "andp_eps0.01" is the registry's andp with another eps_fraction; SEDS and LPV-DS fit every
      // seds_subsample-th sample, as in the LPV-DS protocol.
      const bool eps_variant = job.method == "andp_eps0.01";
      const Method& method = find_method(eps_variant ? "andp" : job.method);
      bench::Recipe recipe{s->learner, s->trainer, s->seds, s->lpvds};
      MethodConfig mc = bench::method_config(recipe, seed);
      if (eps_variant) mc.learner.eps_fraction = 0.01;
      MethodData md{data.x, data.xdot, attractor, Mat()};
      if (method.name == "seds" || method.name == "lpvds") {
        const int m = static_cast<int>((data.x.cols() + s->seds_subsample - 1) / s->seds_subsample);
        md.x.resize(2, m);
        md.xdot.resize(2, m);
        for (int c = 0; c < m; ++c) {
          md.x.col(c) = data.x.col(c * s->seds_subsample);
          md.xdot.col(c) = data.xdot.col(c * s->seds_subsample);
        }
      }
      const MethodFit fit = method.train(md, mc, nullptr);
      if (bench::saving_models(o)) {
        // <shape>_seed<i>_<method>.json beside the demos it was trained and scored on.
        const std::string stem = job.shape + "_seed" + std::to_string(job.seed);
        nlohmann::json training = bench::method_training(
            method.name, mc, fit.training ? summary_json(*fit.training) : fit.summary, nlohmann::json(vc));
        training["data"] = {{"source", stem + "_train.csv"},
                            {"demos", train_set.demos.size()},
                            {"held_out", stem + "_test.csv"}};
        bench::save_driver_model(
            o, stem + "_" + job.method,
            bench::driver_model_file(fit.model, data.x, train_set.state_names, std::move(training)));
        bench::save_driver_demos(o, stem + "_train", train_set);
        bench::save_driver_demos(o, stem + "_test", test_set);
      }
      policy = fit.model->make_policy();
      seconds = fit.seconds;
      if (const auto andp = std::dynamic_pointer_cast<AndpModel>(fit.model)) {
        const MatrixCertificate mc_cert = certify_matrices(*andp);
        extra = {{"positive_definite", mc_cert.positive_definite},
                 {"mu", mc_cert.mu},
                 {"euler_step_bound", mc_cert.euler_step_bound}};
        lyapunov_factor = andp->metric();
      } else if (const auto lpvds = std::dynamic_pointer_cast<LpvdsModel>(fit.model)) {
        const MatrixCertificate mc_cert = certify_matrices(*lpvds);
        extra = {{"positive_definite", mc_cert.positive_definite},
                 {"mu", mc_cert.mu},
                 {"euler_step_bound", mc_cert.euler_step_bound},
                 {"components", fit.summary.at("components")}};
        lyapunov_factor = mc_cert.metric;  // V = |R (x - x*)|^2, P = R^T R
      } else if (fit.summary.contains("feasible")) {
        extra = {{"feasible", fit.summary.at("feasible")}};
      }
      EvaluationConfig ec;
      const EvaluationReport on_train = evaluate_on_demos(*policy, train_set, attractor, ec);
      const EvaluationReport on_test = evaluate_on_demos(*policy, test_set, attractor, ec);
      StabilityCheckConfig scfg;
      scfg.starts = s->far_starts;
      scfg.horizon = s->far_horizon;
      scfg.dt = 0.01;
      scfg.seed = seed;
      const StabilityCheck far = check_stability(*policy, data.x, attractor, scfg, lyapunov_factor);
      if (job.seed == 0) {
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
        plot::save_png(o.out_dir + "/" + stem + ".png", plot::plot_field(*policy, demos, rollouts, pc));
        bench::write_field_csv(bench::figure_data_path(o.out_dir, stem), *policy, demos, rollouts, pc);
      }
      return nlohmann::json{{"shape", job.shape},
                            {"method", job.method},
                            {"seed", seed},
                            {"train_seconds", seconds},
                            {"train", score_json(on_train)},
                            {"test", score_json(on_test)},
                            {"far", to_json(far)},
                            {"extra", extra}};
    };
    spec.summarize = [s, base_seed = o.seed](const std::vector<nlohmann::json>& records,
                                             const nlohmann::json&, bench::Report& report) {
      report.add_note(
          "Each method learns from 4 synthetic demonstrations (1000 samples, 4 s) of a shape and is scored "
          "on "
          "them (train) and on 3 held-out demonstrations of the same shape (test). Velocity metrics at the "
          "demo "
          "states; DTW/N and Frechet between the rollout from each demo's start and that demo. *far conv.* "
          "is "
          "the fraction of " +
          std::to_string(s->far_starts) + " rollouts (RK4, dt 0.01 s, " +
          bench::format_number(s->far_horizon) +
          " s) from random starts in a box 3x the data's extent that end within 1 % of the extent of the "
          "attractor; *V mono.* the fraction along which V never increased (ANDP: V = |R (x - x*)|^2 with "
          "the "
          "model's learned metric R, the function its guarantee is about; SEDS and BC: |x - x*|^2). Medians "
          "over " +
          std::to_string(s->seeds) +
          " seed(s). s_shape moves away from its goal mid-way, which no quadratic "
          "Lyapunov function (ANDP, SEDS) allows: read its row as the cost of the guarantee.");
      Table per_shape("Per shape (median over seeds)",
                      {"shape", "method", "SEDS err train", "SEDS err test", "DTW/N test", "Frechet test",
                       "demos conv. %", "far conv. %", "V mono. %", "train s"});
      Table overall("All shapes: percentiles (p25 / median / p75) over shapes and seeds",
                    {"method", "SEDS err test", "DTW/N test", "far conv. %", "train s", "runs"});
      for (const auto& method : s->methods) {
        std::vector<double> all_err, all_dtw, all_far, all_time;
        for (const auto& shape : s->shapes) {
          std::vector<double> e_tr, e_te, dtw, fr, conv, far, mono, secs;
          for (const auto& r : records) {
            if (r.at("shape") != shape || r.at("method") != method) continue;
            e_tr.push_back(get(r, "train", "seds_error"));
            e_te.push_back(get(r, "test", "seds_error"));
            dtw.push_back(get(r, "test", "dtw_per_point"));
            fr.push_back(get(r, "test", "frechet"));
            conv.push_back((get(r, "train", "converged") + get(r, "test", "converged")) /
                           (get(r, "train", "demos") + get(r, "test", "demos")));
            far.push_back(100.0 * get(r, "far", "converged") / get(r, "far", "starts"));
            mono.push_back(100.0 * get(r, "far", "monotone") / get(r, "far", "starts"));
            secs.push_back(r.at("train_seconds").get<double>());
          }
          auto med = [](const std::vector<double>& v) { return bench::percentiles_of(v).median; };
          per_shape.add_row({shape, method, med(e_tr), med(e_te), med(dtw), med(fr), 100 * med(conv),
                             med(far), med(mono), med(secs)});
          all_err.insert(all_err.end(), e_te.begin(), e_te.end());
          all_dtw.insert(all_dtw.end(), dtw.begin(), dtw.end());
          all_far.insert(all_far.end(), far.begin(), far.end());
          all_time.insert(all_time.end(), secs.begin(), secs.end());
        }
        overall.add_row({method, bench::percentiles_of(all_err), bench::percentiles_of(all_dtw),
                         bench::percentiles_of(all_far), bench::percentiles_of(all_time),
                         static_cast<long long>(all_err.size())});
      }
      // What CI guards (benchmarks/regression_thresholds.json): the guarantee, per run.
      for (const auto& method : s->methods) {
        double far_min = 1, mono_min = 1, demos_min = 1, pd_min = 1;
        for (const auto& r : records) {
          if (r.at("method") != method) continue;
          far_min = std::min(far_min, get(r, "far", "converged") / get(r, "far", "starts"));
          mono_min = std::min(mono_min, get(r, "far", "monotone") / get(r, "far", "starts"));
          demos_min = std::min(demos_min, (get(r, "train", "converged") + get(r, "test", "converged")) /
                                              (get(r, "train", "demos") + get(r, "test", "demos")));
          if (r.at("extra").contains("positive_definite"))
            pd_min = std::min(pd_min, r.at("extra").at("positive_definite").get<bool>() ? 1.0 : 0.0);
        }
        report.add_metric(method + ".far_converged_fraction_min", far_min);
        report.add_metric(method + ".far_monotone_fraction_min", mono_min);
        report.add_metric(method + ".demo_rollouts_converged_fraction_min", demos_min);
        if (method.rfind("andp", 0) == 0)
          report.add_metric(method + ".certificate_positive_definite_min", pd_min);
      }
      // The spread over seeds: a goal holds only if it holds for every seed.
      Table per_seed(
          "Per seed (its demos and its training): medians over shapes, the worst convergence",
          {"method", "seed", "SEDS err test", "DTW/N test", "min far conv. %", "min demos conv. %"});
      for (const auto& method : s->methods)
        for (int k = 0; k < s->seeds; ++k) {
          const auto seed = static_cast<long long>(run_seed(base_seed, k));
          std::vector<double> err, dtw;
          double far_min = 100, demos_min = 100;
          for (const auto& r : records) {
            if (r.at("method") != method || r.at("seed").get<long long>() != seed) continue;
            err.push_back(get(r, "test", "seds_error"));
            dtw.push_back(get(r, "test", "dtw_per_point"));
            far_min = std::min(far_min, 100.0 * get(r, "far", "converged") / get(r, "far", "starts"));
            demos_min =
                std::min(demos_min, 100.0 * (get(r, "train", "converged") + get(r, "test", "converged")) /
                                        (get(r, "train", "demos") + get(r, "test", "demos")));
          }
          per_seed.add_row({method, seed, bench::percentiles_of(err).median,
                            bench::percentiles_of(dtw).median, far_min, demos_min});
        }
      report.add_table(overall);
      report.add_table(per_shape);
      report.add_table(per_seed);
      for (const auto& method : {"andp", "bc", "seds", "lpvds"})
        report.add_figure("field_" + s->shapes.front() + "_" + method + ".png",
                          s->shapes.front() + ", " + std::string(method) +
                              ": streamlines, held-out demos (blue), rollouts (red)");
    };
    return spec;
  });
}
