// Stability sweep: how often do trained policies of the suite actually reach the target from anywhere
// near the task? ANDP, SEDS, LPV-DS and behaviour cloning are trained (support/recipe.hpp) on every synthetic
// 2-D shape (synthetic_shapes.hpp) with several seeds; each model is rolled out from random starts in a box
// three times the demos' extent. SEDS, LPV-DS (V in its learned metric) and BC get the empirical check
// (check_stability, the same horizon and step for all three); ANDP models get andp::certify, the same
// certificate as `andp check`: the proof (lambda_min(A_i + A_i^T) > 0, mu, sigma, the guaranteed time to the
// radius) and its numerical check (RK4 at dt = 0.25 / sigma over a horizon covering the guaranteed time, V
// increase tolerance from RK4's error). Per model: fraction converged, fraction with V never increasing
// beyond the tolerance, worst final distance, worst V increase; per method: the summary a CI regression check
// reads from results/stability_sweep/stability_sweep.json (table "per method": ANDP must stay at 1.0
// converged).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <numeric>

#include "andp/data/demonstrations.hpp"
#include "andp/data/prepare.hpp"
#include "andp/data/synthetic_shapes.hpp"
#include "andp/eval/certificate.hpp"
#include "andp/methods/lpvds/lpvds.hpp"
#include "support/convergence.hpp"
#include "support/driver.hpp"
#include "support/recipe.hpp"
#include "support/saved_models.hpp"

