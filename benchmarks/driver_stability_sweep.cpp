// Stability sweep: how often do trained policies of the suite actually reach the target from anywhere
// near the task? ANDP, SEDS and behaviour cloning are trained (support/recipe.hpp) on every synthetic 2-D
// shape (synthetic_shapes.hpp) with several seeds; each model is rolled out from random starts in a box
// three times the demos' extent (check_stability, the same settings for every method), and ANDP models also
// get their analytic certificate (andp::certify: lambda_min(A_i + A_i^T) > 0 and the Euler step bound).
// Per model: fraction converged, fraction with V = |x - x*|^2 never increasing, worst final distance, worst
// V increase; per method: the summary a CI regression check reads from
// results/stability_sweep/stability_sweep.json (table "per method": ANDP must stay at 1.0 converged).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <numeric>

#include "andp/certificate.hpp"
#include "andp/demonstrations.hpp"
#include "andp/synthetic_shapes.hpp"
#include "support/driver.hpp"
#include "support/recipe.hpp"

namespace andp::bench {
namespace {

struct Settings {
  std::vector<std::string> shapes;
  int seeds = 3;
  int demos = 4, samples = 250;
  StabilityCheckConfig check;
  Recipe recipe;
};

nlohmann::json run_job(const Settings& s, uint64_t base_seed, int job) {
  const auto& methods = recipe_methods();
  const int nm = static_cast<int>(methods.size());
  const std::string& method = methods[job % nm];
  const int seed_index = (job / nm) % s.seeds;
  const std::string& shape = s.shapes[job / (nm * s.seeds)];
  const uint64_t seed = base_seed + static_cast<uint64_t>(seed_index);
  ShapeConfig sc;
  sc.name = shape;
  sc.demos = s.demos;
  sc.samples = s.samples;
  sc.seed = seed;  // the demos vary with the seed too
  DemoSet set = make_synthetic_shape(sc);
  const Vec attractor = mean_final_point(set, 2);
  estimate_velocities(set, 2, VelocityConfig{});
  const TrainingData data = stack(set, 2);
  Trained t;
  try {
    t = train_method(method, data.x, data.xdot, attractor, s.recipe, seed);
  } catch (const std::exception& e) {
    // A fit that fails is a result of the sweep, not a reason to lose the other models.
    std::cerr << "[stability_sweep] " << shape << " seed " << seed << " " << method
              << ": fit failed: " << e.what() << "\n";
    return {{"shape", shape}, {"seed", seed}, {"method", method}, {"fit_error", e.what()}};
  }
  StabilityCheckConfig cfg = s.check;
  cfg.seed = seed;
  nlohmann::json rec = {
      {"shape", shape}, {"seed", seed}, {"method", method}, {"train_seconds", t.seconds}, {"fit", t.fit}};
  StabilityCheck check;
  if (t.andp) {
    const Certificate c = certify(t.andp, data.x, cfg);
    check = c.empirical;
    rec["certificate"] = {{"passed", c.passed},
                          {"positive_definite", c.matrices.positive_definite},
                          {"mu", c.matrices.mu},
                          {"sigma", c.matrices.sigma},
                          {"euler_step_bound", c.matrices.euler_step_bound},
                          {"step_within_bound", c.empirical.step_within_bound}};
  } else {
    check = check_stability(*t.policy, data.x, attractor, cfg);
    if (t.seds) rec["seds_max_symmetric_eigenvalue"] = t.seds->max_symmetric_eigenvalues().maxCoeff();
  }
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json("inf"); };
  rec["check"] = {{"starts", check.starts},
                  {"converged", check.converged},
                  {"monotone", check.monotone},
                  {"diverged", check.diverged},
                  {"converged_fraction", static_cast<double>(check.converged) / check.starts},
                  {"monotone_fraction", static_cast<double>(check.monotone) / check.starts},
                  {"worst_final_distance", num(check.worst_final_distance)},
                  {"worst_v_increase", num(check.worst_v_increase)},
                  {"radius", check.radius},
                  {"dt", check.dt},
                  {"horizon", check.horizon},
                  {"seconds", check.seconds}};
  return rec;
}

double as_double(const nlohmann::json& j) {
  return j.is_string() ? std::numeric_limits<double>::infinity() : j.get<double>();
}

void summarize(const Settings& s, const std::vector<nlohmann::json>& records, Report& report) {
  Table per_model("Per model: rollouts from " + std::to_string(s.check.starts) + " random starts in " +
                      format_number(s.check.box_scale, 3) + "x the demos' bounding box",
                  {"shape", "method", "seed", "converged", "monotone V", "diverged", "worst final dist",
                   "radius", "worst V increase", "certificate", "train [s]"});
  for (const auto& r : records) {
    if (r.contains("fit_error")) continue;
    const auto& c = r.at("check");
    std::string cert = "-";
    if (r.contains("certificate")) cert = r.at("certificate").at("passed").get<bool>() ? "passed" : "FAILED";
    per_model.add_row({r.at("shape").get<std::string>(), r.at("method").get<std::string>(),
                       r.at("seed").get<long long>(), c.at("converged_fraction").get<double>(),
                       c.at("monotone_fraction").get<double>(), c.at("diverged").get<long long>(),
                       as_double(c.at("worst_final_distance")), c.at("radius").get<double>(),
                       as_double(c.at("worst_v_increase")), cert, r.at("train_seconds").get<double>()});
  }
  Table per_method("Per method (over shapes and seeds)",
                   {"method", "models", "failed fits", "all starts converged", "min converged fraction",
                    "mean converged fraction", "min monotone fraction", "diverged rollouts",
                    "worst final dist / radius", "worst V increase", "certificates passed"});
  for (const auto& method : recipe_methods()) {
    int models = 0, all_conv = 0, diverged = 0, certs = 0, cert_models = 0, failed = 0;
    double min_conv = 1, sum_conv = 0, min_mono = 1, worst_ratio = 0,
           worst_v = -std::numeric_limits<double>::infinity();
    for (const auto& r : records) {
      if (r.at("method") != method) continue;
      if (r.contains("fit_error")) {
        ++failed;
        continue;
      }
      const auto& c = r.at("check");
      ++models;
      const double conv = c.at("converged_fraction").get<double>();
      all_conv += conv == 1.0;
      min_conv = std::min(min_conv, conv);
      sum_conv += conv;
      min_mono = std::min(min_mono, c.at("monotone_fraction").get<double>());
      diverged += c.at("diverged").get<int>();
      worst_ratio =
          std::max(worst_ratio, as_double(c.at("worst_final_distance")) / c.at("radius").get<double>());
      worst_v = std::max(worst_v, as_double(c.at("worst_v_increase")));
      if (r.contains("certificate")) {
        ++cert_models;
        certs += r.at("certificate").at("passed").get<bool>();
      }
    }
    if (!models && !failed) continue;
    if (!models) min_conv = min_mono = 0;
    // What CI guards (benchmarks/regression_thresholds.json).
    report.add_metric(method + ".min_converged_fraction", min_conv);
    report.add_metric(method + ".min_monotone_fraction", min_mono);
    report.add_metric(method + ".failed_fits", failed);
    if (cert_models) report.add_metric(method + ".certificates_passed_fraction", double(certs) / cert_models);
    per_method.add_row(
        {method, static_cast<long long>(models), static_cast<long long>(failed),
         static_cast<long long>(all_conv), min_conv, models ? sum_conv / models : 0.0, min_mono,
         static_cast<long long>(diverged), worst_ratio, worst_v,
         cert_models ? std::to_string(certs) + "/" + std::to_string(cert_models) : std::string("-")});
  }
  report.add_table(per_method);
  report.add_table(per_model);
  for (const auto& r : records)
    if (r.contains("fit_error"))
      report.add_note("Fit failed: " + r.at("shape").get<std::string>() + ", " +
                      r.at("method").get<std::string>() + ", seed " +
                      std::to_string(r.at("seed").get<long long>()) + ": " +
                      r.at("fit_error").get<std::string>());
  report.add_note(
      "Converged: |x_c - x*| < " + format_number(s.check.converge_fraction, 3) +
      " x the demos' extent at the end of the rollout. Monotone V: V = |x_c - x*|^2 never increased from one "
      "Euler step to the next (what a quadratic Lyapunov function guarantees in continuous time; ANDP's "
      "certificate also guarantees it for Euler steps below its bound). Worst V increase: max over starts "
      "and "
      "steps of (V_k+1 - V_k) / V_0 (<= 0: monotone everywhere). All methods use the same horizon and step. "
      "ANDP: the certificate row says whether every A_i + A_i^T is positive definite and every rollout "
      "converged monotonically. SEDS: every A_k + A_k^T is negative definite by construction, so its field "
      "is "
      "globally stable too. BC has no stability structure.");
}

}  // namespace
}  // namespace andp::bench

