// LASA handwriting benchmark: ANDP, SEDS, LPV-DS and the behaviour-cloning baseline on the user's copy of the
// data set (it may not be redistributed; lasa.hpp says where to get it), under the two protocols of the
// literature:
//  - LPV-DS (Figueroa & Billard 2018): the 26 single-pattern shapes, demos 1-4 train / 5-7 test, positions
//    and stored velocities subsampled x2; mean RMSE / e-dot / DTWD on the test demos beside the published
//    anchors. DTWD: Euler rollout from sample 20 of the subsampled test demo, dt 0.01 s, <= 3000 steps,
//    stopping within 0.1 of the target, unnormalised DTW (no window) against the whole subsampled demo.
//    RMSE, e-dot and DTWD were checked line by line against the LPV-DS evaluation scripts
//    (nbfigueroa/ds-opt): the same per-point RMS over dimensions, |1 - cos|, DTW recursion and Euclidean
//    cost, sample, step and start. One difference: ds-opt ends the three test rollouts together once every
//    velocity component of the last 4 steps is below 0.1; here each ends within 0.1 of the target. For
//    converging rollouts the tail this adds or drops costs at most ~0.1 per point (under 1 % of DTWD); a
//    rollout that stalls far from the target is another matter, so 'DTWD (ds-opt stop)' is ds-opt's rule.
//  - Recipe selection (--cv): 4-fold cross-validation inside the training demos 1-4; 5-7 are never read.
//  - ANDP journal: all 35 ways of choosing 4 training demos of 7 (split 0 = demos 1-4 is the LPV-DS split),
//    SEDS error on the 3 held-out demos.
// Jobs are (shape, split, method), so --shard i/n spreads them over a job array. BendedLine, Leaf_1 and
// DoubleBendedLine (distance to the target grows along the demos: no quadratic Lyapunov function follows
// them) are reported separately and left out of the "QLF-compatible" means; the published anchors are means
// over all 26.
//
// Without the data the driver exits with status 77 (the "skipped" convention of ctest / automake) and says
// where to get it. --write-synthetic DIR writes synthetic shapes in the LASA MAT format under LASA names,
// so the whole pipeline can be tried (and is tested) without the data; numbers on them are not LASA numbers.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <numeric>
#include <set>
#include <sstream>

#include "andp/data/prepare.hpp"
#include "andp/data/synthetic_shapes.hpp"
#include "andp/eval/certificate.hpp"
#include "andp/eval/evaluation.hpp"
#include "andp/eval/metrics.hpp"
#include "andp/eval/rollout.hpp"
#include "andp/eval/statistics.hpp"
#include "andp/lasa/lasa.hpp"
#include "andp/learn/learner.hpp"
#include "andp/methods/andp/andp_model.hpp"
#include "andp/methods/bc/bc_model.hpp"
#include "andp/methods/seds/seds.hpp"
#include "support/convergence.hpp"
#include "support/driver.hpp"
#include "support/recipe.hpp"
#include "support/saved_models.hpp"