namespace andp::bench {
namespace {

struct Settings {
  std::vector<std::string> shapes;
  int seeds = 5;  // training seeds per shape (and method): a result must hold on each
  int demos = 4, samples = 250;
  StabilityCheckConfig check;        // SEDS and BC
  StabilityCheckConfig certificate;  // ANDP: step and horizon 0 = the certificate's own
  int convergence_starts = 10000;    // ANDP: starts of the time-to-converge statistic
  Recipe recipe;
};

// The sweep's settings: --starts and --seeds where given (> 0), else the defaults of the full or quick run.
Settings make_settings(bool quick, int starts, int seeds) {
  Settings s;
  s.shapes = synthetic_shape_names();
  if (quick) s.shapes = {"angle", "s_shape"};  // one monotone, one that a quadratic V cannot follow
  s.seeds = seeds > 0 ? seeds : (quick ? 1 : 5);
  s.samples = quick ? 150 : 250;
  s.recipe = standard_recipe(quick);
  s.check.starts = starts > 0 ? starts : (quick ? 200 : 2000);
  s.check.box_scale = 3.0;
  // The same horizon and step for every method: 5x the nominal 4 s demo, RK4 at 10 ms (it follows the
  // continuous flow, so a V increase is the field's, not the integrator's).
  s.check.horizon = 20.0;
  s.check.dt = 0.01;
  s.check.max_steps = 2000;
  // ANDP: the certificate's own step (0.25 / sigma) and horizon (covering the guaranteed time).
  s.certificate = s.check;
  s.certificate.horizon = 0;
  s.certificate.dt = 0;
  s.certificate.max_steps = 0;
  s.convergence_starts = quick ? 1000 : 10000;
  return s;
}

// Job k: method fastest, then seed, then shape.
struct JobKey {
  std::string shape, method;
  uint64_t seed = 0;  // base seed + seed index: the demos vary with it too
};

JobKey job_key(const Settings& s, uint64_t base_seed, int job) {
  const auto& methods = recipe_methods();
  const int nm = static_cast<int>(methods.size());
  const int seed_index = (job / nm) % s.seeds;
  return {s.shapes[job / (nm * s.seeds)], methods[job % nm], base_seed + static_cast<uint64_t>(seed_index)};
}

PreparedData make_demos(const Settings& s, const JobKey& key) {
  ShapeConfig sc;
  sc.name = key.shape;
  sc.demos = s.demos;
  sc.samples = s.samples;
  sc.seed = key.seed;
  return prepare(make_synthetic_shape(sc), 2, VelocityConfig{});
}

// --save-models: <shape>_seed<seed>_<method>.json beside the demos it was trained on.
void save_fit(const DriverOptions& o, const Settings& s, const JobKey& key, const Trained& t,
              const PreparedData& data) {
  const std::string stem = key.shape + "_seed" + std::to_string(key.seed);
  save_trained_model(o, stem + "_" + key.method, t, s.recipe, key.seed, data.x, data.demos.state_names,
                     {{"source", stem + "_demos.csv"}, {"demos", data.demos.demos.size()}},
                     nlohmann::json(VelocityConfig{}));
  save_driver_demos(o, stem + "_demos", data.demos);
}

// The fields of the ANDP certificate the record keeps.
// ANDP: andp::certify (as `andp check`), its rollouts the check; and the time to converge from
// convergence_starts random starts in the same box, relative to the longest demo.
StabilityCheck certify_andp(const Settings& s, const Trained& t, const PreparedData& data, uint64_t seed,
                            nlohmann::json& rec) {
  StabilityCheckConfig ccfg = s.certificate;
  ccfg.seed = seed;
  const Certificate c = certify(t.andp, data.x, ccfg);
  rec["certificate"] = to_json(c);  // the certificate's own record, as `andp check --json` writes it
  rec["convergence"] =
      convergence_record(t.andp, data.x, data.demos, s.convergence_starts, s.check.box_scale, seed);
  return c.empirical;
}

// SEDS, LPV-DS and BC: the empirical check, with the same horizon and step for all three.
StabilityCheck check_empirically(const Settings& s, const Trained& t, const PreparedData& data, uint64_t seed,
                                 nlohmann::json& rec) {
  StabilityCheckConfig cfg = s.check;
  cfg.seed = seed;
  if (const auto lpvds = std::dynamic_pointer_cast<const LpvdsModel>(t.model)) {
    // Monotone in its own Lyapunov function V = |R (x - x*)|^2, P = R^T R.
    const StabilityCheck check =
        check_stability(*t.policy, data.x, data.attractor, cfg, certify_matrices(*lpvds).metric);
    rec["lpvds_max_lyapunov_eigenvalue"] = lpvds->max_lyapunov_eigenvalue();
    return check;
  }
  const StabilityCheck check = check_stability(*t.policy, data.x, data.attractor, cfg);
  if (t.seds) rec["seds_max_symmetric_eigenvalue"] = t.seds->max_symmetric_eigenvalues().maxCoeff();
  return check;
}

// The check's own record, with the fractions the tables show.
nlohmann::json check_record(const StabilityCheck& check) {
  nlohmann::json j = to_json(check);
  j["converged_fraction"] = static_cast<double>(check.converged) / check.starts;
  j["monotone_fraction"] = static_cast<double>(check.monotone) / check.starts;
  return j;
}

// One (shape, seed, method) model: trained, then certified (ANDP) or checked from random starts.
nlohmann::json run_job(const Settings& s, const DriverOptions& o, uint64_t base_seed, int job) {
  const JobKey key = job_key(s, base_seed, job);
  const PreparedData data = make_demos(s, key);
  Trained t;
  try {
    t = train_method(key.method, data, s.recipe, key.seed);
  } catch (const std::exception& e) {
    // A fit that fails is a result of the sweep, not a reason to lose the other models.
    std::cerr << "[stability_sweep] " << key.shape << " seed " << key.seed << " " << key.method
              << ": fit failed: " << e.what() << "\n";
    return {{"shape", key.shape}, {"seed", key.seed}, {"method", key.method}, {"fit_error", e.what()}};
  }
  if (saving_models(o)) save_fit(o, s, key, t, data);
  nlohmann::json rec = {{"shape", key.shape},
                        {"seed", key.seed},
                        {"method", key.method},
                        {"train_seconds", t.seconds},
                        {"fit", t.fit}};
  const StabilityCheck check =
      t.andp ? certify_andp(s, t, data, key.seed, rec) : check_empirically(s, t, data, key.seed, rec);
  rec["check"] = check_record(check);
  return rec;
}

// JSON has no infinity: a record written to a shard file and read back holds null for +inf.
double as_double_or_inf(const nlohmann::json& j) {
  return j.is_number() ? j.get<double>() : std::numeric_limits<double>::infinity();
}

// Every model's check: what its rollouts did and, for ANDP, what its certificate says.
Table per_model_table(const Settings& s, const std::vector<nlohmann::json>& records) {
  Table per_model("Per model: rollouts from " + std::to_string(s.check.starts) + " random starts in " +
                      format_number(s.check.box_scale, 3) + "x the demos' bounding box",
                  {"shape", "method", "seed", "converged", "monotone V", "diverged", "worst final dist",
                   "radius", "worst V increase", "V tolerance", "dt [s]", "horizon [s]", "mu [1/s]",
                   "guaranteed time [s]", "certificate", "train [s]"});
  for (const auto& r : records) {
    if (r.contains("fit_error")) continue;
    const auto& c = r.at("check");
    std::string cert = "-";
    Cell mu = std::string("-"), t_guaranteed = std::string("-");
    if (r.contains("certificate")) {
      const auto& cj = r.at("certificate");
      cert = cj.at("passed").get<bool>() ? "passed" : "FAILED";
      mu = cj.at("matrices").at("mu").get<double>();
      t_guaranteed = as_double_or_inf(cj.at("matrices").at("guaranteed_time"));
    }
    per_model.add_row({r.at("shape").get<std::string>(), r.at("method").get<std::string>(),
                       r.at("seed").get<long long>(), c.at("converged_fraction").get<double>(),
                       c.at("monotone_fraction").get<double>(), c.at("diverged").get<long long>(),
                       as_double_or_inf(c.at("worst_final_distance")), c.at("radius").get<double>(),
                       as_double_or_inf(c.at("worst_v_increase")), c.at("v_tolerance").get<double>(),
                       c.at("dt").get<double>(), c.at("horizon").get<double>(), mu, t_guaranteed, cert,
                       r.at("train_seconds").get<double>()});
  }
  return per_model;
}

// What the models of one method did over shapes and seeds.
struct MethodStats {
  int models = 0, all_conv = 0, diverged = 0, certs = 0, cert_models = 0, failed = 0;
  double min_conv = 1, sum_conv = 0, min_mono = 1, worst_ratio = 0,
         worst_v = -std::numeric_limits<double>::infinity();
};

MethodStats method_stats(const std::vector<nlohmann::json>& records, const std::string& method) {
  MethodStats m;
  for (const auto& r : records) {
    if (r.at("method") != method) continue;
    if (r.contains("fit_error")) {
      ++m.failed;
      continue;
    }
    const auto& c = r.at("check");
    ++m.models;
    const double conv = c.at("converged_fraction").get<double>();
    m.all_conv += conv == 1.0;
    m.min_conv = std::min(m.min_conv, conv);
    m.sum_conv += conv;
    m.min_mono = std::min(m.min_mono, c.at("monotone_fraction").get<double>());
    m.diverged += c.at("diverged").get<int>();
    m.worst_ratio = std::max(m.worst_ratio,
                             as_double_or_inf(c.at("worst_final_distance")) / c.at("radius").get<double>());
    m.worst_v = std::max(m.worst_v, as_double_or_inf(c.at("worst_v_increase")));
    if (r.contains("certificate")) {
      ++m.cert_models;
      m.certs += r.at("certificate").at("passed").get<bool>();
    }
  }
  if (!m.models) m.min_conv = m.min_mono = 0;
  return m;
}

// The summary a CI regression check reads: a row and its metrics per method.
void add_per_method(const std::vector<nlohmann::json>& records, Report& report) {
  Table per_method("Per method (over shapes and seeds)",
                   {"method", "models", "failed fits", "all starts converged", "min converged fraction",
                    "mean converged fraction", "min monotone fraction", "diverged rollouts",
                    "worst final dist / radius", "worst V increase", "certificates passed"});
  for (const auto& method : recipe_methods()) {
    const MethodStats m = method_stats(records, method);
    if (!m.models && !m.failed) continue;
    // What CI guards (benchmarks/regression_thresholds.json).
    report.add_metric(method + ".min_converged_fraction", m.min_conv);
    report.add_metric(method + ".min_monotone_fraction", m.min_mono);
    report.add_metric(method + ".failed_fits", m.failed);
    if (m.cert_models)
      report.add_metric(method + ".certificates_passed_fraction", double(m.certs) / m.cert_models);
    per_method.add_row({method, static_cast<long long>(m.models), static_cast<long long>(m.failed),
                        static_cast<long long>(m.all_conv), m.min_conv,
                        m.models ? m.sum_conv / m.models : 0.0, m.min_mono,
                        static_cast<long long>(m.diverged), m.worst_ratio, m.worst_v,
                        m.cert_models ? Cell(CountOf{m.certs, m.cert_models}) : Cell(std::string("-"))});
  }
  report.add_table(per_method);
}

// ANDP: the time to converge from random starts, relative to the longest demo.
void add_convergence(const Settings& s, const std::vector<nlohmann::json>& records, Report& report) {
  Table conv("ANDP time to converge from " + std::to_string(s.convergence_starts) +
                 " random starts in 3x the demos' box (to the radius), relative to the longest demo (goal: "
                 "p99 <= 3)",
             {"shape", "seed", "longest demo [s]", "p50 / T", "p99 / T", "max / T", "not converged (10 T)"});
  double worst_p99 = 0;
  for (const auto& r : records) {
    if (!r.contains("convergence")) continue;
    const auto& c = r.at("convergence");
    const double longest = c.at("longest_demo_seconds").get<double>();
    const double p99 = as_double_or_inf(c.at("p99_over_longest"));
    worst_p99 = std::max(worst_p99, p99);
    conv.add_row({r.at("shape").get<std::string>(), r.at("seed").get<long long>(), longest,
                  as_double_or_inf(c.at("p50_over_longest")), p99, as_double_or_inf(c.at("max")) / longest,
                  c.at("not_converged").get<long long>()});
  }
  if (!conv.rows().empty()) {
    report.add_table(conv);
    report.add_metric("andp.convergence_p99_over_longest_demo_worst", worst_p99);
  }
}

// A note per failed certificate and per failed fit.
void add_failure_notes(const std::vector<nlohmann::json>& records, Report& report) {
  for (const auto& r : records)
    if (r.contains("certificate") && !r.at("certificate").at("passed").get<bool>())
      report.add_note("Certificate FAILED: " + r.at("shape").get<std::string>() + ", seed " +
                      std::to_string(r.at("seed").get<long long>()) + ": " +
                      r.at("certificate").at("reason").get<std::string>());
  for (const auto& r : records)
    if (r.contains("fit_error"))
      report.add_note("Fit failed: " + r.at("shape").get<std::string>() + ", " +
                      r.at("method").get<std::string>() + ", seed " +
                      std::to_string(r.at("seed").get<long long>()) + ": " +
                      r.at("fit_error").get<std::string>());
}

// What the columns mean and how each method is checked.
void add_method_note(const Settings& s, Report& report) {
  report.add_note(
      "Converged: |x_c - x*| < " + format_number(s.check.converge_fraction, 3) +
      " x the demos' extent at the end of the rollout. Monotone V: no RK4 step increased V by more than the "
      "V tolerance relative to V before it (the RK4 local-error bound at dt |A|_2 = 0.25; a step above it is "
      "integrated again in 16 and 256 substeps and counts only if the increase persists). Worst V increase: "
      "max over starts and steps of V_k+1 / V_k - 1. SEDS and BC: V = |x - x*|^2, the same horizon (" +
      format_number(s.check.horizon, 3) + " s) and step (" + format_number(s.check.dt, 3) +
      " s) for both; SEDS's A_k + A_k^T are negative definite by construction, so its field is globally "
      "stable too; BC has no stability structure. ANDP: andp::certify, as `andp check`: V = |R (x - x*)|^2 "
      "(R the model's metric), dt = 0.25 / sigma, horizon 1.5 x the guaranteed time ln(cond(R) R0 / r) / mu "
      "(R0 the farthest start-box corner, r the radius), each rollout ending once its V sublevel set lies "
      "inside the radius; the certificate passes when every A_i + A_i^T is positive definite and every "
      "rollout converged without a V increase beyond the tolerance.");
}

void summarize(const Settings& s, const std::vector<nlohmann::json>& records, Report& report) {
  const Table per_model = per_model_table(s, records);
  add_per_method(records, report);
  add_convergence(s, records, report);
  report.add_table(per_model);
  add_failure_notes(records, report);
  add_method_note(s, report);
}

}  // namespace
}  // namespace andp::bench

