#include "multitask/multitask.hpp"

#include <algorithm>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "andp/data/demo_csv.hpp"
#include "andp/data/demonstrations.hpp"
#include "andp/eval/statistics.hpp"
#include "andp/plot/plot.hpp"
#include "support/driver.hpp"
#include "support/figure_data.hpp"

namespace andp::bench::multitask {
namespace {

using andp::bench::CountOf;

struct Collected {
  std::vector<double> final_d, ttc, dtw;
  int ident = 0, within = 0, n = 0;
  void add(const json& m, double goal) {
    final_d.push_back(m["final_distance"].get<double>());
    const auto& t = m["time_to_converge"];
    ttc.push_back(t.is_number() ? t.get<double>() : std::numeric_limits<double>::infinity());
    dtw.push_back(m["dtw_per_point"].get<double>());
    ident += m["identified"].get<bool>();
    within += final_d.back() <= goal;
    ++n;
  }
};

andp::plot::Series series_of(const json& tr, const std::string& label, const cv::Scalar& colour,
                             bool dashed) {
  andp::plot::Series s;
  const auto t = tr["t"].get<std::vector<double>>();
  s.t = Eigen::Map<const Vec>(t.data(), t.size());
  s.x.resize(3, t.size());
  const char* names[] = {"x", "y", "z"};
  for (int d = 0; d < 3; ++d) {
    const auto v = tr[names[d]].get<std::vector<double>>();
    s.x.row(d) = Eigen::Map<const Eigen::RowVectorXd>(v.data(), v.size());
  }
  s.label = label;
  s.colour = colour;
  s.dashed = dashed;
  return s;
}

// The run's dips against the demo's ("12.3, 45.6" in mm; "never" where the run did not reach a dip's
// window; "-" for a sign without dips).
std::string dips_text(const json& m) {
  if (!m.contains("dip_errors") || m["dip_errors"].empty()) return "-";
  std::string out;
  for (const auto& e : m["dip_errors"])
    out += (out.empty() ? "" : ", ") +
           (e.is_number() ? andp::bench::format_number(1000 * e.get<double>(), 3) : std::string("never"));
  return out;
}

// Every closed-loop run, one row each (the percentile tables above are computed from these).
andp::bench::Table per_run_table(const std::vector<json>& records) {
  andp::bench::Table t("Every run", {"experiment", "model", "seed", "sign", "start", "noise [%]", "pushes",
                                     "final distance [mm]", "time to converge [s]", "DTW/N [mm]",
                                     "identified", "dips: run - demo [mm]"});
  auto row = [&](const json& r, const json& m, const std::string& pushes) {
    const auto& ttc = m["time_to_converge"];
    t.add_row({r["experiment"].get<std::string>(), r["model"].get<std::string>(),
               static_cast<long long>(r["seed"].get<int>()), r["sign"].get<std::string>(),
               static_cast<long long>(r["start"].get<int>()), r.value("noise_percent", 0.0), pushes,
               1000 * m["final_distance"].get<double>(),
               ttc.is_number() ? ttc.get<double>() : std::numeric_limits<double>::infinity(),
               1000 * m["dtw_per_point"].get<double>(), m["identified"].get<bool>() ? "yes" : "no",
               dips_text(m)});
  };
  for (const auto& r : records) {
    if (!r.contains("metrics")) continue;  // the certificate records
    row(r, r["metrics"], "none");
    if (r.contains("pushed_runs"))
      for (const auto& run : r["pushed_runs"]) row(r, run["metrics"], run["kind"].get<std::string>());
  }
  return t;
}

constexpr double kMotionDtwGoal = 0.003;  // m, DTW/N over the demo's motion
constexpr double kDipGoal = 0.015;        // m, |run's dip - demo's dip|
constexpr double kExcursionGoal = 0.02;   // m, after the switch, back against the new demo's heading

// An ANDP goal's count (runs that meet it, of how many): the CI regression reads their fractions.
struct GoalCount {
  int hit = 0, n = 0;
  void add(bool ok) { hit += ok, ++n; }
  bool all() const { return hit == n; }
  double fraction() const { return n ? static_cast<double>(hit) / n : 0.0; }
};

// The motion's shape, per experiment (multitask, switch), model and sign: DTW/N over the demo's motion and
// the dips of the sine (the sign with dips), for the switch the dips whose stretch lies ahead at the switch.
andp::bench::Table shape_table(const std::vector<json>& records, GoalCount& motion_goal, GoalCount& dip_goal,
                               GoalCount& excursion_goal) {
  struct Shape {
    std::vector<double> motion_dtw, dips, excursions;
    int dtw_hit = 0, dip_hit = 0, dip_n = 0, excursion_hit = 0, runs = 0;
  };
  std::map<std::string, std::map<std::string, std::map<std::string, Shape>>> by;
  for (const auto& r : records) {
    const std::string exp = r.value("experiment", "");
    if (!r.contains("metrics") || (exp != "multitask" && exp != "switch")) continue;
    const auto& m = r["metrics"];
    const std::string model = r["model"];
    Shape& sh = by[exp][model][r["sign"].get<std::string>()];
    ++sh.runs;
    const bool andp_model = model == "andp";
    if (exp == "multitask" && m.contains("motion_dtw_per_point")) {
      const double d = m["motion_dtw_per_point"].get<double>();
      sh.motion_dtw.push_back(d);
      sh.dtw_hit += d <= kMotionDtwGoal;
      if (andp_model) motion_goal.add(d <= kMotionDtwGoal);
    }
    for (const auto& e : m.value("dip_errors", json::array())) {
      const bool ok = e.is_number() && std::abs(e.get<double>()) <= kDipGoal;
      sh.dips.push_back(e.is_number() ? e.get<double>() : std::numeric_limits<double>::infinity());
      sh.dip_hit += ok;
      ++sh.dip_n;
      if (andp_model) dip_goal.add(ok);
    }
    if (m.contains("after_switch_excursion")) {
      const double e = m["after_switch_excursion"].get<double>();
      sh.excursions.push_back(e);
      sh.excursion_hit += e <= kExcursionGoal;
      if (andp_model) excursion_goal.add(e <= kExcursionGoal);
    }
  }
  andp::bench::Table t(
      "Shape: DTW/N over the demo's motion (the run until the time the demo arrives within 5 mm, against "
      "the demo until then; goal 3 mm) and the depth of each dip of the shown sign's demo (run's lowest z "
      "in the dip's stretch minus the demo's, positive = too shallow; goal 15 mm; switch: the dips whose "
      "stretch lies wholly ahead of the run at the switch; excursion: how far the run moves back against the "
      "new demo's heading after the switch, goal 2 cm)",
      {"experiment", "model", "sign", "runs", "DTW/N over the motion [mm]", "<= 3 mm",
       "dips: run - demo [mm]", "dips within 15 mm", "excursion after the switch [mm]", "<= 20 mm"});
  for (const auto& [exp, models] : by)
    for (const auto& [model, signs] : models)
      for (const auto& [sign, sh] : signs) {
        const bool has_dtw = !sh.motion_dtw.empty(), has_dips = sh.dip_n > 0,
                   has_excursion = !sh.excursions.empty();
        t.add_row({exp, model, sign, static_cast<long long>(sh.runs),
                   has_dtw ? andp::bench::Cell(percentiles_of(sh.motion_dtw, 1000))
                           : andp::bench::Cell(std::string("-")),
                   has_dtw ? andp::bench::Cell(CountOf{sh.dtw_hit, static_cast<int>(sh.motion_dtw.size())})
                           : andp::bench::Cell(std::string("-")),
                   has_dips ? andp::bench::Cell(percentiles_of(sh.dips, 1000))
                            : andp::bench::Cell(std::string("-")),
                   has_dips ? andp::bench::Cell(CountOf{sh.dip_hit, sh.dip_n})
                            : andp::bench::Cell(std::string("-")),
                   has_excursion ? andp::bench::Cell(percentiles_of(sh.excursions, 1000))
                                 : andp::bench::Cell(std::string("-")),
                   has_excursion
                       ? andp::bench::Cell(CountOf{sh.excursion_hit, static_cast<int>(sh.excursions.size())})
                       : andp::bench::Cell(std::string("-"))});
      }
  return t;
}

using andp::bench::Table;

// The ANDP's goal counts over every run (ANDP only).
struct Goals {
  GoalCount within, ident, recovered, follows, stress_within, stress_ident, mt_within, mt_ident, cert_passed;
  // Multitask runs' DTW/N over the motion; dips of both experiments; the switch's excursions.
  GoalCount mt_motion_dtw, dips_within, excursion_within;
};

// The recorded demos' positions by sign, for the figures (positions only: cheap).
struct DemoPaths {
  std::map<std::string, Mat> x;
  std::map<std::string, Vec> t;
};

DemoPaths load_demo_paths(const Config& cfg) {
  const andp::DemoSet demos = andp::load_demo_csv(cfg.data_dir + "/demos.csv");
  DemoPaths paths;
  const std::vector<std::string> order = {"sine", "line", "curve"};
  for (size_t i = 0; i < demos.demos.size() && i < order.size(); ++i) {
    paths.x[order[i]] = demos.demos[i].x;
    paths.t[order[i]] = demos.demos[i].t;
  }
  return paths;
}

Table certificate_table(const std::vector<json>& records, GoalCount& passed) {
  Table cert(
      "Stability certificate of each trained ANDP: lambda_min(A_i + A_i^T) > 0 for every "
      "i, and DS rollouts from random starts (3x the data box) with the network seeing "
      "each sign from the start pose",
      {"seed", "sign", "min lambda_min(A+A^T) [1/s]", "Euler bound [s]", "converged", "V monotone",
       "worst final distance [mm]", "passed"});
  for (const auto& r : records) {
    if (r["experiment"] != "certificate") continue;
    for (const auto& c : r["certificate"]["per_sign"]) {
      const auto lam = c["matrices"]["lambda_min_sym"].get<std::vector<double>>();
      const auto& e = c["empirical"];
      cert.add_row({static_cast<long long>(r["seed"].get<int>()), c["sign"].get<std::string>(),
                    *std::min_element(lam.begin(), lam.end()),
                    c["matrices"]["euler_step_bound"].get<double>(),
                    CountOf{e["converged"].get<int>(), e["starts"].get<int>()},
                    CountOf{e["monotone"].get<int>(), e["starts"].get<int>()},
                    1000 * e["worst_final_distance"].get<double>(), c["passed"].get<bool>() ? "yes" : "NO"});
      passed.add(c["passed"].get<bool>());
    }
  }
  return cert;
}

// The row of the closed-loop table a run belongs to (noise runs by their level; a push record's own run is
// the unpushed reference).
std::string closed_loop_key(const json& r) {
  const std::string exp = r["experiment"];
  if (exp == "noise")
    return "noise " + andp::bench::format_number(r["noise_percent"].get<double>(), 2) + " %";
  if (exp == "push") return "push: unpushed reference";
  return exp;
}

// Percentiles per experiment and model over seeds, starts and signs.
Table closed_loop_table(const std::vector<json>& records, double goal) {
  Table main("Closed-loop runs: percentiles (25th / median / 75th) over seeds, starts and signs",
             {"experiment", "model", "runs", "final distance [mm]", "within 5 mm", "time to converge [s]",
              "DTW/N to shown sign's demo [mm]", "task identified [%]"});
  std::map<std::string, std::map<std::string, Collected>> by;  // experiment -> model -> runs
  for (const auto& r : records) {
    if (!r.contains("metrics")) continue;
    const std::string model = r["model"];
    by[closed_loop_key(r)][model].add(r["metrics"], goal);
    if (r["experiment"] == "push")
      for (const auto& run : r["pushed_runs"]) by["push: pushed runs"][model].add(run["metrics"], goal);
  }
  for (const auto& [exp, models] : by)
    for (const auto& [model, c] : models)
      main.add_row({exp, model, static_cast<long long>(c.n), percentiles_of(c.final_d, 1000),
                    CountOf{c.within, c.n}, percentiles_of(c.ttc, 1), percentiles_of(c.dtw, 1000),
                    100.0 * c.ident / std::max(1, c.n)});
  return main;
}

// Each push: the paper's pair by time, the random ones together.
Table push_table(const std::vector<json>& records, double goal) {
  Table push("Pushes: deviation from the unpushed run's path, recovery = back within 1 cm of it and staying",
             {"push", "model", "pushes", "peak deviation [mm]", "recovery time [s]", "recovered",
              "final within 5 mm"});
  struct PushStats {
    std::vector<double> peak, rec;
    int recovered = 0, n = 0, within = 0, runs = 0;
  };
  std::map<std::string, std::map<std::string, PushStats>> pushes;
  for (const auto& r : records) {
    if (!r.contains("metrics") || r["experiment"] != "push") continue;
    const std::string model = r["model"];
    for (const auto& run : r["pushed_runs"]) {
      const std::string kind = run["kind"];
      int idx = 0;
      for (const auto& p : run["pushes"]) {
        const std::string name = kind == "paper" ? (idx == 0 ? "paper t = 0 s" : "paper t = 5 s") : "random";
        auto& st = pushes[name][model];
        st.peak.push_back(p["peak_deviation"].get<double>());
        const auto& rt = p["recovery_time"];
        st.rec.push_back(rt.is_number() ? rt.get<double>() : std::numeric_limits<double>::infinity());
        st.recovered += p["recovered"].get<bool>();
        ++st.n;
        ++st.runs;  // the run this push belongs to
        st.within += run["metrics"]["final_distance"].get<double>() <= goal;
        ++idx;
      }
    }
  }
  for (const auto& [name, models] : pushes)
    for (const auto& [model, st] : models)
      push.add_row({name, model, static_cast<long long>(st.n), percentiles_of(st.peak, 1000),
                    percentiles_of(st.rec, 1), CountOf{st.recovered, st.n}, CountOf{st.within, st.runs}});
  return push;
}

// The ANDP's runs against the goals: every run (pushed ones too) within the goal radius and identified, the
// switch followed, every push recovered; the multitask runs and the stress runs (outside the goals) apart.
void count_run_goals(const std::vector<json>& records, double goal, Goals& g) {
  for (const auto& r : records) {
    if (!r.contains("metrics") || r["model"] != "andp") continue;
    const std::string exp = r["experiment"];
    const bool within = r["metrics"]["final_distance"].get<double>() <= goal;
    const bool identified = r["metrics"]["identified"].get<bool>();
    if (exp == "stress") {
      g.stress_within.add(within);
      g.stress_ident.add(identified);
    } else {
      g.within.add(within);
      g.ident.add(identified);
      if (exp == "switch") g.follows.add(identified);
      if (exp == "multitask") {  // every sign from every start: what the CI regression holds to
        g.mt_within.add(within);
        g.mt_ident.add(identified);
      }
    }
    if (exp == "push")
      for (const auto& run : r["pushed_runs"]) {
        g.within.add(run["metrics"]["final_distance"].get<double>() <= goal);
        g.ident.add(run["metrics"]["identified"].get<bool>());
        for (const auto& p : run["pushes"]) g.recovered.add(p["recovered"].get<bool>());
      }
  }
}

// The spread over training seeds: a goal holds only if it holds for each seed's model.
Table per_seed_table(const std::vector<json>& records, double goal) {
  struct SeedCounts {
    GoalCount mt_ident, mt_within, follows, recovered, noise_ident, stress_ident;
  };
  std::map<std::string, std::map<int, SeedCounts>> per_seed;  // model -> seed -> counts
  for (const auto& r : records) {
    if (!r.contains("metrics")) continue;
    const std::string exp = r["experiment"];
    SeedCounts& sc = per_seed[r["model"].get<std::string>()][r["seed"].get<int>()];
    const bool identified = r["metrics"]["identified"].get<bool>();
    if (exp == "multitask") {
      sc.mt_ident.add(identified);
      sc.mt_within.add(r["metrics"]["final_distance"].get<double>() <= goal);
    }
    if (exp == "switch") sc.follows.add(identified);
    if (exp == "noise") sc.noise_ident.add(identified);
    if (exp == "stress") sc.stress_ident.add(identified);
    if (exp == "push")
      for (const auto& run : r["pushed_runs"])
        for (const auto& p : run["pushes"]) sc.recovered.add(p["recovered"].get<bool>());
  }
  Table seeds("Per training seed: the goals' counts for each seed's model",
              {"model", "seed", "multitask identified", "multitask within 5 mm", "switch followed",
               "pushes recovered", "noise identified", "stress identified"});
  auto count = [](const GoalCount& c) { return CountOf{c.hit, c.n}; };
  for (const auto& [model, by_seed] : per_seed)
    for (const auto& [seed, sc] : by_seed)
      seeds.add_row({model, static_cast<long long>(seed), count(sc.mt_ident), count(sc.mt_within),
                     count(sc.follows), count(sc.recovered), count(sc.noise_ident), count(sc.stress_ident)});
  return seeds;
}

void add_ci_metrics(const Goals& g, andp::bench::Report& report) {
  report.add_metric("andp.certificate_passed_fraction", g.cert_passed.fraction());
  report.add_metric("andp.within_goal_fraction", g.within.fraction());
  report.add_metric("andp.task_identified_fraction", g.ident.fraction());
  report.add_metric("andp.switch_follows_fraction", g.follows.fraction());
  report.add_metric("andp.pushes_recovered_fraction", g.recovered.fraction());
  report.add_metric("andp.multitask_within_goal_fraction", g.mt_within.fraction());
  report.add_metric("andp.multitask_identified_fraction", g.mt_ident.fraction());
  report.add_metric("andp.motion_dtw_within_3mm_fraction", g.mt_motion_dtw.fraction());
  report.add_metric("andp.dips_within_15mm_fraction", g.dips_within.fraction());
  report.add_metric("andp.switch_excursion_within_2cm_fraction", g.excursion_within.fraction());
}

std::string goals_note(const Config& cfg, const Goals& g) {
  auto verdict = [](const GoalCount& c) {
    return std::string(c.all() ? "met" : "NOT met") + " (" + std::to_string(c.hit) + "/" +
           std::to_string(c.n) + ")";
  };
  std::ostringstream goals;
  goals << "**Goals (ANDP)**: stability certificate for every model and sign: " << verdict(g.cert_passed)
        << "; every run ends within 5 mm of the attractor: " << verdict(g.within)
        << "; task identification 100 %: " << verdict(g.ident)
        << "; after the switch the motion follows the sine (closest demo by open-begin DTW/N is the sine's): "
        << verdict(g.follows) << "; every push recovered: " << verdict(g.recovered)
        << (cfg.paper_cnn ? ". ANDP only (--paper-cnn runs no baseline)."
                          : ". The baseline's numbers are in the same tables (model `cnn_bc`).");
  if (g.stress_within.n > 0)
    goals << " Outside the goals, the stress starts (" << andp::bench::format_number(cfg.stress_jitter, 2)
          << " rad per joint, 6-9 cm off): within 5 mm " << g.stress_within.hit << "/" << g.stress_within.n
          << ", task identified " << g.stress_ident.hit << "/" << g.stress_ident.n << ".";
  return goals.str();
}

std::string definitions_note(const Config& cfg) {
  return "Definitions: final distance = |p(15 s) - x*| (true TCP position, x* = mean of the demos' recorded "
         "end "
         "points); "
         "time to converge = first time after which the TCP stays within 5 mm of x* (inf: never); DTW/N = "
         "dynamic time "
         "warping distance / warping-path length between the run and the shown sign's recorded demo (both at "
         "50 "
         "Hz); "
         "task identified = the run is closer by DTW/N to the shown sign's demo than to the other two; "
         "switch: "
         "the part of the run from t = " +
         andp::bench::format_number(cfg.switch_time, 3) +
         " s on is closer to the sine's demo by open-begin DTW/N (it may join each demo anywhere; the DTW/N "
         "column is this distance). "
         "Starts: 0 = the paper's pose, others add N(0, " +
         andp::bench::format_number(cfg.start_jitter, 2) +
         " rad) to each joint (stress: the same directions at " +
         andp::bench::format_number(cfg.stress_jitter, 2) +
         " rad); the hand turns back to the demos' orientation. Noise: N(0, s^2) per axis on the observed "
         "position, s = percent x " +
         "the largest side of the demos' bounding box. Pushes act on the hand body (world frame). Camera " +
         andp::bench::format_number(cfg.camera_hz, 3) + " Hz, control 100 Hz.";
}

// What a figure shows: the runs of one experiment and sign (and noise level, if >= 0) of the first seed from
// start 0, ANDP vs CNN vs the demo of demo_sign.
struct RunFigure {
  std::string experiment, sign, demo_sign, file, caption;
  double noise = -1;
};

void add_run_figure(const RunFigure& f, const std::vector<json>& records, const DemoPaths& demos,
                    andp::bench::Report& report) {
  const int first_seed = records.empty() ? 0 : records.front()["seed"].get<int>();
  std::vector<andp::plot::Series> ss;
  if (demos.x.count(f.demo_sign)) {
    andp::plot::Series s;
    s.t = demos.t.at(f.demo_sign);
    s.x = demos.x.at(f.demo_sign);
    s.label = "demo (" + f.demo_sign + ")";
    s.colour = andp::plot::kDemoColour;
    s.dashed = true;
    ss.push_back(s);
  }
  for (const auto& r : records) {
    if (r["seed"].get<int>() != first_seed || r["experiment"] != f.experiment || r["start"].get<int>() != 0 ||
        r["sign"] != f.sign)
      continue;
    if (f.noise >= 0 && r.value("noise_percent", 0.0) != f.noise) continue;
    const json* tr = f.experiment == "push" ? &r["pushed_runs"][0]["trajectory"] : &r["trajectory"];
    if (tr->is_null()) continue;
    if (r["model"] == "andp")
      ss.push_back(series_of(*tr, "ANDP", andp::plot::kRolloutColour, false));
    else if (r["model"] == "dmp")
      ss.push_back(series_of(*tr, "DMP (given the sign)", cv::Scalar(14, 127, 255), false));
    else
      ss.push_back(series_of(*tr, "plain CNN", cv::Scalar(44, 160, 44), false));
  }
  if (ss.size() < 2) return;
  andp::plot::TimeSeriesPlotConfig pc;
  pc.width = 900;
  pc.height = 600;
  pc.dim_names = {"x [m]", "y [m]", "z [m]"};
  pc.title = f.caption;
  andp::plot::save_png(report.path(f.file), andp::plot::plot_time_series(ss, pc));
  // The same series for the vector figure (python/andp_figures), one group per legend entry.
  std::vector<std::string> groups;
  for (const auto& se : ss) groups.push_back(se.label);
  andp::bench::write_time_series_csv(
      andp::bench::figure_data_path(report.dir(), f.file.substr(0, f.file.size() - 4)), ss, groups,
      pc.dim_names);
  report.add_figure(f.file, f.caption);
}

// Figures: first seed, start 0, ANDP vs CNN vs the demo; then the videos' links.
void add_figures(const Config& cfg, const std::vector<json>& records, andp::bench::Report& report) {
  const DemoPaths demos = load_demo_paths(cfg);
  std::vector<RunFigure> figures;
  for (const std::string s : {"sine", "line", "curve"})
    figures.push_back({"multitask", s, s, "multitask_" + s + ".png", "Multi-task: " + s + " sign shown"});
  figures.push_back(
      {"switch", "line->sine", "sine", "switch.png", "Image switch: line sign, sine sign from t = 1 s"});
  figures.push_back({"push", "curve", "curve", "push.png", "Pushes at t = 0 and 5 s (curve sign)"});
  figures.push_back(
      {"noise", "curve", "curve", "noise.png",
       "Position noise " + andp::bench::format_number(cfg.noise_percent.back(), 2) + " % (curve sign)",
       cfg.noise_percent.back()});
  for (const RunFigure& f : figures) add_run_figure(f, records, demos, report);
  for (const auto& r : records)
    if (r.contains("video"))
      report.add_note("Video (" + r["experiment"].get<std::string>() + ", ANDP): [" +
                      r["video"].get<std::string>() + "](" + r["video"].get<std::string>() + ")");
}

// Training summary of the cached models, one row per model and seed.
Table training_table(const std::vector<json>& records) {
  Table train("Training (cached per seed in build/multitask_cache)",
              {"model", "seed", "samples", "epochs", "seconds", "train loss", "validation loss"});
  std::set<std::string> seen;
  for (const auto& r : records) {
    const std::string key = r["model"].get<std::string>() + std::to_string(r["seed"].get<int>());
    // A DMP is fitted in milliseconds with the data and has no training run.
    if (seen.count(key) || !r.contains("training") || r["model"] == "dmp") continue;
    seen.insert(key);
    const auto& t = r["training"];
    train.add_row({r["model"].get<std::string>(), static_cast<long long>(r["seed"].get<int>()),
                   static_cast<long long>(t["samples"].get<int>()),
                   static_cast<long long>(t["result"]["epochs"].get<int>()),
                   t["result"]["seconds"].get<double>(), t["result"]["train_loss"].get<double>(),
                   t["result"]["validation_loss"].get<double>()});
  }
  return train;
}

}  // namespace

void summarize_multitask(const Config& cfg, const std::vector<json>& records, andp::bench::Report& report) {
  const double goal = cfg.goal_radius;
  Goals g;
  const Table cert = certificate_table(records, g.cert_passed);
  count_run_goals(records, goal, g);
  report.add_table(closed_loop_table(records, goal));
  report.add_table(shape_table(records, g.mt_motion_dtw, g.dips_within, g.excursion_within));
  report.add_table(push_table(records, goal));
  report.add_table(cert);
  report.add_table(per_run_table(records));
  report.add_table(per_seed_table(records, goal));
  add_ci_metrics(g, report);
  report.add_note(goals_note(cfg, g));
  report.add_note(definitions_note(cfg));
  add_figures(cfg, records, report);
  report.add_table(training_table(records));
}

}  // namespace andp::bench::multitask