namespace andp::bench {
namespace {

constexpr int kSubsample = 2;

// The 35 ways of choosing 4 of the 7 demos (indices 0..6), lexicographic: split 0 = {0, 1, 2, 3}.
std::vector<std::vector<int>> all_splits() {
  std::vector<std::vector<int>> out;
  for (int a = 0; a < 7; ++a)
    for (int b = a + 1; b < 7; ++b)
      for (int c = b + 1; c < 7; ++c)
        for (int d = c + 1; d < 7; ++d) out.push_back({a, b, c, d});
  return out;
}

struct Settings {
  std::vector<std::string> shapes;
  std::vector<std::string> methods = recipe_methods();
  // The default is the table results/lasa/ holds (and scripts/bench.sh regenerates): the LPV-DS split over
  // 5 training seeds. --splits 35 runs the ANDP-journal protocol in full (about 50 min on 2 cores).
  int splits = 1;
  int convergence_starts = 10000;  // ANDP: starts of the time-to-converge statistic (0 = off)
  int seeds = 5;  // training seeds per (shape, split, method): seed + split + 1000 r, r = 0..seeds-1
  // Recipe selection: 4-fold cross-validation inside the LPV-DS training demos 1-4 (train on three, score on
  // the fourth); the test demos 5-7 are never read. "splits" are then the 4 folds.
  bool cv = false;
  Recipe recipe;
};

nlohmann::json settings_json(const Settings& s) {
  return {
      {"shapes", s.shapes},
      {"splits", s.splits},
      {"seeds", s.seeds},
      {"convergence_starts", s.convergence_starts},
      {"subsample", kSubsample},
      {"methods", s.methods},
      {"cross_validation", s.cv},
      {"recipe", to_json(s.recipe)},
      {"dtwd", {{"start_sample", 20}, {"dt", 0.01}, {"max_steps", 3000}, {"stop_radius", 0.1}}},
      {"dtwd_dsopt",
       {{"start_sample", 20}, {"dt", 0.01}, {"max_steps", 3000}, {"velocity_tol", 0.1}, {"still_steps", 4}}}};
}

// Records hold +inf as the JSON number it is not: the harness's JSON writes null for it (nlohmann), and
// here a null means "infinite" (a rollout that blew up), never "missing".
double number_of(const nlohmann::json& j) {
  return j.is_number() ? j.get<double>() : std::numeric_limits<double>::infinity();
}

// Jobs are numbered seed fastest, then method, split, shape.
const std::string& shape_of(const Settings& s, int job) {
  return s.shapes[job / (s.seeds * static_cast<int>(s.methods.size()) * s.splits)];
}

// The shapes the given jobs use, each read once (the harness's setup).
std::map<std::string, DemoSet> load_shapes(const lasa::Folder& folder, const Settings& s,
                                           const std::vector<int>& jobs) {
  std::map<std::string, DemoSet> shapes;
  for (const int job : jobs) {
    const std::string& name = shape_of(s, job);
    if (!shapes.count(name))
      shapes[name] = lasa::subsample(lasa::load_shape(folder.path(name)).demos, kSubsample);
  }
  return shapes;
}

// DTWD with the stop rule of ds-opt's Simulation.m: the test demos' Euler rollouts (from sample 20, dt 0.01
// s) run together and end together once every velocity component of every rollout has been below 0.1 for the
// last 4 steps, or after 2998 steps; the mean over the demos of the raw DTW of each path against its demo.
// A rollout that stalls far from the target ends there (the DTWD column above runs it on).
double dsopt_dtwd(VelocityField& policy, const DemoSet& test) {
  constexpr double kDt = 0.01, kTol = 0.1;
  constexpr int kMaxSteps = 3000;
  const int n = static_cast<int>(test.demos.size());
  const int d = policy.state_dim();
  std::vector<Mat> path(n, Mat(d, kMaxSteps));
  std::vector<double> slow_steps;  // per step: the largest |velocity component| over the rollouts
  Vec x(d), v(d);
  for (int k = 0; k < n; ++k) path[k].col(0) = test.demos[k].x.col(std::min(19, test.demos[k].samples() - 1));
  int points = 1;
  for (int i = 1;; ++i) {  // i as in the MATLAB loop: velocity i at point i, then point i + 1
    double fastest = 0;
    for (int k = 0; k < n; ++k) {
      x = path[k].col(i - 1);
      policy.evaluate(x, v);
      if (!v.allFinite()) return std::numeric_limits<double>::infinity();
      fastest = std::max(fastest, v.cwiseAbs().maxCoeff());
      if (i < kMaxSteps) path[k].col(i) = x + kDt * v;
    }
    slow_steps.push_back(fastest);
    const bool still = i > 3 && *std::max_element(slow_steps.end() - 4, slow_steps.end()) < kTol;
    if (still || i > kMaxSteps - 2) {
      points = i;  // the point after the last velocity is dropped
      break;
    }
  }
  double dtwd = 0;
  for (int k = 0; k < n; ++k) dtwd += metrics::dtw(path[k].leftCols(points), test.demos[k].x) / n;
  return dtwd;
}

// One (shape, split, method, training seed) job: train on the split's 4 demos, score on the other 3.
nlohmann::json run_job(const lasa::Folder& folder, const std::map<std::string, DemoSet>& shapes,
                       const Settings& s, const DriverOptions& o, uint64_t seed, int job) {
  const int verbose = o.verbose;
  const std::vector<std::string>& method_names = s.methods;
  const int methods = static_cast<int>(s.methods.size());
  const int rep = job % s.seeds, rest = job / s.seeds;
  const int method = rest % methods, split = (rest / methods) % s.splits;
  const uint64_t train_seed = seed + static_cast<uint64_t>(split) + 1000 * static_cast<uint64_t>(rep);
  const std::string& name = shape_of(s, job);
  const DemoSet& all = shapes.at(name);
  if (all.demos.size() != 7)
    throw std::runtime_error(folder.path(name) + ": demos: the protocols need 7 demos, found " +
                             std::to_string(all.demos.size()));
  std::vector<int> train_idx = all_splits()[split], test_idx;
  if (s.cv) {
    train_idx = {0, 1, 2, 3};
    train_idx.erase(train_idx.begin() + split);
    test_idx = {split};
  }
  DemoSet train = all, test = all;
  train.demos.clear();
  test.demos.clear();
  for (int k = 0; k < 7; ++k) {
    if (std::count(train_idx.begin(), train_idx.end(), k))
      train.demos.push_back(all.demos[k]);
    else if (!s.cv || std::count(test_idx.begin(), test_idx.end(), k))
      test.demos.push_back(all.demos[k]);
  }
  const PreparedData data = prepare(train, 2, std::nullopt);  // the data set's recorded velocities
  const Vec& attractor = data.attractor;

  Trained fit;
  try {
    fit = train_method(method_names[method], data.x, data.xdot, attractor, s.recipe, train_seed);
  } catch (const std::exception& e) {
    // A failed fit is a result (every metric +inf, the message kept), not a reason to lose the other jobs.
    std::cerr << "[lasa] " << name << " split " << split << " " << method_names[method]
              << ": fit failed: " << e.what() << "\n";
    const double inf = std::numeric_limits<double>::infinity();
    return {{"shape", name},
            {"split", split},
            {"seed_index", rep},
            {"train_seed", train_seed},
            {"seed_index", rep},
            {"train_seed", train_seed},
            {"method", method_names[method]},
            {"train_samples", data.x.cols()},
            {"train_seconds", inf},
            {"seds_error", inf},
            {"rmse", inf},
            {"edot", inf},
            {"dtwd", inf},
            {"dtwd_dsopt", inf},
            {"dtw_per_point", inf},
            {"final_distance", inf},
            {"converged", 0},
            {"rollout_blew_up", false},
            {"test_demos", static_cast<int>(test.demos.size())},
            {"fit_error", e.what()}};
  }
  if (saving_models(o)) {
    // <shape>_split<k>_seed<r>_<method>.json beside the split's demos (subsampled x2, recorded velocities).
    const std::string stem = name + "_split" + std::to_string(split);
    save_trained_model(o, stem + "_seed" + std::to_string(rep) + "_" + method_names[method], fit, s.recipe,
                       train_seed, data.x, train.state_names,
                       {{"source", folder.path(name)},
                        {"train_demos", train_idx},
                        {"subsample", kSubsample},
                        {"demos_csv", stem + "_train.csv"},
                        {"held_out_csv", stem + "_test.csv"}});
    save_driver_demos(o, stem + "_train", train);
    save_driver_demos(o, stem + "_test", test);
  }
  VelocityField& policy = *fit.policy;
  // Convergence in useful time (ANDP): from convergence_starts random starts in 3x the training data's box,
  // the time to reach 1 % of its extent, relative to the longest training demo.
  nlohmann::json convergence;
  if (fit.andp && s.convergence_starts > 0)
    convergence = convergence_record(fit.andp, data.x, train, s.convergence_starts, 3.0, 1);
  const double train_seconds = fit.seconds;

  // Shared metrics (evaluation.hpp): velocity errors at the test states, rollout from each demo's start. A
  // rollout that blows up to Inf/NaN (behaviour cloning can) makes rollout() throw: its rollout metrics are
  // then +inf and the velocity metrics are computed here the same way (non-zero demo velocities only).
  nlohmann::json m;
  int converged = 0;
  bool blew_up = false;
  try {
    const EvaluationReport ev = evaluate_on_demos(policy, test, attractor, EvaluationConfig{});
    m = to_json(ev).at("mean");
    converged = ev.converged;
  } catch (const std::runtime_error&) {
    blew_up = true;
    const int n = static_cast<int>(test.demos.size());
    double e = 0, rmse = 0, edot = 0;
    Vec out(2);
    for (const auto& demo : test.demos) {
      std::vector<int> moving;
      for (int k = 0; k < demo.samples(); ++k)
        if (demo.xdot.col(k).norm() > 0) moving.push_back(k);
      Mat v(2, moving.size()), p(2, moving.size());
      for (size_t k = 0; k < moving.size(); ++k) {
        policy.evaluate(demo.x.col(moving[k]), out);
        v.col(k) = demo.xdot.col(moving[k]);
        p.col(k) = out;
      }
      e += metrics::seds_error(v, p) / n;
      rmse += metrics::velocity_rmse(v, p) / n;
      edot += metrics::cosine_error(v, p) / n;
    }
    const double inf = std::numeric_limits<double>::infinity();
    m = {{"seds_error", e},
         {"velocity_rmse", rmse},
         {"cosine_error", edot},
         {"dtw_per_point", inf},
         {"final_distance", inf}};
  }
  // LPV-DS DTWD.
  double dtwd = 0;
  RolloutConfig rc;
  rc.dt = 0.01;
  rc.max_steps = 3000;
  rc.stop_radius = 0.1;
  for (const auto& demo : test.demos) {
    const int start = std::min(19, demo.samples() - 1);
    try {
      const Rollout r = rollout(policy, demo.x.col(start), rc);
      dtwd += metrics::dtw(r.x, demo.x) / static_cast<double>(test.demos.size());
    } catch (const std::runtime_error&) {
      dtwd = std::numeric_limits<double>::infinity();
      blew_up = true;
    }
  }
  const double dtwd_ds = blew_up ? std::numeric_limits<double>::infinity() : dsopt_dtwd(policy, test);
  if (verbose > 1)
    std::cerr << "  " << name << " split " << split << " " << method_names[method] << ": RMSE "
              << m.at("velocity_rmse") << ", DTWD " << dtwd << ", " << train_seconds << " s\n";
  return {{"shape", name},
          {"split", split},
          {"seed_index", rep},
          {"train_seed", train_seed},
          {"method", method_names[method]},
          {"train_samples", data.x.cols()},
          {"train_seconds", train_seconds},
          {"seds_error", m.at("seds_error")},
          {"rmse", m.at("velocity_rmse")},
          {"edot", m.at("cosine_error")},
          {"dtwd", dtwd},
          {"dtwd_dsopt", dtwd_ds},
          {"dtw_per_point", m.at("dtw_per_point")},
          {"final_distance", m.at("final_distance")},
          {"converged", converged},
          {"rollout_blew_up", blew_up},
          {"test_demos", static_cast<int>(test.demos.size())},
          {"fit", fit.fit},
          {"convergence", convergence}};
}

double mean_of(const std::vector<double>& v) {
  return v.empty() ? std::nan("") : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

const std::vector<std::string> kMetricKeys = {
    "seds_error", "rmse", "edot", "dtwd", "dtwd_dsopt", "dtw_per_point", "final_distance", "train_seconds"};
const std::vector<std::string> kMetricColumns = {"SEDS error",         "RMSE",  "e-dot",      "DTWD",
                                                 "DTWD (ds-opt stop)", "DTW/N", "final dist", "train [s]"};

std::vector<Cell> metric_cells(const std::vector<const nlohmann::json*>& recs) {
  std::vector<Cell> row;
  for (const auto& key : kMetricKeys) {
    std::vector<double> v;
    for (const auto* r : recs) v.push_back(number_of(r->at(key)));
    row.push_back(mean_of(v));
  }
  return row;
}

void summarize(const Settings& s, const std::vector<nlohmann::json>& records, Report& report) {
  const std::vector<std::string>& method_names = s.methods;
  const bool full_set = s.shapes == lasa::single_pattern_names();
  auto select = [&](const std::string& method, int split,
                    const std::function<bool(const std::string&)>& keep) {
    std::vector<const nlohmann::json*> out;
    for (const auto& r : records)
      if (r.at("method") == method && (split < 0 || r.at("split").get<int>() == split) &&
          keep(r.at("shape").get<std::string>()))
        out.push_back(&r);
    return out;
  };
  auto all = [](const std::string&) { return true; };
  auto qlf = [](const std::string& n) { return !lasa::violates_quadratic_lyapunov(n); };
  auto bad = [](const std::string& n) { return lasa::violates_quadratic_lyapunov(n); };
  // The shape groups every overall table reports.
  const std::pair<std::string, std::function<bool(const std::string&)>> groups[] = {
      {"all", all}, {"QLF-compatible", qlf}, {"BendedLine+Leaf_1+DoubleBendedLine", bad}};
  std::vector<std::string> cols = {"method", "shapes"};
  cols.insert(cols.end(), kMetricColumns.begin(), kMetricColumns.end());

  // Convergence in useful time: every ANDP fit's p50 / p99 time to converge from random starts in 3x the
  // training data's box, over the longest training demo's duration (goal: p99 <= 3). Added after the
  // accuracy tables.
  auto add_convergence_table = [&]() {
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
      conv.add_row(
          {shape, static_cast<long long>(n), longest, p50, p99, mx, static_cast<long long>(not_conv)});
    }
    if (fits > 0) {
      report.add_table(conv);
      report.add_metric("andp.convergence_p99_over_longest_demo_worst", worst_p99);
      report.add_metric("andp.convergence_fits_p99_within_3x_fraction",
                        static_cast<double>(fits_within) / fits);
    }
  };

  if (s.cv) {  // recipe selection: only the held-out training demo of each fold is scored
    std::vector<std::string> cv_cols = cols;
    cv_cols.push_back("converged");
    Table cv(
        "Recipe selection: 4-fold cross-validation inside demos 1-4 (train on 3, score the 4th), mean over "
        "shapes and folds",
        cv_cols);
    for (const auto& method : method_names) {
      for (const auto& [label, keep] : groups) {
        const auto recs = select(method, -1, keep);
        if (recs.empty()) continue;
        int converged = 0, scored = 0;
        for (const auto* r : recs)
          converged += r->at("converged").get<int>(), scored += r->at("test_demos").get<int>();
        std::vector<Cell> row = {method, label + " (" + std::to_string(recs.size() / 4) + ")"};
        const auto m = metric_cells(recs);
        row.insert(row.end(), m.begin(), m.end());
        row.push_back(CountOf{converged, scored});
        cv.add_row(row);
      }
    }
    report.add_table(cv);
    std::vector<std::string> pcols = {"shape", "method"};
    pcols.insert(pcols.end(), kMetricColumns.begin(), kMetricColumns.end());
    Table per_shape("Cross-validation per shape (mean over the 4 folds)", pcols);
    for (const auto& shape : s.shapes)
      for (const auto& method : method_names) {
        const auto recs = select(method, -1, [&](const std::string& n) { return n == shape; });
        if (recs.empty()) continue;
        std::vector<Cell> row = {shape, method};
        const auto m = metric_cells(recs);
        row.insert(row.end(), m.begin(), m.end());
        per_shape.add_row(row);
      }
    report.add_table(per_shape);
    add_convergence_table();
    report.add_note(
        "The test demos 5-7 were not used: these numbers choose a recipe, they do not report one.");
    return;
  }

  // 1. LPV-DS protocol, overall, beside the published anchors.
  Table overall(
      "LPV-DS protocol (demos 1-4 train, 5-7 test, x2 subsampled): mean over shapes of the test-set "
      "metrics",
      cols);
  for (const auto& method : method_names) {
    for (const auto& [label, keep] : groups) {
      const auto recs = select(method, 0, keep);
      if (recs.empty()) continue;
      std::vector<Cell> row = {method, label + " (" + std::to_string(recs.size() / s.seeds) + ")"};
      const auto m = metric_cells(recs);
      row.insert(row.end(), m.begin(), m.end());
      overall.add_row(row);
    }
  }
  const double nan = std::nan("");
  // The spread over training seeds: each seed's mean over the shapes (split 0), and the worst seed.
  Table per_seed("LPV-DS protocol per training seed: mean over all shapes of the test-set metrics",
                 {"method", "seed", "train seed", "RMSE", "e-dot", "DTWD", "DTWD (ds-opt stop)", "converged",
                  "max train [s]"});
  for (const auto& method : method_names) {
    std::vector<double> rmse_s, edot_s, dtwd_s, dsopt_s;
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
      rmse_s.push_back(mean_of(rmse));
      edot_s.push_back(mean_of(edot));
      dtwd_s.push_back(mean_of(dtwd));
      dsopt_s.push_back(mean_of(dsopt));
      per_seed.add_row({method, static_cast<long long>(r), train_seed, rmse_s.back(), edot_s.back(),
                        dtwd_s.back(), dsopt_s.back(), CountOf{converged, scored}, max_train});
    }
    if (rmse_s.size() > 1)
      per_seed.add_row(
          {method, std::string("worst seed"), std::string("-"),
           *std::max_element(rmse_s.begin(), rmse_s.end()), *std::max_element(edot_s.begin(), edot_s.end()),
           *std::max_element(dtwd_s.begin(), dtwd_s.end()), *std::max_element(dsopt_s.begin(), dsopt_s.end()),
           std::string("-"), std::string("-")});
    if (!rmse_s.empty() && full_set) {
      report.add_metric(method + ".lpvds_rmse_worst_seed", *std::max_element(rmse_s.begin(), rmse_s.end()));
      report.add_metric(method + ".lpvds_edot_worst_seed", *std::max_element(edot_s.begin(), edot_s.end()));
      report.add_metric(method + ".lpvds_dtwd_worst_seed", *std::max_element(dtwd_s.begin(), dtwd_s.end()));
    }
  }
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
  report.add_table(overall);
  report.add_table(per_seed);
  report.add_note(
      std::string(
          "Published anchors: Figueroa & Billard 2018, test set, mean over the 26 single-pattern shapes "
          "(10 repetitions there; here " +
          std::to_string(s.seeds) +
          " training seed(s) per shape, the per-seed table gives the spread). Compare them with the 'all "
          "(26)' rows. ") +
      (full_set ? ""
                : "**This run did not use the 26 single-pattern shapes, so its means are not comparable "
                  "with the anchors.** ") +
      "RMSE, e-dot and SEDS error are evaluated at the test demos' states whose stored velocity is non-zero "
      "(evaluation.hpp; only the last sample of each demo is left out). DTW/N and final distance come from a "
      "rollout started at each test demo's first state (evaluation.hpp, Euler at the demo's sample time, 3x "
      "its duration); DTWD from the LPV-DS rollout described in the driver's header. RMSE, e-dot and DTWD "
      "follow the LPV-DS evaluation scripts (ds-opt) except the DTWD stop rule: ds-opt stops the 3 test "
      "rollouts together on velocity < 0.1, this driver each within 0.1 of the target (< 1 % of DTWD for "
      "converging rollouts). 'DTWD (ds-opt stop)' applies ds-opt's rule, which ends a rollout that stalls "
      "far from the target where it stalls; the published DTWD anchors were computed that way.");