int main(int argc, char** argv) {
  using namespace andp;
  using namespace andp::bench;
  CLI::App app{
      "Stability sweep: certificate and rollouts from random starts for ANDP, SEDS, LPV-DS and behaviour "
      "cloning"};
  DriverOptions options;
  int starts = 0, seeds = 0;
  app.add_option("--starts", starts, "Random starts per model (default 2000; quick 200)")
      ->check(CLI::PositiveNumber);
  app.add_option("--seeds", seeds, "Seeds per shape and method (default 5; quick 1)")
      ->check(CLI::PositiveNumber);
  return run_driver(argc, argv, app, options, [&](const DriverOptions& o) {
    const Settings s = make_settings(o.quick, starts, seeds);
    // The check as run: its seed is each job's, its V tolerance (< 0 in the config) the derived one.
    nlohmann::json check_json = s.check;
    check_json.erase("seed");
    check_json["v_tolerance"] = v_increase_tolerance(Integrator::kRk4, kStepResolution);
    DriverSpec spec;
    spec.name = "stability_sweep";
    spec.title = "Stability sweep: rollouts from random starts (3x the demos' extent) and ANDP certificates";
    spec.config = {{"shapes", s.shapes},
                   {"seeds", s.seeds},
                   {"demos", s.demos},
                   {"samples", s.samples},
                   {"methods", recipe_methods()},
                   {"recipe", to_json(s.recipe)},
                   {"convergence_starts", s.convergence_starts},
                   {"check", check_json},
                   {"certificate",
                    {{"starts", s.certificate.starts},
                     {"integrator", "rk4"},
                     {"dt", "step_resolution / sigma"},
                     {"step_resolution", kStepResolution},
                     {"horizon", "horizon_factor x guaranteed time"},
                     {"horizon_factor", kHorizonFactor},
                     {"v_tolerance", v_increase_tolerance(Integrator::kRk4, kStepResolution)},
                     {"converge_fraction", s.certificate.converge_fraction}}},
                   {"quick", o.quick}};
    spec.num_jobs = static_cast<int>(s.shapes.size()) * s.seeds * static_cast<int>(recipe_methods().size());
    spec.may_shard = true;
    const uint64_t seed = o.seed;
    spec.run_job = [s, seed, &o](int job) { return run_job(s, o, seed, job); };
    spec.summarize = [s](const std::vector<nlohmann::json>& records, const nlohmann::json&, Report& report) {
      summarize(s, records, report);
    };
    return spec;
  });
}
