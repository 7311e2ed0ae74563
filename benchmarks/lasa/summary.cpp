#include "lasa/lasa_driver.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <set>

#include "support/results.hpp"

namespace andp::bench::lasa_driver {
namespace {

using Records = std::vector<const nlohmann::json*>;
using ShapeFilter = std::function<bool(const std::string&)>;

// Records hold +inf as the JSON number it is not: the harness's JSON writes null for it (nlohmann), and
// here a null means "infinite" (a rollout that blew up), never "missing". kNotApplicable reads as NaN.
double number_of(const nlohmann::json& j) {
  if (j.is_string() && j.get<std::string>() == kNotApplicable) return std::nan("");
  return j.is_number() ? j.get<double>() : std::numeric_limits<double>::infinity();
}

double mean_of(const std::vector<double>& v) {
  return v.empty() ? std::nan("") : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

double max_of(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

// A mean as a cell; "-" where the metric does not apply (NaN from kNotApplicable: a DMP's velocity errors).
Cell mean_cell(double v) { return std::isnan(v) ? Cell(std::string("-")) : Cell(v); }

// Whether the method's records have the velocity-field metrics (a DMP's do not).
bool has_velocity_metrics(const Records& recs) {
  return recs.empty() || recs.front()->at("seds_error") != kNotApplicable;
}

const std::vector<std::string> kMetricKeys = {
    "seds_error", "rmse", "edot", "dtwd", "dtwd_dsopt", "dtw_per_point", "final_distance", "train_seconds"};
const std::vector<std::string> kMetricColumns = {"SEDS error",         "RMSE",  "e-dot",      "DTWD",
                                                 "DTWD (ds-opt stop)", "DTW/N", "final dist", "train [s]"};

// The columns {first, second, the metric columns}.
std::vector<std::string> metric_columns(const std::string& first, const std::string& second) {
  std::vector<std::string> cols = {first, second};
  cols.insert(cols.end(), kMetricColumns.begin(), kMetricColumns.end());
  return cols;
}

// The row {first, second, the means of the metrics over recs}.
std::vector<Cell> metric_row(const std::string& first, const std::string& second, const Records& recs) {
  std::vector<Cell> row = {first, second};
  for (const auto& key : kMetricKeys) {
    std::vector<double> v;
    bool applicable = recs.empty();
    for (const auto* r : recs) {
      v.push_back(number_of(r->at(key)));
      applicable = applicable || r->at(key) != kNotApplicable;
    }
    row.push_back(applicable ? Cell(mean_of(v)) : Cell(std::string("-")));
  }
  return row;
}

// Test demos the rollouts converged on, of those scored.
CountOf converged_of(const Records& recs) {
  int converged = 0, scored = 0;
  for (const auto* r : recs)
    converged += r->at("converged").get<int>(), scored += r->at("test_demos").get<int>();
  return CountOf{converged, scored};
}

// The records of `method` on `split` (< 0: every split) whose shape `keep` accepts.
Records select(const std::vector<nlohmann::json>& records, const std::string& method, int split,
               const ShapeFilter& keep) {
  Records out;
  for (const auto& r : records)
    if (r.at("method") == method && (split < 0 || r.at("split").get<int>() == split) &&
        keep(r.at("shape").get<std::string>()))
      out.push_back(&r);
  return out;
}

ShapeFilter only(const std::string& shape) {
  return [shape](const std::string& n) { return n == shape; };
}

// The shape groups every overall table reports.
struct ShapeGroup {
  std::string label;
  ShapeFilter keep;
};
const std::vector<ShapeGroup>& shape_groups() {
  static const std::vector<ShapeGroup> groups = {
      {"all", [](const std::string&) { return true; }},
      {"QLF-compatible", [](const std::string& n) { return !lasa::violates_quadratic_lyapunov(n); }},
      {"BendedLine+Leaf_1+DoubleBendedLine",
       [](const std::string& n) { return lasa::violates_quadratic_lyapunov(n); }}};
  return groups;
}

// Quartiles of the SEDS errors; all NaN if any error is NaN.
Percentiles seds_error_percentiles(const std::vector<double>& e) {
  const double nan = std::nan("");
  const bool any_nan = std::any_of(e.begin(), e.end(), [](double v) { return std::isnan(v); });
  return any_nan ? Percentiles{nan, nan, nan, static_cast<int>(e.size()), e} : percentiles_of(e);
}

// Convergence in useful time: every ANDP fit's p50 / p99 time to converge from random starts in 3x the
// training data's box, over the longest training demo's duration (goal: p99 <= 3).
void add_convergence_table(const Settings& s, const std::vector<nlohmann::json>& records, Report& report) {
  Table conv(
      "ANDP time to converge from " + std::to_string(s.convergence_starts) +
          " random starts in 3x the training data's box (to 1 % of its extent), relative to the longest "
          "training demo; worst over " +
          (s.cv ? "folds" : "splits") + " and seeds",
      {"shape", "fits", "longest demo [s]", "worst p50 / T", "worst p99 / T", "worst max / T",
       "starts not converged (10 T)"});
  double worst_p99 = 0;
  int fits = 0, fits_within = 0;
  for (const auto& shape : s.shapes) {
    double longest = 0, p50 = 0, p99 = 0, mx = 0;
    int n = 0, not_conv = 0;
    for (const auto& r : records) {
      if (r.at("method") != "andp" || r.at("shape") != shape || !r.contains("convergence") ||
          r.at("convergence").is_null())
        continue;
      const auto& c = r.at("convergence");
      ++n;
      longest = std::max(longest, c.at("longest_demo_seconds").get<double>());
      p50 = std::max(p50, number_of(c.at("p50_over_longest")));
      const double q = number_of(c.at("p99_over_longest"));
      p99 = std::max(p99, q);
      fits_within += q <= 3.0;
      mx = std::max(mx, number_of(c.at("max")) / c.at("longest_demo_seconds").get<double>());
      not_conv += c.at("not_converged").get<int>();
    }
    if (n == 0) continue;
    fits += n;
    worst_p99 = std::max(worst_p99, p99);
    conv.add_row({shape, static_cast<long long>(n), longest, p50, p99, mx, static_cast<long long>(not_conv)});
  }
  if (fits > 0) {
    report.add_table(conv);
    report.add_metric("andp.convergence_p99_over_longest_demo_worst", worst_p99);
    report.add_metric("andp.convergence_fits_p99_within_3x_fraction",
                      static_cast<double>(fits_within) / fits);
  }
}

// Recipe selection: only the held-out training demo of each fold is scored.
void add_cross_validation(const Settings& s, const std::vector<nlohmann::json>& records, Report& report) {
  std::vector<std::string> cv_cols = metric_columns("method", "shapes");
  cv_cols.push_back("converged");
  Table cv(
      "Recipe selection: 4-fold cross-validation inside demos 1-4 (train on 3, score the 4th), mean over "
      "shapes and folds",
      cv_cols);
  for (const auto& method : s.methods) {
    for (const auto& [label, keep] : shape_groups()) {
      const auto recs = select(records, method, -1, keep);
      if (recs.empty()) continue;
      std::vector<Cell> row = metric_row(method, label + " (" + std::to_string(recs.size() / 4) + ")", recs);
      row.push_back(converged_of(recs));
      cv.add_row(row);
    }
  }
  report.add_table(cv);
  Table per_shape("Cross-validation per shape (mean over the 4 folds)", metric_columns("shape", "method"));
  for (const auto& shape : s.shapes)
    for (const auto& method : s.methods) {
      const auto recs = select(records, method, -1, only(shape));
      if (!recs.empty()) per_shape.add_row(metric_row(shape, method, recs));
    }
  report.add_table(per_shape);
  add_convergence_table(s, records, report);
  report.add_note("The test demos 5-7 were not used: these numbers choose a recipe, they do not report one.");
}

// LPV-DS protocol, overall: the mean over each shape group of the test-set metrics (split 0).
Table lpvds_overall_table(const Settings& s, const std::vector<nlohmann::json>& records) {
  Table overall(
      "LPV-DS protocol (demos 1-4 train, 5-7 test, x2 subsampled): mean over shapes of the test-set "
      "metrics",
      metric_columns("method", "shapes"));
  for (const auto& method : s.methods) {
    for (const auto& [label, keep] : shape_groups()) {
      const auto recs = select(records, method, 0, keep);
      if (recs.empty()) continue;
      overall.add_row(metric_row(method, label + " (" + std::to_string(recs.size() / s.seeds) + ")", recs));
    }
  }
  return overall;
}

// The published means over the 26 shapes, as rows of the overall table.
void add_published_anchors(Table& overall) {
  const struct {
    const char* name;
    double rmse, edot, dtwd;
  } anchors[] = {{"published: SEDS", 6.34, 0.099, 3954},
                 {"published: LPV-DS QLF", 5.79, 0.097, 2941},
                 {"published: LPV-DS P-QLF", 5.19, 0.062, 1749},
                 {"published: LPV-DS EM-GMM P-QLF", 6.52, 0.079, 1990}};
  for (const auto& a : anchors)
    overall.add_row({std::string(a.name), std::string("all (26)"), std::string("-"), a.rmse, a.edot, a.dtwd,
                     a.dtwd, std::string("-"), std::string("-"), std::string("-")});
}

// The means over the shapes of one method's fits (split 0) under each training seed.
struct SeedMeans {
  std::vector<double> rmse, edot, dtwd, dsopt;
};

// Adds one row per training seed of `method` (and its worst seed) to the per-seed table.
SeedMeans add_seed_rows(const Settings& s, const std::vector<nlohmann::json>& records,
                        const std::string& method, Table& per_seed) {
  SeedMeans means;
  for (int r = 0; r < s.seeds; ++r) {
    std::vector<double> rmse, edot, dtwd, dsopt;
    double max_train = 0;
    int converged = 0, scored = 0;
    long long train_seed = -1;
    for (const auto& rec : records) {
      if (rec.at("method") != method || rec.at("split").get<int>() != 0 || rec.value("seed_index", 0) != r)
        continue;
      rmse.push_back(number_of(rec.at("rmse")));
      edot.push_back(number_of(rec.at("edot")));
      dtwd.push_back(number_of(rec.at("dtwd")));
      dsopt.push_back(number_of(rec.at("dtwd_dsopt")));
      max_train = std::max(max_train, number_of(rec.at("train_seconds")));
      converged += rec.at("converged").get<int>();
      scored += rec.at("test_demos").get<int>();
      train_seed = rec.value("train_seed", -1LL);
    }
    if (rmse.empty()) continue;
    means.rmse.push_back(mean_of(rmse));
    means.edot.push_back(mean_of(edot));
    means.dtwd.push_back(mean_of(dtwd));
    means.dsopt.push_back(mean_of(dsopt));
    per_seed.add_row({method, static_cast<long long>(r), train_seed, mean_cell(means.rmse.back()),
                      mean_cell(means.edot.back()), means.dtwd.back(), means.dsopt.back(),
                      CountOf{converged, scored}, max_train});
  }
  if (means.rmse.size() > 1)
    per_seed.add_row({method, std::string("worst seed"), std::string("-"), mean_cell(max_of(means.rmse)),
                      mean_cell(max_of(means.edot)), max_of(means.dtwd), max_of(means.dsopt),
                      std::string("-"), std::string("-")});
  return means;
}

// The spread over training seeds: each seed's mean over the shapes (split 0), and the worst seed. On the 26
// shapes the worst seed's means are metrics too.
Table lpvds_per_seed_table(const Settings& s, const std::vector<nlohmann::json>& records, bool full_set,
                           Report& report) {
  Table per_seed("LPV-DS protocol per training seed: mean over all shapes of the test-set metrics",
                 {"method", "seed", "train seed", "RMSE", "e-dot", "DTWD", "DTWD (ds-opt stop)", "converged",
                  "max train [s]"});
  for (const auto& method : s.methods) {
    const SeedMeans means = add_seed_rows(s, records, method, per_seed);
    if (!means.rmse.empty() && full_set) {
      if (!std::isnan(max_of(means.rmse))) {  // not for a DMP: no velocity at a state
        report.add_metric(method + ".lpvds_rmse_worst_seed", max_of(means.rmse));
        report.add_metric(method + ".lpvds_edot_worst_seed", max_of(means.edot));
      }
      report.add_metric(method + ".lpvds_dtwd_worst_seed", max_of(means.dtwd));
    }
  }
  return per_seed;
}

std::string anchors_note(const Settings& s, bool full_set) {
  return std::string(
             "Published anchors: Figueroa & Billard 2018, test set, mean over the 26 single-pattern shapes "
             "(10 repetitions there; here " +
             std::to_string(s.seeds) +
             " training seed(s) per shape, the per-seed table gives the spread). Compare them with the 'all "
             "(26)' rows. ") +
         (full_set ? ""
                   : "**This run did not use the 26 single-pattern shapes, so its means are not comparable "
                     "with the anchors.** ") +
         "RMSE, e-dot and SEDS error are evaluated at the test demos' states whose stored velocity is "
         "non-zero "
         "(evaluation.hpp; only the last sample of each demo is left out). DTW/N and final distance come "
         "from "
         "a rollout started at each test demo's first state (evaluation.hpp, Euler at the demo's sample "
         "time, "
         "3x its duration); DTWD from the LPV-DS rollout described in the driver's header. RMSE, e-dot and "
         "DTWD follow the LPV-DS evaluation scripts (ds-opt) except the DTWD stop rule: ds-opt stops the 3 "
         "test rollouts together on velocity < 0.1, this driver each within 0.1 of the target (< 1 % of DTWD "
         "for converging rollouts). 'DTWD (ds-opt stop)' applies ds-opt's rule, which ends a rollout that "
         "stalls far from the target where it stalls; the published DTWD anchors were computed that way.";
}

// LPV-DS protocol per shape; the three shapes no quadratic Lyapunov function follows again on their own.
void add_lpvds_per_shape(const Settings& s, const std::vector<nlohmann::json>& records, Report& report) {
  std::vector<std::string> pcols = metric_columns("shape", "method");
  pcols.push_back("converged");
  Table per_shape("LPV-DS protocol per shape (test demos 5-7)", pcols);
  Table separate("BendedLine, Leaf_1, DoubleBendedLine (no quadratic Lyapunov function follows their demos)",
                 pcols);
  for (const auto& shape : s.shapes)
    for (const auto& method : s.methods) {
      const auto recs = select(records, method, 0, only(shape));
      if (recs.empty()) continue;
      std::vector<Cell> row = metric_row(shape, method, recs);
      row.push_back(converged_of(recs));
      per_shape.add_row(row);
      if (lasa::violates_quadratic_lyapunov(shape)) separate.add_row(row);
    }
  report.add_table(per_shape);
  if (!separate.rows().empty()) report.add_table(separate);
}

// ANDP-journal protocol: SEDS error over all splits, per shape group and per shape.
void add_journal_tables(const Settings& s, const std::vector<nlohmann::json>& records, Report& report) {
  Table journal(
      "ANDP-journal protocol (" + std::to_string(s.splits) +
          " of the 35 4-train/3-test splits): SEDS error on the held-out demos",
      {"method", "shapes", "fits", "mean", "SEDS error (p25 / median / p75)", "mean RMSE", "mean train [s]"});
  for (const auto& method : s.methods) {
    for (const auto& [label, keep] : shape_groups()) {
      const auto recs = select(records, method, -1, keep);
      if (recs.empty() || !has_velocity_metrics(recs)) continue;  // the SEDS error needs a velocity field
      std::vector<double> e, rmse, t;
      std::set<std::string> shapes;
      for (const auto* r : recs) {
        e.push_back(number_of(r->at("seds_error")));
        rmse.push_back(number_of(r->at("rmse")));
        t.push_back(r->at("train_seconds").get<double>());
        shapes.insert(r->at("shape").get<std::string>());
      }
      journal.add_row({method, label + " (" + std::to_string(shapes.size()) + ")",
                       static_cast<long long>(recs.size()), mean_of(e), seds_error_percentiles(e),
                       mean_of(rmse), mean_of(t)});
    }
  }
  report.add_table(journal);
  Table journal_shape("ANDP-journal protocol per shape: SEDS error over the splits",
                      {"shape", "method", "mean", "SEDS error (p25 / median / p75)"});
  for (const auto& shape : s.shapes)
    for (const auto& method : s.methods) {
      const auto recs = select(records, method, -1, only(shape));
      if (recs.empty() || !has_velocity_metrics(recs)) continue;
      std::vector<double> e;
      for (const auto* r : recs) e.push_back(number_of(r->at("seds_error")));
      journal_shape.add_row({shape, method, mean_of(e), seds_error_percentiles(e)});
    }
  report.add_table(journal_shape);
}

}  // namespace

void summarize(const Settings& s, const std::vector<nlohmann::json>& records, Report& report) {
  if (s.cv) {
    add_cross_validation(s, records, report);
    return;
  }
  // 1. LPV-DS protocol, overall, beside the published anchors, and the spread over training seeds.
  const bool full_set = s.shapes == lasa::single_pattern_names();
  Table overall = lpvds_overall_table(s, records);
  const Table per_seed = lpvds_per_seed_table(s, records, full_set, report);
  add_published_anchors(overall);
  report.add_table(overall);
  report.add_table(per_seed);
  report.add_note(anchors_note(s, full_set));
  // 2. LPV-DS protocol, per shape.
  add_lpvds_per_shape(s, records, report);
  // 3. ANDP-journal protocol, then convergence in useful time (after the accuracy tables).
  add_journal_tables(s, records, report);
  add_convergence_table(s, records, report);
}

}  // namespace andp::bench::lasa_driver