  // 2. LPV-DS protocol, per shape.
  std::vector<std::string> pcols = {"shape", "method"};
  pcols.insert(pcols.end(), kMetricColumns.begin(), kMetricColumns.end());
  pcols.push_back("converged");
  Table per_shape("LPV-DS protocol per shape (test demos 5-7)", pcols);
  Table separate("BendedLine, Leaf_1, DoubleBendedLine (no quadratic Lyapunov function follows their demos)",
                 pcols);
  for (const auto& shape : s.shapes)
    for (const auto& method : method_names) {
      const auto recs = select(method, 0, [&](const std::string& n) { return n == shape; });
      if (recs.empty()) continue;
      std::vector<Cell> row = {shape, method};
      const auto m = metric_cells(recs);
      row.insert(row.end(), m.begin(), m.end());
      int converged = 0, scored = 0;
      for (const auto* r : recs)
        converged += r->at("converged").get<int>(), scored += r->at("test_demos").get<int>();
      row.push_back(CountOf{converged, scored});
      per_shape.add_row(row);
      if (lasa::violates_quadratic_lyapunov(shape)) separate.add_row(row);
    }
  report.add_table(per_shape);
  if (!separate.rows().empty()) report.add_table(separate);

  // 3. ANDP-journal protocol: SEDS error over all splits.
  Table journal(
      "ANDP-journal protocol (" + std::to_string(s.splits) +
          " of the 35 4-train/3-test splits): SEDS error on the held-out demos",
      {"method", "shapes", "fits", "mean", "SEDS error (p25 / median / p75)", "mean RMSE", "mean train [s]"});
  for (const auto& method : method_names) {
    for (const auto& [label, keep] : groups) {
      const auto recs = select(method, -1, keep);
      if (recs.empty()) continue;
      std::vector<double> e, rmse, t;
      std::set<std::string> shapes;
      for (const auto* r : recs) {
        e.push_back(number_of(r->at("seds_error")));
        rmse.push_back(number_of(r->at("rmse")));
        t.push_back(r->at("train_seconds").get<double>());
        shapes.insert(r->at("shape").get<std::string>());
      }
      const bool any_nan = std::any_of(e.begin(), e.end(), [](double v) { return std::isnan(v); });
      const Percentiles p =
          any_nan ? Percentiles{nan, nan, nan, static_cast<int>(e.size()), e} : percentiles_of(e);
      journal.add_row({method, label + " (" + std::to_string(shapes.size()) + ")",
                       static_cast<long long>(recs.size()), mean_of(e), p, mean_of(rmse), mean_of(t)});
    }
  }
  report.add_table(journal);
  Table journal_shape("ANDP-journal protocol per shape: SEDS error over the splits",
                      {"shape", "method", "mean", "SEDS error (p25 / median / p75)"});
  for (const auto& shape : s.shapes)
    for (const auto& method : method_names) {
      const auto recs = select(method, -1, [&](const std::string& n) { return n == shape; });
      if (recs.empty()) continue;
      std::vector<double> e;
      for (const auto* r : recs) e.push_back(number_of(r->at("seds_error")));
      const bool any_nan = std::any_of(e.begin(), e.end(), [](double v) { return std::isnan(v); });
      const Percentiles p =
          any_nan ? Percentiles{nan, nan, nan, static_cast<int>(e.size()), e} : percentiles_of(e);
      journal_shape.add_row({shape, method, mean_of(e), p});
    }
  report.add_table(journal_shape);
  add_convergence_table();
}

// Synthetic stand-ins under LASA names (7 demos x 1000 samples, ~4 s, ending at the origin).
int write_synthetic(const std::string& dir) {
  std::filesystem::create_directories(dir);
  const std::pair<const char*, const char*> shapes[] = {
      {"Angle", "angle"}, {"CShape", "c_shape"}, {"Sine", "sine"}};
  for (const auto& [lasa_name, synthetic] : shapes) {
    ShapeConfig cfg;
    cfg.name = synthetic;
    cfg.demos = 7;
    cfg.samples = 1000;
    cfg.seed = 7;
    const std::string path = dir + "/" + lasa_name + ".mat";
    lasa::save_shape(path, make_synthetic_shape(cfg));
    std::cout << "wrote " << path << " (synthetic '" << synthetic << "', NOT LASA data)\n";
  }
  return 0;
}

std::string find_data_arg(int argc, char** argv) {
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--data" && k + 1 < argc) return argv[k + 1];
    if (a.rfind("--data=", 0) == 0) return a.substr(7);
  }
  const char* env = std::getenv("ANDP_LASA_DIR");
  return env ? env : "";
}

}  // namespace
}  // namespace andp::bench

