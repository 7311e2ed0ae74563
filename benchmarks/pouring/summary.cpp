#include <limits>
#include <sstream>

#include "andp/eval/statistics.hpp"
#include "andp/plot/plot.hpp"
#include "pouring/pouring.hpp"
#include "support/figure_data.hpp"

namespace andp::bench::pouring {
namespace {

std::vector<double> column(const std::vector<json>& recs, const std::string& method, const std::string& set,
                           const std::string& key) {
  std::vector<double> v;
  for (const auto& r : recs)
    if (r.at("method") == method && r.at("set") == set) {
      const double x = r.at(key).get<double>();
      v.push_back(x < 0 ? std::numeric_limits<double>::infinity() : x);  // -1 time: never converged
    }
  return v;
}

// A number of the setup record; a shard file holds a non-finite one as null.
double number(const json& j) {
  return j.is_number() ? j.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

bool summarize_pouring(const Settings& s, const json& setup, const std::vector<json>& recs, const json& video,
                       double require_fraction, bool require_converged, andp::bench::Report& report) {
  if (setup.is_null()) throw std::runtime_error("pouring: no setup record (no process ran a job)");
  const int R = s.replicates;
  const json& setup_demos = setup.at("demos");
  // Demonstrations and training.
  Table demos("Demonstrations (scripted expert, recorded at 100 Hz, motionless head/tail trimmed)",
              {"demo", "start", "duration_s", "samples", "percent_in_bowl"});
  for (size_t d = 0; d < setup_demos.size(); ++d) {
    const std::vector<double> t = setup_demos[d].at("t").get<std::vector<double>>();
    demos.add_row({static_cast<long long>(d + 1), std::string("demo start ") + std::to_string(d + 1),
                   t.back() - t.front(), static_cast<long long>(t.size()),
                   100 * setup_demos[d].at("fraction_in_bowl").get<double>()});
  }
  report.add_table(demos);
  Table train("Training (AdamW, paper sizes 6-128-64-32, N = 4 for ANDP)",
              {"method", "params", "epochs", "train_loss", "validation_loss", "seconds"});
  for (const std::string method : {"ANDP", "BC"}) {
    const json& r = setup.at("training").at(method);
    train.add_row({method, r.at("params").get<long long>(), r.at("epochs").get<long long>(),
                   number(r.at("train_loss")), number(r.at("validation_loss")), number(r.at("seconds"))});
  }
  report.add_table(train);

  // Per-replicate protocol table beside the paper's.
  Table per("Protocol replicates: % of spheres in the bowl (paper: real robot, plastic objects)",
            {"replicate", "paper_percent", "andp_percent", "bc_percent", "andp_pos_err_mm",
             "andp_rot_err_deg", "andp_t_converge_s", "andp_open_loop_pos_err_mm",
             "andp_open_loop_rot_err_deg", "bc_pos_err_mm", "bc_rot_err_deg"});
  const auto andp_ope = column(recs, "ANDP", "protocol", "open_loop_final_position_error_mm");
  const auto andp_ore = column(recs, "ANDP", "protocol", "open_loop_final_orientation_error_deg");
  const auto andp_p = column(recs, "ANDP", "protocol", "percent_in_bowl");
  const auto bc_p = column(recs, "BC", "protocol", "percent_in_bowl");
  const auto andp_pe = column(recs, "ANDP", "protocol", "final_position_error_mm");
  const auto andp_re = column(recs, "ANDP", "protocol", "final_orientation_error_deg");
  const auto andp_tc = column(recs, "ANDP", "protocol", "time_to_converge_s");
  const auto bc_pe = column(recs, "BC", "protocol", "final_position_error_mm");
  const auto bc_re = column(recs, "BC", "protocol", "final_orientation_error_deg");
  for (int j = 0; j < R; ++j)
    per.add_row({static_cast<long long>(j + 1),
                 j < static_cast<int>(kPaperReplicates.size()) ? andp::bench::Cell(kPaperReplicates[j])
                                                               : andp::bench::Cell(std::string("-")),
                 andp_p[j], bc_p[j], andp_pe[j], andp_re[j], andp_tc[j], andp_ope[j], andp_ore[j], bc_pe[j],
                 bc_re[j]});
  report.add_table(per);

  // Does the arm do what the policy commands? Commanded twist of each control period against the achieved
  // one.
  Table tracking("Tracking (ANDP protocol replicates): commanded vs achieved TCP twist, closest joint limit",
                 {"replicate", "linear_rms_mm_s", "linear_max_mm_s", "angular_rms_deg_s", "angular_max_deg_s",
                  "min_joint_limit_margin_rad", "joint", "min_slowdown", "arm_world_contact_s",
                  "first_arm_world_contact"});
  for (const auto& r : recs)
    if (r.at("method") == "ANDP" && r.at("set") == "protocol")
      tracking.add_row(
          {static_cast<long long>(r.at("replicate").get<int>() + 1),
           r.at("tracking_linear_rms_mm_s").get<double>(), r.at("tracking_linear_max_mm_s").get<double>(),
           r.at("tracking_angular_rms_deg_s").get<double>(), r.at("tracking_angular_max_deg_s").get<double>(),
           r.at("min_joint_limit_margin_rad").get<double>(),
           static_cast<long long>(r.at("min_joint_limit_joint").get<int>()),
           r.at("min_slowdown").get<double>(), r.at("arm_world_contact_s").get<double>(),
           r.at("first_arm_world_contact").get<std::string>()});
  report.add_table(tracking);

  Table pct("Percentiles (numpy-linear) of % in the bowl, final pose error, time to converge",
            {"method", "set", "n", "% in bowl (p25 / median / p75)", "mean", "min", "below_50", "converged",
             "median_pos_err_mm", "median_rot_err_deg", "median_t_converge_s"});
  auto add = [&](const std::string& method, const std::string& set, const std::vector<double>& v,
                 const std::vector<json>* rs) {
    if (v.empty()) return;
    const andp::Summary sm = andp::summarize(v);
    const long long n = static_cast<long long>(v.size());
    long long below = 0;
    for (double x : v) below += x < 50;
    if (!rs) {
      pct.add_row({method, set, n, percentiles_of(v), sm.mean, sm.min, below, std::string("-"),
                   std::string("-"), std::string("-"), std::string("-")});
      return;
    }
    long long conv = 0;
    for (const auto& r : *rs)
      if (r.at("method") == method && r.at("set") == set) conv += r.at("converged").get<bool>();
    pct.add_row({method, set, n, percentiles_of(v), sm.mean, sm.min, below, CountOf{conv, n},
                 andp::percentile(column(recs, method, set, "final_position_error_mm"), 50),
                 andp::percentile(column(recs, method, set, "final_orientation_error_deg"), 50),
                 andp::percentile(column(recs, method, set, "time_to_converge_s"), 50)});
  };
  add("paper (real robot)", "protocol", kPaperReplicates, nullptr);
  for (const std::string set : {"protocol", "sweep"})
    for (const std::string method : {"ANDP", "BC"})
      add(method, set, column(recs, method, set, "percent_in_bowl"), &recs);
  report.add_table(pct);

  // Every ANDP run of the sweep, with the open-loop rollout of the same field from the run's first pose: a
  // run that does not converge although its open-loop rollout does is the arm's (tracking, limits, contacts);
  // one whose open-loop rollout does not converge either is the field's (too slow or wrong within the
  // duration).
  Table sweep_runs("Sweep runs (ANDP): closed loop on the arm vs the field integrated open loop",
                   {"run", "percent_in_bowl", "pos_err_mm", "rot_err_deg", "t_converge_s", "converged",
                    "open_loop_pos_err_mm", "open_loop_rot_err_deg", "open_loop_converged",
                    "not_converged_by", "min_singular_value", "tracking_linear_rms_mm_s",
                    "tracking_angular_rms_deg_s", "min_joint_limit_margin_rad", "joint", "min_slowdown",
                    "arm_world_contact_s", "first_arm_world_contact"});
  long long field_misses = 0, arm_misses = 0;
  for (const auto& r : recs) {
    if (r.at("method") != "ANDP" || r.at("set") != "sweep") continue;
    const double ol_pos = r.at("open_loop_final_position_error_mm").get<double>();
    const double ol_rot = r.at("open_loop_final_orientation_error_deg").get<double>();
    const bool ol_conv = ol_pos <= 1000 * s.converge_position && ol_rot <= s.converge_angle;
    const bool conv = r.at("converged").get<bool>();
    const double t_conv = r.at("time_to_converge_s").get<double>();
    std::string cause = "-";
    if (!conv) {
      cause = ol_conv ? "arm" : "field";
      ++(ol_conv ? arm_misses : field_misses);
    }
    sweep_runs.add_row(
        {static_cast<long long>(r.at("replicate").get<int>() + 1), r.at("percent_in_bowl").get<double>(),
         r.at("final_position_error_mm").get<double>(), r.at("final_orientation_error_deg").get<double>(),
         t_conv < 0 ? std::numeric_limits<double>::infinity() : t_conv, std::string(conv ? "yes" : "no"),
         ol_pos, ol_rot, std::string(ol_conv ? "yes" : "no"), cause, number(r.at("min_singular_value")),
         r.at("tracking_linear_rms_mm_s").get<double>(), r.at("tracking_angular_rms_deg_s").get<double>(),
         r.at("min_joint_limit_margin_rad").get<double>(),
         static_cast<long long>(r.at("min_joint_limit_joint").get<int>()), r.at("min_slowdown").get<double>(),
         r.at("arm_world_contact_s").get<double>(), r.at("first_arm_world_contact").get<std::string>()});
  }
  if (!sweep_runs.rows().empty()) {
    report.add_table(sweep_runs);
    std::ostringstream why;
    why << "Sweep runs not converged (ANDP): " << field_misses + arm_misses << " of "
        << sweep_runs.rows().size() << "; by the field (its open-loop rollout misses the tolerance too) "
        << field_misses << ", by the arm (the open-loop rollout converges) " << arm_misses << ".";
    report.add_note(why.str());
  }

  // Goals (not loosened): median 100 %, p25 >= 90 %, no replicate below 50 %, every ANDP rollout converges.
  Table goals("Goals (ANDP, protocol replicates)", {"goal", "measured", "met"});
  const andp::Summary sa = andp::summarize(andp_p);
  long long all_conv = 0, n_andp = 0;
  for (const auto& r : recs)
    if (r.at("method") == "ANDP") {
      ++n_andp;
      all_conv += r.at("converged").get<bool>();
    }
  goals.add_row({std::string("median = 100 %"), sa.median, std::string(sa.median >= 100 ? "yes" : "no")});
  goals.add_row({std::string("25th percentile >= 90 %"), sa.p25, std::string(sa.p25 >= 90 ? "yes" : "no")});
  goals.add_row({std::string("no replicate below 50 %"), sa.min, std::string(sa.min >= 50 ? "yes" : "no")});
  goals.add_row({std::string("every ANDP rollout (protocol + sweep) converges"), CountOf{all_conv, n_andp},
                 std::string(all_conv == n_andp ? "yes" : "no")});
  report.add_table(goals);
  std::ostringstream note;
  note << "Converged: final TCP within " << 1000 * s.converge_position << " mm and " << s.converge_angle
       << " deg of the attractor pose after " << s.duration
       << " s; time to converge = from the last sample outside that tolerance (inf: never). "
       << "Attractor = mean final demo position, chordal mean final orientation; orientation chart "
       << s.chart << ". Starts: demo start (round robin) + U(+-" << s.protocol_noise
       << ") rad per joint (protocol), U(+-" << s.sweep_noise << ") (sweep). " << s.particles
       << " spheres (r 6 mm, 1 g) per run, counted after a 1 s drain.";
  report.add_note(note.str());

  // Figure: demos and protocol rollouts over time.
  std::vector<andp::plot::Series> series;
  for (size_t d = 0; d < setup_demos.size(); ++d) {
    const std::vector<double> t = setup_demos[d].at("t").get<std::vector<double>>();
    const json& xs = setup_demos[d].at("x");
    Vec t0(t.size());
    Mat x(6, t.size());
    for (size_t k = 0; k < t.size(); ++k) {
      t0[k] = t[k] - t.front();
      for (int i = 0; i < 6; ++i) x(i, k) = xs[k][i].get<double>();
    }
    series.push_back({t0, x, d == 0 ? "demos" : "", andp::plot::kDemoColour, false});
  }
  for (const auto& r : recs) {
    if (!r.contains("trajectory")) continue;
    const auto& tr = r.at("trajectory");
    const int n = static_cast<int>(tr.at("t").size());
    Vec t(n);
    Mat x(6, n);
    for (int k = 0; k < n; ++k) {
      t[k] = tr.at("t")[k].get<double>();
      for (int i = 0; i < 6; ++i) x(i, k) = tr.at("x")[k][i].get<double>();
    }
    const bool is_andp = r.at("method") == "ANDP";
    const bool first = r.at("replicate").get<int>() == 0;
    series.push_back({t, x, first ? (is_andp ? "ANDP rollouts" : "BC rollouts") : "",
                      is_andp ? andp::plot::kRolloutColour : cv::Scalar(44, 160, 44), !is_andp});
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

  if (video.contains("video"))
    report.add_figure(video.at("video").get<std::string>(),
                      "ANDP protocol replicate 1 (video, 25 fps, real time)");
  else if (video.contains("video_skipped"))
    report.add_note("Video skipped: " + video.at("video_skipped").get<std::string>());
  report.add_figure("demos.csv",
                    "The demonstrations (andp demo CSV: x y z [m], r_x r_y r_z [rad] rel. to the attractor)");

  bool ok = true;
  if (require_fraction >= 0)
    for (double v : andp_p)
      if (v < 100 * require_fraction) ok = false;
  if (require_converged && all_conv != n_andp) ok = false;
  return ok;
}

}  // namespace andp::bench::pouring
