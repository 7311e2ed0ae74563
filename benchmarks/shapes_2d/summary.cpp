#include "shapes_2d/shapes_2d.hpp"

#include <algorithm>
#include <cmath>

#include "support/results.hpp"

namespace andp::bench::shapes_2d {
namespace {

using Records = std::vector<nlohmann::json>;

// j[a][b]; NaN for kNotApplicable (a DMP's velocity errors).
double get(const nlohmann::json& j, const char* a, const char* b) {
  const nlohmann::json& v = j.at(a).at(b);
  return v == kNotApplicable ? std::nan("") : v.get<double>();
}

// A median or percentiles as a cell; "-" where the metric does not apply (NaN).
Cell median_cell(const std::vector<double>& v) {
  const bool na = std::any_of(v.begin(), v.end(), [](double x) { return std::isnan(x); });
  return na ? Cell(std::string("-")) : Cell(percentiles_of(v).median);
}
Cell percentiles_cell(const std::vector<double>& v) {
  const bool na = std::any_of(v.begin(), v.end(), [](double x) { return std::isnan(x); });
  return na ? Cell(std::string("-")) : Cell(percentiles_of(v));
}

// The demo rollouts (train and test) of a run that converged, and how many there were.
double demos_converged(const nlohmann::json& r) {
  return get(r, "train", "converged") + get(r, "test", "converged");
}
double demos_scored(const nlohmann::json& r) { return get(r, "train", "demos") + get(r, "test", "demos"); }

std::string methods_note(const Settings& s) {
  return "Each method learns from 4 synthetic demonstrations (1000 samples, 4 s) of a shape and is scored on "
         "them (train) and on 3 held-out demonstrations of the same shape (test). Velocity metrics at the "
         "demo "
         "states; DTW/N and Frechet between the rollout from each demo's start and that demo. *far conv.* is "
         "the fraction of " +
         std::to_string(s.far_starts) + " rollouts (RK4, dt 0.01 s, " + format_number(s.far_horizon) +
         " s) from random starts in a box 3x the data's extent that end within 1 % of the extent of the "
         "attractor; *V mono.* the fraction along which V never increased (ANDP: V = |R (x - x*)|^2 with the "
         "model's learned metric R, the function its guarantee is about; SEDS and BC: |x - x*|^2). Medians "
         "over " +
         std::to_string(s.seeds) +
         " seed(s). s_shape moves away from its goal mid-way, which no quadratic Lyapunov function (ANDP, "
         "SEDS) allows: read its row as the cost of the guarantee. dmp is the time-indexed DMP (Ijspeert et "
         "al. 2013, one forcing term fitted to the 4 demos): it has no velocity at a state, so its SEDS "
         "errors are '-'; every rollout, far starts included, starts at rest at phase 1 and is scored on its "
         "position.";
}

// The runs of one method on one shape, a value per run.
struct ShapeRuns {
  std::vector<double> e_tr, e_te, dtw, fr, conv, far, mono, secs;
};

ShapeRuns collect(const Records& records, const std::string& shape, const std::string& method) {
  ShapeRuns runs;
  for (const auto& r : records) {
    if (r.at("shape") != shape || r.at("method") != method) continue;
    runs.e_tr.push_back(get(r, "train", "seds_error"));
    runs.e_te.push_back(get(r, "test", "seds_error"));
    runs.dtw.push_back(get(r, "test", "dtw_per_point"));
    runs.fr.push_back(get(r, "test", "frechet"));
    runs.conv.push_back(demos_converged(r) / demos_scored(r));
    runs.far.push_back(100.0 * get(r, "far", "converged") / get(r, "far", "starts"));
    runs.mono.push_back(100.0 * get(r, "far", "monotone") / get(r, "far", "starts"));
    runs.secs.push_back(r.at("train_seconds").get<double>());
  }
  return runs;
}

// Fills the per-shape medians and the overall percentiles (over shapes and seeds), a row per method.
void fill_shape_tables(const Settings& s, const Records& records, Table& per_shape, Table& overall) {
  auto med = [](const std::vector<double>& v) { return percentiles_of(v).median; };
  for (const auto& method : s.methods) {
    std::vector<double> all_err, all_dtw, all_far, all_time;
    for (const auto& shape : s.shapes) {
      const ShapeRuns r = collect(records, shape, method);
      per_shape.add_row({shape, method, median_cell(r.e_tr), median_cell(r.e_te), med(r.dtw), med(r.fr),
                         100 * med(r.conv), med(r.far), med(r.mono), med(r.secs)});
      all_err.insert(all_err.end(), r.e_te.begin(), r.e_te.end());
      all_dtw.insert(all_dtw.end(), r.dtw.begin(), r.dtw.end());
      all_far.insert(all_far.end(), r.far.begin(), r.far.end());
      all_time.insert(all_time.end(), r.secs.begin(), r.secs.end());
    }
    overall.add_row({method, percentiles_cell(all_err), percentiles_of(all_dtw), percentiles_of(all_far),
                     percentiles_of(all_time), static_cast<long long>(all_err.size())});
  }
}

// What CI guards (benchmarks/regression_thresholds.json): the guarantee, per run.
void add_guarded_metrics(const Settings& s, const Records& records, Report& report) {
  for (const auto& method : s.methods) {
    double far_min = 1, mono_min = 1, demos_min = 1, pd_min = 1;
    for (const auto& r : records) {
      if (r.at("method") != method) continue;
      far_min = std::min(far_min, get(r, "far", "converged") / get(r, "far", "starts"));
      mono_min = std::min(mono_min, get(r, "far", "monotone") / get(r, "far", "starts"));
      demos_min = std::min(demos_min, demos_converged(r) / demos_scored(r));
      if (r.at("extra").contains("positive_definite"))
        pd_min = std::min(pd_min, r.at("extra").at("positive_definite").get<bool>() ? 1.0 : 0.0);
    }
    report.add_metric(method + ".far_converged_fraction_min", far_min);
    report.add_metric(method + ".far_monotone_fraction_min", mono_min);
    report.add_metric(method + ".demo_rollouts_converged_fraction_min", demos_min);
    if (method.rfind("andp", 0) == 0)
      report.add_metric(method + ".certificate_positive_definite_min", pd_min);
  }
}

// The spread over seeds: a goal holds only if it holds for every seed.
Table per_seed_table(const Settings& s, uint64_t base_seed, const Records& records) {
  Table per_seed("Per seed (its demos and its training): medians over shapes, the worst convergence",
                 {"method", "seed", "SEDS err test", "DTW/N test", "min far conv. %", "min demos conv. %"});
  for (const auto& method : s.methods)
    for (int k = 0; k < s.seeds; ++k) {
      const auto seed = static_cast<long long>(run_seed(base_seed, k));
      std::vector<double> err, dtw;
      double far_min = 100, demos_min = 100;
      for (const auto& r : records) {
        if (r.at("method") != method || r.at("seed").get<long long>() != seed) continue;
        err.push_back(get(r, "test", "seds_error"));
        dtw.push_back(get(r, "test", "dtw_per_point"));
        far_min = std::min(far_min, 100.0 * get(r, "far", "converged") / get(r, "far", "starts"));
        demos_min = std::min(demos_min, 100.0 * demos_converged(r) / demos_scored(r));
      }
      per_seed.add_row({method, seed, median_cell(err), percentiles_of(dtw).median, far_min, demos_min});
    }
  return per_seed;
}

}  // namespace

void summarize(const Settings& s, uint64_t base_seed, const Records& records, Report& report) {
  report.add_note(methods_note(s));
  Table per_shape("Per shape (median over seeds)",
                  {"shape", "method", "SEDS err train", "SEDS err test", "DTW/N test", "Frechet test",
                   "demos conv. %", "far conv. %", "V mono. %", "train s"});
  Table overall("All shapes: percentiles (p25 / median / p75) over shapes and seeds",
                {"method", "SEDS err test", "DTW/N test", "far conv. %", "train s", "runs"});
  fill_shape_tables(s, records, per_shape, overall);
  add_guarded_metrics(s, records, report);
  const Table per_seed = per_seed_table(s, base_seed, records);
  report.add_table(overall);
  report.add_table(per_shape);
  report.add_table(per_seed);
  for (const auto& method : {"andp", "bc", "seds", "lpvds"})
    report.add_figure("field_" + s.shapes.front() + "_" + method + ".png",
                      s.shapes.front() + ", " + std::string(method) +
                          ": streamlines, held-out demos (blue), rollouts (red)");
}

}  // namespace andp::bench::shapes_2d