int main(int argc, char** argv) {
  using namespace andp;
  using namespace andp::bench;
  for (int k = 1; k + 1 < argc; ++k)
    if (std::string(argv[k]) == "--write-synthetic") {
      try {
        return write_synthetic(argv[k + 1]);
      } catch (const std::exception& e) {
        std::cerr << argv[0] << ": error: " << e.what() << "\n";
        return 1;
      }
    }
  bool help = false;
  for (int k = 1; k < argc; ++k)
    help = help || std::string(argv[k]) == "--help" || std::string(argv[k]) == "-h";
  if (!help) {
    // Checked before the harness runs so that a missing data set is a skip (77), not a failure.
    try {
      lasa::open_folder(find_data_arg(argc, argv));
    } catch (const std::exception& e) {
      std::cerr << argv[0] << ": skipped: " << e.what() << "\n";
      return 77;
    }
  }
  CLI::App app{
      "LASA handwriting benchmark: ANDP, SEDS, LPV-DS and behaviour cloning under the LPV-DS and "
      "ANDP-journal "
      "protocols (needs the user's copy of the data set)"};
  DriverOptions options;
  std::string data, write_dir, shapes_arg, methods_arg, recipe_path;
  int splits = 0, seeds = 0, convergence_starts = -1;
  bool cv = false;
  app.add_option("--data", data, "The data set's DataSet/ folder (default: $ANDP_LASA_DIR)");
  app.add_option("--shapes", shapes_arg,
                 "Comma-separated shapes (default: the 26 single-pattern ones; quick: 2)");
  app.add_option("--splits", splits,
                 "Number of the 35 train/test splits, in order (default 1, the LPV-DS split; 35: the "
                 "ANDP-journal protocol in full)")
      ->check(CLI::Range(1, 35));
  app.add_option("--seeds", seeds,
                 "Training seeds per fit (default 5; quick and --cv 1); tables report the spread over them")
      ->check(CLI::Range(1, 100));
  app.add_option("--convergence-starts", convergence_starts,
                 "ANDP: random starts (3x the data's box) of the time-to-converge statistic (default 10000, "
                 "quick 500; 0 = off)")
      ->check(CLI::Range(0, 1000000));
  app.add_option("--methods", methods_arg, "Comma-separated methods (default: andp,seds,lpvds,bc)");
  app.add_option(
      "--recipe", recipe_path,
      "JSON file overriding the recipe: {\"learner\": {...}, \"trainer\": {...}} (fields as written "
      "in the results' config)");
  app.add_flag("--cv", cv,
               "Recipe selection: 4-fold cross-validation inside the training demos 1-4 (never reads 5-7)");
  app.add_option("--write-synthetic", write_dir,
                 "Write synthetic shapes in the LASA format into this folder and exit (to try the driver)");
  return run_driver(argc, argv, app, options, [&](const DriverOptions& o) {
    if (data.empty()) data = find_data_arg(0, nullptr);
    const lasa::Folder folder = lasa::open_folder(data);
    Settings s;
    if (!shapes_arg.empty()) {
      std::stringstream ss(shapes_arg);
      for (std::string n; std::getline(ss, n, ',');)
        if (!n.empty()) s.shapes.push_back(n);
    } else if (o.quick) {
      for (const auto& n : lasa::single_pattern_names())
        if (std::count(folder.names.begin(), folder.names.end(), n) && s.shapes.size() < 2)
          s.shapes.push_back(n);
    } else {
      s.shapes = lasa::single_pattern_names();
    }
    std::string missing;
    for (const auto& n : s.shapes)
      if (!std::count(folder.names.begin(), folder.names.end(), n))
        missing += (missing.empty() ? "" : ", ") + n;
    if (!missing.empty() || s.shapes.empty())
      throw std::runtime_error(folder.dir + ": shape file(s) missing: " +
                               (missing.empty() ? "(none selected)" : missing) + ". " + lasa::data_help());
    if (splits > 0) s.splits = splits;
    s.cv = cv;
    s.seeds = seeds > 0 ? seeds : (o.quick || cv ? 1 : s.seeds);
    s.convergence_starts = convergence_starts >= 0 ? convergence_starts : (o.quick ? 500 : 10000);
    if (cv) {
      if (splits > 0)
        throw std::runtime_error("--cv and --splits exclude each other (--cv runs the 4 folds)");
      s.splits = 4;
    }
    if (!methods_arg.empty()) {
      s.methods.clear();
      std::stringstream ss(methods_arg);
      for (std::string n; std::getline(ss, n, ',');) {
        if (!std::count(recipe_methods().begin(), recipe_methods().end(), n))
          throw std::runtime_error("--methods: unknown method '" + n +
                                   "' (expected andp, seds, lpvds or bc)");
        s.methods.push_back(n);
      }
    }
    s.recipe = standard_recipe(o.quick);
    if (!recipe_path.empty()) s.recipe = recipe_from_json(read_json_file(recipe_path), s.recipe, recipe_path);
    DriverSpec spec;
    spec.name = "lasa";
    spec.title = "LASA handwriting data set: ANDP, SEDS and behaviour cloning";
    spec.config = settings_json(s);
    spec.config["quick"] = o.quick;
    spec.num_jobs =
        static_cast<int>(s.shapes.size()) * s.splits * static_cast<int>(s.methods.size()) * s.seeds;
    // A fit's record depends only on its job index (the training seed comes from the split and the seed
    // index), and each shard reads only its jobs' shapes: scripts/bench.sh runs one shard per core.
    spec.may_shard = true;
    const uint64_t seed = o.seed;
    auto shapes = std::make_shared<std::map<std::string, DemoSet>>();
    spec.setup = [folder, s, shapes](const std::vector<int>& jobs) {
      *shapes = load_shapes(folder, s, jobs);
      return nlohmann::json();
    };
    spec.run_job = [folder, shapes, s, seed, &o](int job) {
      return run_job(folder, *shapes, s, o, seed, job);
    };
    spec.summarize = [s, folder](const std::vector<nlohmann::json>& records, const nlohmann::json&,
                                 Report& report) {
      summarize(s, records, report);
      report.add_note("Data: " + folder.dir +
                      " (the user's copy; the LASA data set is not part of this project).");
    };
    return spec;
  });
}