int main(int argc, char** argv) {
  using namespace andp;
  using namespace andp::bench;
  CLI::App app{
      "Stability sweep: certificate and rollouts from random starts for ANDP, SEDS and behaviour cloning"};
  DriverOptions options;
  int starts = 0, seeds = 0;
  app.add_option("--starts", starts, "Random starts per model (default 2000; quick 200)")
      ->check(CLI::PositiveNumber);
  app.add_option("--seeds", seeds, "Seeds per shape and method (default 3; quick 1)")
      ->check(CLI::PositiveNumber);
  return run_driver(argc, argv, app, options, [&](const DriverOptions& o) {
    Settings s;
    s.shapes = synthetic_shape_names();
    if (o.quick) s.shapes = {"angle", "s_shape"};  // one monotone, one that a quadratic V cannot follow
    s.seeds = seeds > 0 ? seeds : (o.quick ? 1 : 3);
    s.samples = o.quick ? 150 : 250;
    s.recipe = standard_recipe(o.quick);
    s.check.starts = starts > 0 ? starts : (o.quick ? 200 : 2000);
    s.check.box_scale = 3.0;
    // The same horizon and step for every method: 5x the nominal 4 s demo, RK4 at 10 ms (it follows the
    // continuous flow, so a V increase is the field's, not the integrator's).
    s.check.horizon = 20.0;
    s.check.dt = 0.01;
    s.check.max_steps = 2000;
    DriverSpec spec;
    spec.name = "stability_sweep";
    spec.title = "Stability sweep: rollouts from random starts (3x the demos' extent) and ANDP certificates";
    spec.config = {{"shapes", s.shapes},
                   {"seeds", s.seeds},
                   {"demos", s.demos},
                   {"samples", s.samples},
                   {"methods", recipe_methods()},
                   {"recipe", to_json(s.recipe)},
                   {"check",
                    {{"starts", s.check.starts},
                     {"box_scale", s.check.box_scale},
                     {"horizon", s.check.horizon},
                     {"dt", s.check.dt},
                     {"max_steps", s.check.max_steps},
                     {"converge_fraction", s.check.converge_fraction},
                     {"integrator", s.check.integrator == Integrator::kRk4 ? "rk4" : "euler"}}},
                   {"quick", o.quick}};
    spec.num_jobs = static_cast<int>(s.shapes.size()) * s.seeds * static_cast<int>(recipe_methods().size());
    const uint64_t seed = o.seed;
    spec.run_job = [s, seed](int job) { return run_job(s, seed, job); };
    spec.summarize = [s](const std::vector<nlohmann::json>& records, Report& report) {
      summarize(s, records, report);
    };
    return spec;
  });
}
