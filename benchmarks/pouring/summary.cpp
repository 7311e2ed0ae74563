#include <algorithm>
#include <limits>
#include <map>
#include <sstream>

#include "andp/eval/statistics.hpp"
#include "andp/plot/plot.hpp"
#include "pouring/pouring.hpp"
#include "support/figure_data.hpp"

namespace andp::bench::pouring {
namespace {

constexpr uint64_t kAllSeeds = 0;  // training seeds start at 1 (Settings::seed >= 1)

bool of_seed(const json& r, uint64_t seed) {
  return seed == kAllSeeds || r.at("train_seed").get<uint64_t>() == seed;
}

// `key` of the records of one method and set, of one training seed or of all (kAllSeeds), in job order.
std::vector<double> column(const std::vector<json>& recs, const std::string& method, const std::string& set,
                           const std::string& key, uint64_t seed = kAllSeeds) {
  std::vector<double> v;
  for (const auto& r : recs)
    if (r.at("method") == method && r.at("set") == set && of_seed(r, seed)) {
      const double x = r.at(key).get<double>();
      v.push_back(x < 0 ? std::numeric_limits<double>::infinity() : x);  // -1 time: never converged
    }
  return v;
}

// A number of the setup record; a shard file holds a non-finite one as null.
double number(const json& j) {
  return j.is_number() ? j.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

// % in the bowl per protocol replicate: the paper's values (stars) and each training seed's ANDP replicates
// (circles, one colour per seed, slightly offset so that equal values stay visible; the stars on top).
void save_replicate_figure(const std::string& path, const std::vector<json>& recs,
                           const std::vector<uint64_t>& seeds, int replicates) {
  const int width = 1100, height = 560;
  cv::Mat canvas(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const andp::plot::Axes axes(cv::Rect(100, 95, width - 130, height - 175), 0.5, replicates + 0.5, -5, 105,
                              std::clamp(replicates, 2, 11), 6);  // one replicate still needs two ticks
  axes.draw_grid(canvas);
  const std::vector<cv::Scalar> palette = {{40, 39, 214},  {180, 119, 31}, {44, 160, 44},   {189, 103, 148},
                                           {14, 127, 255}, {75, 86, 140},  {194, 119, 227}, {34, 189, 188}};
  std::vector<andp::plot::LegendEntry> legend = {
      {"paper (real robot)", andp::plot::kAttractorColour, andp::plot::Marker::kStar}};  // ~150 px each
  for (size_t t = 0; t < seeds.size(); ++t) {
    const cv::Scalar colour = palette[t % palette.size()];
    const auto v = column(recs, "ANDP", "protocol", "percent_in_bowl", seeds[t]);
    const double offset = 0.3 * ((t + 1.0) / (seeds.size() + 1.0) - 0.5);
    for (size_t j = 0; j < v.size(); ++j)
      axes.draw_marker(canvas, {j + 1.0 + offset, v[j]}, andp::plot::Marker::kCircle, colour, 5);
    legend.push_back(
        {"ANDP, training seed " + std::to_string(seeds[t]), colour, andp::plot::Marker::kCircle});
  }
  for (int j = 0; j < replicates && j < static_cast<int>(kPaperReplicates.size()); ++j)
    axes.draw_marker(canvas, {j + 1.0, kPaperReplicates[j]}, andp::plot::Marker::kStar,
                     andp::plot::kAttractorColour, 9);
  axes.draw_frame(canvas);
  axes.draw_x_label(canvas, "protocol replicate");
  axes.draw_y_label(canvas, "% of the spheres in the bowl");
  andp::plot::draw_legend_row(canvas, legend, {width - 30.0, 68.0});  // in the header: never over data
  andp::plot::draw_title(canvas, "Pouring: % in the bowl per replicate (paper vs ANDP per training seed)");
  andp::plot::save_png(path, canvas);
}

using andp::bench::Cell;

// How many of the records of one method (and set; empty: any) and training seed converged, and of how many.
CountOf converged_of(const std::vector<json>& recs, const std::string& method, const std::string& set,
                     uint64_t seed) {
  CountOf c{0, 0};
  for (const auto& r : recs)
    if (r.at("method") == method && (set.empty() || r.at("set") == set) && of_seed(r, seed)) {
      ++c.of;
      c.count += r.at("converged").get<bool>();
    }
  return c;
}

// The paper's value of protocol replicate j, "-" beyond its ten.
Cell paper_cell(int j) {
  return j < static_cast<int>(kPaperReplicates.size()) ? Cell(kPaperReplicates[j]) : Cell(std::string("-"));
}

Table demos_table(const json& setup_demos) {
  Table demos("Demonstrations (scripted expert, recorded at 100 Hz, motionless head/tail trimmed)",
              {"demo", "start", "duration_s", "samples", "percent_in_bowl"});
  for (size_t d = 0; d < setup_demos.size(); ++d) {
    const std::vector<double> t = setup_demos[d].at("t").get<std::vector<double>>();
    demos.add_row({static_cast<long long>(d + 1), std::string("demo start ") + std::to_string(d + 1),
                   t.back() - t.front(), static_cast<long long>(t.size()),
                   100 * setup_demos[d].at("fraction_in_bowl").get<double>()});
  }
  return demos;
}

// Each method's training per seed, from the replicate 0 record that carries it.
Table training_table(const std::vector<json>& recs, const std::vector<uint64_t>& seeds) {
  Table train("Training (AdamW, paper sizes 6-128-64-32, N = 4 for ANDP), per training seed",
              {"method", "seed", "params", "epochs", "train_loss", "validation_loss", "seconds"});
  for (const std::string method : {"ANDP", "BC"})
    for (const uint64_t seed : seeds) {
      const auto it = std::find_if(recs.begin(), recs.end(), [&](const json& r) {
        return r.at("method") == method && of_seed(r, seed) && r.contains("training");
      });
      if (it == recs.end()) continue;  // no replicate of this method (R = S = 0)
      const json& r = it->at("training");
      train.add_row({method, static_cast<long long>(seed), r.at("params").get<long long>(),
                     r.at("epochs").get<long long>(), number(r.at("train_loss")),
                     number(r.at("validation_loss")), number(r.at("seconds"))});
    }
  return train;
}

// Per-replicate protocol table of the first training seed beside the paper's.
Table first_seed_table(const std::vector<json>& recs, uint64_t first_seed, int R) {
  Table per("Protocol replicates, training seed " + std::to_string(first_seed) +
                ": % of spheres in the bowl (paper: real robot, plastic objects)",
            {"replicate", "paper_percent", "andp_percent", "bc_percent", "andp_pos_err_mm",
             "andp_rot_err_deg", "andp_t_converge_s", "andp_open_loop_pos_err_mm",
             "andp_open_loop_rot_err_deg", "bc_pos_err_mm", "bc_rot_err_deg"});
  auto of_first_seed = [&](const std::string& method, const std::string& key) {
    return column(recs, method, "protocol", key, first_seed);
  };
  const auto andp_ope = of_first_seed("ANDP", "open_loop_final_position_error_mm");
  const auto andp_ore = of_first_seed("ANDP", "open_loop_final_orientation_error_deg");
  const auto andp_p = of_first_seed("ANDP", "percent_in_bowl");
  const auto bc_p = of_first_seed("BC", "percent_in_bowl");
  const auto andp_pe = of_first_seed("ANDP", "final_position_error_mm");
  const auto andp_re = of_first_seed("ANDP", "final_orientation_error_deg");
  const auto andp_tc = of_first_seed("ANDP", "time_to_converge_s");
  const auto bc_pe = of_first_seed("BC", "final_position_error_mm");
  const auto bc_re = of_first_seed("BC", "final_orientation_error_deg");
  for (int j = 0; j < R; ++j)
    per.add_row({static_cast<long long>(j + 1), paper_cell(j), andp_p[j], bc_p[j], andp_pe[j], andp_re[j],
                 andp_tc[j], andp_ope[j], andp_ore[j], bc_pe[j], bc_re[j]});
  return per;
}

// Every training seed's protocol replicates side by side (the same starts for every seed), below the paper's.
Table protocol_by_seed_table(const std::vector<json>& recs, const std::vector<uint64_t>& seeds, int R) {
  std::vector<std::string> columns = {"method", "seed"};
  for (int j = 0; j < R; ++j) columns.push_back("r" + std::to_string(j + 1));
  for (const char* c : {"p25", "median", "min", "converged"}) columns.push_back(c);
  Table by_seed(
      "Protocol replicates: % of spheres in the bowl per training seed (same starts for every seed)",
      columns);
  std::vector<Cell> paper_row = {std::string("paper (real robot)"), std::string("-")};
  for (int j = 0; j < R; ++j) paper_row.push_back(paper_cell(j));
  const andp::Summary ps = andp::summarize(kPaperReplicates);
  for (const Cell& c : std::vector<Cell>{ps.p25, ps.median, ps.min, std::string("-")}) paper_row.push_back(c);
  by_seed.add_row(paper_row);
  for (const std::string method : {"ANDP", "BC"})
    for (const uint64_t seed : seeds) {
      const auto v = column(recs, method, "protocol", "percent_in_bowl", seed);
      if (v.empty()) continue;
      const CountOf conv = converged_of(recs, method, "protocol", seed);
      std::vector<Cell> row = {method, static_cast<long long>(seed)};
      for (double x : v) row.push_back(x);
      const andp::Summary sm = andp::summarize(v);
      row.push_back(sm.p25);
      row.push_back(sm.median);
      row.push_back(sm.min);
      row.push_back(CountOf{conv.count, static_cast<long long>(v.size())});
      by_seed.add_row(row);
    }
  return by_seed;
}

// Does the arm do what the policy commands? Commanded twist of each control period against the achieved one.
Table tracking_table(const std::vector<json>& recs) {
  Table tracking("Tracking (ANDP protocol replicates): commanded vs achieved TCP twist, closest joint limit",
                 {"seed", "replicate", "linear_rms_mm_s", "linear_max_mm_s", "angular_rms_deg_s",
                  "angular_max_deg_s", "min_joint_limit_margin_rad", "joint", "min_slowdown",
                  "arm_world_contact_s", "first_arm_world_contact"});
  for (const auto& r : recs)
    if (r.at("method") == "ANDP" && r.at("set") == "protocol")
      tracking.add_row(
          {static_cast<long long>(r.at("train_seed").get<uint64_t>()),
           static_cast<long long>(r.at("replicate").get<int>() + 1),
           r.at("tracking_linear_rms_mm_s").get<double>(), r.at("tracking_linear_max_mm_s").get<double>(),
           r.at("tracking_angular_rms_deg_s").get<double>(), r.at("tracking_angular_max_deg_s").get<double>(),
           r.at("min_joint_limit_margin_rad").get<double>(),
           static_cast<long long>(r.at("min_joint_limit_joint").get<int>()),
           r.at("min_slowdown").get<double>(), r.at("arm_world_contact_s").get<double>(),
           r.at("first_arm_world_contact").get<std::string>()});
  return tracking;
}

// One row of a percentile table: the % in the bowl `v` of a method and set, of one seed or all (kAllSeeds);
// not `measured` (the paper's): no convergence or pose errors.
void add_percentile_row(Table& table, const std::vector<json>& recs, const std::vector<uint64_t>& seeds,
                        const std::string& method, const std::string& set, uint64_t seed,
                        const std::vector<double>& v, bool measured) {
  if (v.empty()) return;
  const andp::Summary sm = andp::summarize(v);
  const long long n = static_cast<long long>(v.size());
  long long below = 0;
  for (double x : v) below += x < 50;
  Cell seed_cell = static_cast<long long>(seed);
  if (seed == kAllSeeds)
    seed_cell = !measured          ? std::string("-")
                : seeds.size() > 1 ? std::string("all")
                                   : std::to_string(seeds[0]);
  if (!measured) {
    table.add_row({method, set, seed_cell, n, percentiles_of(v), sm.mean, sm.min, below, std::string("-"),
                   std::string("-"), std::string("-"), std::string("-")});
    return;
  }
  table.add_row({method, set, seed_cell, n, percentiles_of(v), sm.mean, sm.min, below,
                 CountOf{converged_of(recs, method, set, seed).count, n},
                 andp::percentile(column(recs, method, set, "final_position_error_mm", seed), 50),
                 andp::percentile(column(recs, method, set, "final_orientation_error_deg", seed), 50),
                 andp::percentile(column(recs, method, set, "time_to_converge_s", seed), 50)});
}

// The headline (pooled over the training seeds; the first percentile table is what the README shows), then
// the same per training seed.
void add_percentile_tables(const std::vector<json>& recs, const std::vector<uint64_t>& seeds,
                           andp::bench::Report& report) {
  const std::vector<std::string> pct_columns = {"method",
                                                "set",
                                                "seed",
                                                "n",
                                                "% in bowl (p25 / median / p75)",
                                                "mean",
                                                "min",
                                                "below_50",
                                                "converged",
                                                "median_pos_err_mm",
                                                "median_rot_err_deg",
                                                "median_t_converge_s"};
  Table pct("Percentiles (numpy-linear) of % in the bowl, final pose error, time to converge" +
                std::string(seeds.size() > 1 ? ": pooled over the training seeds" : ""),
            pct_columns);
  Table pct_by_seed(
      "Per training seed: % in the bowl (p25 / median / p75), final pose error, time to converge",
      pct_columns);
  add_percentile_row(pct, recs, seeds, "paper (real robot)", "protocol", kAllSeeds, kPaperReplicates, false);
  for (const std::string set : {"protocol", "sweep"})
    for (const std::string method : {"ANDP", "BC"}) {
      add_percentile_row(pct, recs, seeds, method, set, kAllSeeds,
                         column(recs, method, set, "percent_in_bowl"), true);
      for (const uint64_t seed : seeds)
        add_percentile_row(pct_by_seed, recs, seeds, method, set, seed,
                           column(recs, method, set, "percent_in_bowl", seed), true);
    }
  report.add_table(pct);
  if (seeds.size() > 1) report.add_table(pct_by_seed);
}

// The sweep runs not converged, per training seed: (by the field, by the arm).
using SweepMisses = std::map<uint64_t, std::pair<long long, long long>>;

// Every ANDP run of the sweep, with the open-loop rollout of the same field from the run's first pose: a run
// that does not converge although its open-loop rollout does is the arm's (tracking, limits, contacts); one
// whose open-loop rollout does not converge either is the field's (too slow or wrong within the duration).
Table sweep_runs_table(const Settings& s, const std::vector<json>& recs, SweepMisses& misses) {
  Table sweep_runs("Sweep runs (ANDP): closed loop on the arm vs the field integrated open loop",
                   {"seed", "run", "percent_in_bowl", "pos_err_mm", "rot_err_deg", "t_converge_s",
                    "converged", "open_loop_pos_err_mm", "open_loop_rot_err_deg", "open_loop_converged",
                    "not_converged_by", "min_singular_value", "tracking_linear_rms_mm_s",
                    "tracking_angular_rms_deg_s", "min_joint_limit_margin_rad", "joint", "min_slowdown",
                    "arm_world_contact_s", "first_arm_world_contact"});
  for (const auto& r : recs) {
    if (r.at("method") != "ANDP" || r.at("set") != "sweep") continue;
    const uint64_t seed = r.at("train_seed").get<uint64_t>();
    const double ol_pos = r.at("open_loop_final_position_error_mm").get<double>();
    const double ol_rot = r.at("open_loop_final_orientation_error_deg").get<double>();
    const bool ol_conv = ol_pos <= 1000 * s.converge_position && ol_rot <= s.converge_angle;
    const bool conv = r.at("converged").get<bool>();
    const double t_conv = r.at("time_to_converge_s").get<double>();
    std::string cause = "-";
    auto& m = misses[seed];
    if (!conv) {
      cause = ol_conv ? "arm" : "field";
      ++(ol_conv ? m.second : m.first);
    }
    sweep_runs.add_row(
        {static_cast<long long>(seed), static_cast<long long>(r.at("replicate").get<int>() + 1),
         r.at("percent_in_bowl").get<double>(), r.at("final_position_error_mm").get<double>(),
         r.at("final_orientation_error_deg").get<double>(),
         t_conv < 0 ? std::numeric_limits<double>::infinity() : t_conv, std::string(conv ? "yes" : "no"),
         ol_pos, ol_rot, std::string(ol_conv ? "yes" : "no"), cause, number(r.at("min_singular_value")),
         r.at("tracking_linear_rms_mm_s").get<double>(), r.at("tracking_angular_rms_deg_s").get<double>(),
         r.at("min_joint_limit_margin_rad").get<double>(),
         static_cast<long long>(r.at("min_joint_limit_joint").get<int>()), r.at("min_slowdown").get<double>(),
         r.at("arm_world_contact_s").get<double>(), r.at("first_arm_world_contact").get<std::string>()});
  }
  return sweep_runs;
}

// The sweep runs' table and a note of who missed: the field or the arm (nothing without sweep runs).
void add_sweep_runs(const Settings& s, const std::vector<json>& recs, andp::bench::Report& report) {
  SweepMisses misses;
  const Table sweep_runs = sweep_runs_table(s, recs, misses);
  if (sweep_runs.rows().empty()) return;
  report.add_table(sweep_runs);
  std::ostringstream why;
  long long field_total = 0, arm_total = 0;
  for (const auto& [seed, m] : misses) {
    field_total += m.first;
    arm_total += m.second;
  }
  why << "Sweep runs not converged (ANDP): " << field_total + arm_total << " of " << sweep_runs.rows().size()
      << "; by the field (its open-loop rollout misses the tolerance too) " << field_total
      << ", by the arm (the open-loop rollout converges) " << arm_total << ".";
  if (misses.size() > 1) {
    why << " Per training seed (field / arm):";
    for (const auto& [seed, m] : misses) why << " " << seed << ": " << m.first << " / " << m.second << ";";
  }
  report.add_note(why.str());
}

// Goals (not loosened), on every training seed: median 100 %, p25 >= 90 %, no replicate below 50 %, every
// ANDP rollout converges. Returns whether every ANDP rollout converged.
bool add_goals(const std::vector<json>& recs, const std::vector<uint64_t>& seeds,
               andp::bench::Report& report) {
  std::vector<std::string> goal_columns = {"goal"};
  for (const uint64_t seed : seeds) goal_columns.push_back("seed " + std::to_string(seed));
  goal_columns.push_back("met on every seed");
  Table goals("Goals (ANDP, protocol replicates; rollouts of protocol + sweep), per training seed",
              goal_columns);
  struct Goal {
    std::string name;
    std::vector<Cell> measured;
    bool met = true;
  };
  std::vector<Goal> goal_rows;
  for (const char* name : {"median = 100 %", "25th percentile >= 90 %", "no replicate below 50 %",
                           "every ANDP rollout (protocol + sweep) converges"})
    goal_rows.push_back(Goal{name, {}, true});
  long long all_conv = 0, n_andp = 0;
  for (const uint64_t seed : seeds) {
    const auto v = column(recs, "ANDP", "protocol", "percent_in_bowl", seed);
    const CountOf conv = converged_of(recs, "ANDP", "", seed);
    all_conv += conv.count;
    n_andp += conv.of;
    if (v.empty()) {
      for (int g = 0; g < 3; ++g) goal_rows[g].measured.push_back(std::string("-"));
    } else {
      const andp::Summary sa = andp::summarize(v);
      goal_rows[0].measured.push_back(sa.median);
      goal_rows[0].met = goal_rows[0].met && sa.median >= 100;
      goal_rows[1].measured.push_back(sa.p25);
      goal_rows[1].met = goal_rows[1].met && sa.p25 >= 90;
      goal_rows[2].measured.push_back(sa.min);
      goal_rows[2].met = goal_rows[2].met && sa.min >= 50;
    }
    goal_rows[3].measured.push_back(conv);
    goal_rows[3].met = goal_rows[3].met && conv.count == conv.of;
  }
  for (const Goal& g : goal_rows) {
    std::vector<Cell> row = {g.name};
    row.insert(row.end(), g.measured.begin(), g.measured.end());
    row.push_back(std::string(g.met ? "yes" : "no"));
    goals.add_row(row);
  }
  report.add_table(goals);
  return all_conv == n_andp;
}

// What "converged" means, where the starts come from, the scene and the training seeds.
std::string conditions_note(const Settings& s, const std::vector<uint64_t>& seeds) {
  std::ostringstream note;
  note << "Converged: final TCP within " << 1000 * s.converge_position << " mm and " << s.converge_angle
       << " deg of the attractor pose after " << s.duration
       << " s; time to converge = from the last sample outside that tolerance (inf: never). "
       << "Attractor = mean final demo position, chordal mean final orientation; orientation chart "
       << s.chart << ". Starts: one of the first three demo starts (round robin) + U(+-" << s.protocol_noise
       << ") rad per joint (protocol), U(+-" << s.sweep_noise
       << ") (sweep), the same for every training seed. " << s.particles
       << " spheres (r 6 mm, 1 g) per run, counted after a 1 s drain. ";
  if (seeds.size() > 1)
    note << "Training seeds " << seeds.front() << "-" << seeds.back()
         << ": the same demonstrations, different initial weights and mini-batch orders.";
  else
    note << "Training seed " << seeds.front() << ".";
  return note.str();
}

// A time series of 6-D states: "t" (samples) and "x" (rows of 6), the demos' from `t0` on (t - t0).
andp::plot::Series pose_series(const json& t_json, const json& xs, double t0) {
  const int n = static_cast<int>(t_json.size());
  andp::plot::Series series;
  series.t.resize(n);
  series.x.resize(6, n);
  for (int k = 0; k < n; ++k) {
    series.t[k] = t_json[k].get<double>() - t0;
    for (int i = 0; i < 6; ++i) series.x(i, k) = xs[k][i].get<double>();
  }
  return series;
}

// Figure: demos and protocol rollouts over time (PNG, and its data for the vector figure).
void add_time_series_figure(const json& setup_demos, const std::vector<json>& recs,
                            andp::bench::Report& report) {
  std::vector<andp::plot::Series> series;
  for (size_t d = 0; d < setup_demos.size(); ++d) {
    const json& t = setup_demos[d].at("t");
    andp::plot::Series demo = pose_series(t, setup_demos[d].at("x"), t.front().get<double>());
    demo.label = d == 0 ? "demos" : "";
    demo.colour = andp::plot::kDemoColour;
    demo.dashed = false;
    series.push_back(demo);
  }
  for (const auto& r : recs) {
    if (!r.contains("trajectory")) continue;
    const auto& tr = r.at("trajectory");
    const bool is_andp = r.at("method") == "ANDP";
    const bool first = r.at("replicate").get<int>() == 0;
    andp::plot::Series rollout = pose_series(tr.at("t"), tr.at("x"), 0.0);
    rollout.label = first ? (is_andp ? "ANDP rollouts" : "BC rollouts") : "";
    rollout.colour = is_andp ? andp::plot::kRolloutColour : cv::Scalar(44, 160, 44);
    rollout.dashed = !is_andp;
    series.push_back(rollout);
  }
  andp::plot::TimeSeriesPlotConfig pc;
  pc.dim_names = {"x [m]", "y [m]", "z [m]", "s r_x [m]", "s r_y [m]", "s r_z [m]"};
  pc.title = "Pouring: TCP pose (orientation relative to the attractor) - demos, ANDP and BC replicates";
  andp::plot::save_png(report.path("pouring_time_series.png"), andp::plot::plot_time_series(series, pc));
  // The same series for the vector figure (python/andp_figures): demos, then the replicates.
  std::vector<std::string> groups(setup_demos.size(), "demos");
  for (const auto& r : recs)
    if (r.contains("trajectory"))
      groups.push_back(r.at("method") == "ANDP" ? "ANDP rollouts" : "BC rollouts");
  andp::bench::write_time_series_csv(andp::bench::figure_data_path(report.dir(), "pouring_time_series"),
                                     series, groups, pc.dim_names, 150);
  report.add_figure("pouring_time_series.png", "TCP position and orientation coordinates over time");
}

// The video of the worst ANDP protocol replicate (record_video's record), or why there is none.
void add_video(const json& video, andp::bench::Report& report) {
  if (video.contains("video"))
    report.add_figure(video.at("video").get<std::string>(),
                      "The worst ANDP protocol replicate: training seed " + video.at("train_seed").dump() +
                          ", replicate " + std::to_string(video.at("replicate").get<int>() + 1) + ", " +
                          andp::bench::format_number(video.at("percent_in_bowl").get<double>()) +
                          " % in the bowl, ends " +
                          andp::bench::format_number(video.at("final_position_error_mm").get<double>()) +
                          " mm off (video, 25 fps, real time)");
  else if (video.contains("video_skipped"))
    report.add_note("Video skipped: " + video.at("video_skipped").get<std::string>());
  if (video.contains("note")) report.add_note(video.at("note").get<std::string>());
}

}  // namespace

bool summarize_pouring(const Settings& s, const json& setup, const std::vector<json>& recs, const json& video,
                       double require_fraction, bool require_converged, andp::bench::Report& report) {
  if (setup.is_null()) throw std::runtime_error("pouring: no setup record (no process ran a job)");
  const int R = s.replicates;
  std::vector<uint64_t> seeds;
  for (int t = 0; t < s.train_seeds; ++t) seeds.push_back(train_seed(s, t));
  const json& setup_demos = setup.at("demos");
  report.add_table(demos_table(setup_demos));
  report.add_table(training_table(recs, seeds));
  report.add_table(first_seed_table(recs, seeds.front(), R));
  if (R > 0) report.add_table(protocol_by_seed_table(recs, seeds, R));
  report.add_table(tracking_table(recs));
  add_percentile_tables(recs, seeds, report);
  add_sweep_runs(s, recs, report);
  const bool all_converged = add_goals(recs, seeds, report);
  report.add_note(conditions_note(s, seeds));
  if (R > 0) {
    save_replicate_figure(report.path("pouring_replicates.png"), recs, seeds, R);
    report.add_figure(
        "pouring_replicates.png",
        "% of the spheres in the bowl per protocol replicate: the paper's real robot and ANDP per "
        "training seed");
  }
  add_time_series_figure(setup_demos, recs, report);
  add_video(video, report);
  report.add_figure("demos.csv",
                    "The demonstrations (andp demo CSV: x y z [m], r_x r_y r_z [rad] rel. to the attractor)");

  bool ok = true;
  if (require_fraction >= 0)
    for (double v : column(recs, "ANDP", "protocol", "percent_in_bowl"))
      if (v < 100 * require_fraction) ok = false;
  if (require_converged && !all_converged) ok = false;
  return ok;
}

}  // namespace andp::bench::pouring
