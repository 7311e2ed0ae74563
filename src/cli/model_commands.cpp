#include <cmath>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include "andp/data/demo_csv.hpp"
#include "andp/data/demonstrations.hpp"
#include "andp/data/image_dataset.hpp"
#include "andp/data/pose_demos.hpp"
#include "andp/eval/certificate.hpp"
#include "andp/eval/evaluation.hpp"
#include "andp/eval/metrics.hpp"
#include "andp/eval/rollout.hpp"
#include "andp/io/model_io.hpp"
#include "andp/methods/bc/bc_model.hpp"
#include "andp/methods/dmp/dmp.hpp"
#include "andp/methods/image_input.hpp"
#include "andp/methods/lpvds/lpvds.hpp"
#include "andp/methods/seds/seds.hpp"
#include "andp/plot/plot.hpp"
#include "commands.hpp"
#include "common/input_file.hpp"
#include "common/run_info.hpp"
#include "demo_columns.hpp"
#include "option_checks.hpp"

namespace andp::cli {

Vec parse_vector(const std::string& text, const std::string& what, int expected_size) {
  std::vector<double> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(v))
      throw std::runtime_error(what + ": '" + item + "' is not a finite number");
    values.push_back(v);
  }
  if (expected_size >= 0 && static_cast<int>(values.size()) != expected_size)
    throw std::runtime_error(what + ": expected " + std::to_string(expected_size) +
                             " comma-separated values, got " + std::to_string(values.size()));
  return Eigen::Map<const Vec>(values.data(), values.size());
}

namespace {

// A model file, its path (for messages), the velocity estimation it was trained with and, for a pose policy,
// the orientation chart of its states.
struct LoadedModel {
  std::string path;
  ModelFile file;
  VelocityConfig velocity;
  std::optional<PoseConversion> pose;
};

// The velocity estimation the model was trained with (defaults where the file records none); a field of the
// wrong type or value is an error naming the model file.
VelocityConfig training_velocity(const LoadedModel& m) {
  if (!m.file.training.is_object() || !m.file.training.contains("velocity")) return VelocityConfig{};
  const std::string where = m.path + ": field 'training.velocity'";
  const VelocityConfig vc = read_config<VelocityConfig>(m.file.training.at("velocity"), where);
  if (vc.smoothing_window < 1 || vc.smoothing_window % 2 == 0 || vc.smoothing_window > 1'000'001)
    throw std::runtime_error(where + ": smoothing_window must be odd and >= 1");
  if (!(vc.trim_speed_fraction >= 0 && vc.trim_speed_fraction < 1))
    throw std::runtime_error(where + ": trim_speed_fraction must be in [0, 1)");
  return vc;
}

// The orientation chart a pose policy was trained with (training.orientation), if any.
std::optional<PoseConversion> training_pose(const LoadedModel& m) {
  if (!m.file.training.is_object() || !m.file.training.contains("orientation")) return std::nullopt;
  PoseConversion pc =
      pose_conversion_from_json(m.file.training.at("orientation"), m.path + ": field 'training.orientation'");
  if (pc.columns.first + 3 > m.file.controlled_dim())
    throw std::runtime_error(m.path + ": field 'training.orientation': first_state_row " +
                             std::to_string(pc.columns.first) +
                             " leaves no room for 3 orientation rows in the " +
                             std::to_string(m.file.controlled_dim()) + " controlled dimensions");
  return pc;
}

// A pose policy's demos in its states: the orientation columns it was trained on, through its chart.
DemoSet pose_states_for(const LoadedModel& m, const DemoSet& set) {
  const PoseConversion& pc = *m.pose;
  const auto oc = find_orientation_columns(set.state_names, set.source);
  if (!oc || oc->kind != pc.columns.kind || oc->first != pc.columns.first) {
    std::string names;
    for (const auto& n : pc.columns.names()) names += (names.empty() ? "" : ",") + n;
    throw std::runtime_error(
        set.source + ": " + m.path + " is a pose policy trained on the orientation columns " + names +
        " at state column " + std::to_string(pc.columns.first) + "; this file does not have them there");
  }
  return to_pose_states(set, *oc, pc.chart);
}

// Demos for a model: same state dimension, velocities estimated as at training time. A pose policy's demos
// are converted to its chart; an image model reads x_c only. The columns not read are named.
DemoSet load_demos_for(const LoadedModel& m, const std::string& path) {
  const VelocityConfig& vc = m.velocity;
  DemoSet set = load_demo_csv(path);
  if (m.pose)
    set = pose_states_for(m, set);
  else
    refuse_orientation_columns(set, m.path, "the model was trained without --orientation");
  std::vector<UnusedColumn> unused =
      unused_image_columns(set, false, "the commands read states; an image model's picture is --image");
  if (m.file.needs_image() && set.state_dim() > m.file.state_dim()) {
    // The image model's state is x_c: the further columns (x_nc at training) are not read.
    for (int k = m.file.state_dim(); k < set.state_dim(); ++k)
      unused.push_back({set.state_names[k], "not controlled: an image model sees the picture and x_c only"});
    set.state_names.resize(m.file.state_dim());
    for (auto& demo : set.demos) demo.x = Mat(demo.x.topRows(m.file.state_dim()));
  }
  report_unused_columns(path, unused);
  if (set.state_dim() != m.file.state_dim())
    throw std::runtime_error(path + " has " + std::to_string(set.state_dim()) +
                             " state columns but the model expects " + std::to_string(m.file.state_dim()));
  estimate_velocities(set, m.file.controlled_dim(), vc);
  return set;
}

// The states a check samples around: the demos if given, else the training data's bounding box.
Mat data_box(const LoadedModel& m, const std::string& demos_path) {
  if (!demos_path.empty()) return stack(load_demos_for(m, demos_path), m.file.controlled_dim()).x;
  const nlohmann::json& training = m.file.training;
  if (!training.is_object() || !training.contains("data") || !training.at("data").is_object() ||
      !training.at("data").contains("box_lo"))
    throw std::runtime_error(m.path + " records no training data box: pass --demos");
  const std::string field = m.path + ": field 'training.data.box_lo/box_hi'";
  Vec lo, hi;
  try {
    lo = read_json_vector(training.at("data"), "box_lo", m.file.state_dim());
    hi = read_json_vector(training.at("data"), "box_hi", m.file.state_dim());
  } catch (const std::exception& e) {
    throw std::runtime_error(m.path + ": training.data: " + e.what());
  }
  if ((hi.array() < lo.array()).any()) throw std::runtime_error(field + ": box_hi is below box_lo");
  Mat box(m.file.state_dim(), 2);
  box.col(0) = lo;
  box.col(1) = hi;
  return box;
}

// A warning when a state lies outside three times the model's training data box (about its centre: the box
// the certificate checks) in some dimension: the fit says nothing there (the proof still holds). Names the
// first such state, its dimension and how far out it is. Nothing when the model records no box.
void warn_outside_training_box(const LoadedModel& loaded, const std::vector<Vec>& states,
                               const std::string& what) {
  const ModelFile& m = loaded.file;
  const std::string& path = loaded.path;
  const nlohmann::json& t = m.training;
  if (!t.is_object() || !t.contains("data") || !t.at("data").is_object() || !t.at("data").contains("box_lo"))
    return;
  const Mat box = data_box(loaded, "");  // read and validated as check reads it
  const Vec lo = box.col(0), hi = box.col(1);
  const Vec margin = (hi - lo).cwiseMax(1e-12 * (1 + lo.cwiseAbs().maxCoeff()));
  int outside = 0, first = -1, dim = 0;
  double by = 0;
  for (size_t k = 0; k < states.size(); ++k) {
    const Vec over = (states[k] - hi - margin).cwiseMax(lo - margin - states[k]);
    Eigen::Index j = 0;
    if (over.maxCoeff(&j) > 0) {
      if (outside++ == 0) first = static_cast<int>(k), dim = static_cast<int>(j), by = over(j) + margin(j);
    }
  }
  if (outside == 0) return;
  const std::string name =
      dim < static_cast<int>(m.state_names.size()) ? m.state_names[dim] : "x" + std::to_string(dim);
  std::cerr << "warning: " << outside << " " << what << (outside == 1 ? "" : "s")
            << " outside 3x the training data box of " << path << " (first: #" << first << ", " << name << " "
            << states[first](dim) << ", " << by << " beyond [" << lo(dim) << ", " << hi(dim)
            << "]): the model was not fitted there, nor checked\n";
}

// Every command validates what it may use of the file's training record up front, so a broken field is
// named with the model file by `info` and `check` too, not only later by `eval`.
LoadedModel load(const std::string& path) {
  LoadedModel m{path, load_model(path), {}, std::nullopt};
  m.velocity = training_velocity(m);
  m.pose = training_pose(m);
  return m;
}

// eval, rollout and plot run the policy on states alone; an image model needs a picture at every step.
void require_state_model(const LoadedModel& m, const std::string& command) {
  if (m.file.needs_image())
    throw std::runtime_error("andp " + command + ": " + m.path + " is an image " + m.file.kind() +
                             " model, whose network needs a camera picture at every step; `andp check -m " +
                             m.path + " --image PICTURE` checks it with one fixed picture");
}

// check and plot need a velocity field over the model's state; a time-indexed DMP's velocity depends on its
// phase too (LiftedField).
void require_velocity_field(const LoadedModel& m, const std::string& command, const std::string& why) {
  if (m.file.needs_image()) return;  // require_state_model or the image path says what applies
  if (dynamic_cast<const LiftedField*>(m.file.make_policy().get()))
    throw std::runtime_error("andp " + command + ": " + m.path + " is a " + m.file.kind() +
                             " model, a time-indexed policy with no velocity field over its state (its phase "
                             "decides where it goes): " +
                             why + "; `andp rollout` and `andp eval` run it");
}

Integrator parse_integrator(const std::string& s) {
  try {
    return enum_from_name<Integrator>(nlohmann::json(s));  // the names of ANDP_ENUM_JSON in rollout.hpp
  } catch (const std::invalid_argument&) {
    throw std::runtime_error("--integrator must be euler or rk4, not '" + s + "'");
  }
}

struct ModelOptions {
  std::string model, demos, out, start, integrator = "euler", json, title, dims = "0,1", image;
  double dt = 0.01, box_scale = 3.0, horizon = 0;
  int steps = 1000, starts = 1000, max_steps = 0;
  bool time_series = false, dt_given = false, steps_given = false;
  uint64_t seed = 1;
};

// The step of a rollout: --dt, or 0.01 s lowered for an ANDP to a step its certificate covers (inside the
// Euler bound for Euler, half of it contracting fastest; resolving the fastest system for RK4).
double rollout_step(const ModelOptions& o, const ModelFile& m, Integrator integrator) {
  const auto andp = m.as<AndpModel>();
  if (!andp) return o.dt;
  const MatrixCertificate mc = certify_matrices(*andp);
  const bool euler = integrator == Integrator::kEuler;
  if (o.dt_given) {
    if (euler && !(o.dt < mc.euler_step_bound))
      std::cerr << "warning: --dt " << o.dt << " s is not below the model's certified Euler step bound "
                << "2 mu / sigma^2 = " << mc.euler_step_bound
                << " s: V = |R (x_c - x*)|^2 may increase along this Euler rollout\n";
    return o.dt;
  }
  if (!mc.premise) return o.dt;
  const double safe = euler ? 0.5 * mc.euler_step_bound : kStepResolution / mc.sigma;
  if (!(safe < o.dt)) return o.dt;
  std::cerr << "rollout: dt " << safe << " s ("
            << (euler ? "half the certified Euler bound" : std::to_string(kStepResolution) + " / sigma")
            << "; the default 0.01 s is above it)";
  if (euler)
    std::cerr << "; --integrator rk4 steps by " << std::min(0.01, kStepResolution / mc.sigma) << " s";
  std::cerr << "\n";
  return safe;
}

// Without --steps a rollout runs until x_c is within the convergence radius r of x* (the certificate's:
// 1 % of the training data's x_c extent) or until a horizon: for an ANDP 1.5 x the certificate's guaranteed
// time from this start, ln(cond(R) |x_c - x*| / r) / mu; for a model without a guarantee 100 s.
constexpr double kUnguaranteedHorizon = 100;
struct RolloutPlan {
  RolloutConfig config;
  std::string horizon_rule;
};
RolloutPlan rollout_plan(const ModelOptions& o, const LoadedModel& loaded, const Vec& start, double dt,
                         Integrator integrator, bool steps_given) {
  const ModelFile& m = loaded.file;
  RolloutPlan p;
  p.config.dt = dt;
  p.config.integrator = integrator;
  p.config.max_steps = o.steps;
  if (steps_given) {
    p.horizon_rule = "--steps " + std::to_string(o.steps);
    return p;
  }
  const double radius = convergence_radius(data_box(loaded, o.demos), m.controlled_dim(), 0.01);
  p.config.stop_radius = radius;
  double horizon = kUnguaranteedHorizon;
  std::ostringstream rule;
  rule << std::setprecision(4);
  const auto andp = m.as<AndpModel>();
  const MatrixCertificate mc = andp ? certify_matrices(*andp) : MatrixCertificate{};
  const double t_g = andp && mc.premise
                         ? guaranteed_time(mc.mu, mc.metric_condition,
                                           (start.head(m.controlled_dim()) - m.attractor()).norm(), radius)
                         : std::numeric_limits<double>::infinity();
  if (std::isfinite(t_g)) {
    horizon = std::max(kHorizonFactor * t_g, 10 * dt);
    rule << kHorizonFactor << " x the certificate's guaranteed time from this start (" << t_g << " s)";
  } else {
    rule << kUnguaranteedHorizon << " s (" << m.kind() << ": no guaranteed time)";
  }
  const double steps = std::ceil(horizon / dt - 1e-9);
  p.config.max_steps = static_cast<int>(std::min<double>(steps, kMaxRolloutSteps));
  if (steps > kMaxRolloutSteps) rule << ", cut to " << kMaxRolloutSteps << " steps";
  p.horizon_rule = rule.str();
  return p;
}

// A start: the file's columns (a pose model: position and its quaternion or rotation vector) to the state.
Vec start_state(const ModelOptions& o, const LoadedModel& loaded) {
  const ModelFile& m = loaded.file;
  if (!loaded.pose) return parse_vector(o.start, "--start", m.state_dim());
  const int columns = m.state_dim() + loaded.pose->columns.count() - 3;
  return pose_state_from_columns(parse_vector(o.start, "--start", columns), *loaded.pose, "--start");
}

int run_rollout(const ModelOptions& o) {
  require_distinct_output(o.out, "--out", {o.model, o.demos});
  const LoadedModel loaded = load(o.model);
  const ModelFile& m = loaded.file;
  require_state_model(loaded, "rollout");
  auto policy = m.make_policy();
  std::vector<Vec> starts;
  if (!o.start.empty()) starts.push_back(start_state(o, loaded));
  if (!o.demos.empty())
    for (const auto& demo : load_demos_for(loaded, o.demos).demos) starts.push_back(demo.x.col(0));
  if (starts.empty()) throw std::runtime_error("rollout needs --start or --demos");
  warn_outside_training_box(loaded, starts, "rollout start");
  const Integrator integrator = parse_integrator(o.integrator);
  const double dt = rollout_step(o, m, integrator);
  DemoSet out;
  out.state_names = m.state_names;
  if (out.state_names.empty())
    for (int k = 0; k < m.state_dim(); ++k) out.state_names.push_back("x" + std::to_string(k));
  if (loaded.pose) out.state_names = column_names_from_pose_state_names(out.state_names, *loaded.pose);
  out.source = o.out;
  for (size_t k = 0; k < starts.size(); ++k) {
    const RolloutPlan plan = rollout_plan(o, loaded, starts[k], dt, integrator, o.steps_given);
    Rollout r = rollout(*policy, starts[k], plan.config);
    const double final = (r.x.col(r.x.cols() - 1).head(m.controlled_dim()) - m.attractor()).norm();
    std::cerr << "rollout " << k << ": " << r.x.cols() << " samples over " << r.t(r.t.size() - 1) << " s, "
              << (r.stopped_early
                      ? "within r = " + std::to_string(plan.config.stop_radius) + " of the attractor"
                      : "stopped at the horizon: " + plan.horizon_rule)
              << "; final distance to the attractor " << final;
    if (loaded.pose)
      std::cerr << " (position "
                << (r.x.col(r.x.cols() - 1) - Vec(m.attractor())).head(loaded.pose->columns.first).norm()
                << ", rotation "
                << rotation_angle_to_attractor(r.x.col(r.x.cols() - 1), *loaded.pose) * 180 / M_PI << " deg)";
    std::cerr << "\n";
    Demonstration demo;
    demo.id = static_cast<int>(k);
    demo.t = r.t;
    const Mat states = r.x.topRows(m.state_dim());  // a DMP's rollout holds its lifted state
    demo.x = loaded.pose ? columns_from_pose_states(states, *loaded.pose) : states;
    out.demos.push_back(std::move(demo));
  }
  save_demo_csv(o.out, out);
  std::cout << "wrote " << o.out << "\n";
  return 0;
}

// What `andp check` reports of one model: the JSON record and the exit status (0 PASSED; 4 not certified,
// no defect found: the matrix part only, or the check over its step budget; 3 FAILED).
struct CheckOutcome {
  nlohmann::json json;
  int status = 3;
};

CheckOutcome certified(const Certificate& c, const std::string& header) {
  std::cout << header << to_text(c);
  return {to_json(c), c.passed ? 0 : c.over_budget ? 4 : 3};
}

// The picture an image model's network sees fixed during the rollouts (area-averaged to its input size).
FixedImageField image_field(ImageVelocityField& policy, const std::string& image) {
  const GreyPicture picture = load_grey_image(image, 0, 0, true, "--image");
  return FixedImageField(policy, network_pixels(picture.view(), policy.image_height(), policy.image_width()));
}

// An image ANDP without --image: the matrix part holds for every picture, but part (b) needs one.
CheckOutcome matrix_part_only(const ModelOptions& o, const AndpModel& andp, const ModelFile& m,
                              const Mat& data, const StabilityCheckConfig& cfg) {
  MatrixCertificate mc = certify_matrices(andp);
  add_guaranteed_time(mc, data.topRows(m.controlled_dim()), m.attractor(), cfg);
  std::cout << o.model << ": image ANDP: matrix part only, NOT certified (the rollouts need --image): "
            << "symmetric parts " << (mc.premise ? "positive definite" : "NOT positive definite") << "\n"
            << to_text(mc);
  return {{{"matrices", to_json(mc)}, {"passed", false}, {"matrix_part_only", true}}, mc.premise ? 4 : 3};
}

// A model with no stability structure (BC): the empirical check alone, over a plain horizon.
CheckOutcome empirical_only(const ModelOptions& o, const ModelFile& m, const Mat& data,
                            const StabilityCheckConfig& cfg) {
  StabilityCheck e;
  if (m.needs_image()) {
    if (o.image.empty())
      throw std::runtime_error(o.model + ": an image " + m.kind() + " model: the rollouts need --image");
    auto policy = m.make_image_policy();
    FixedImageField field = image_field(*policy, o.image);
    e = check_stability(field, data, m.attractor(), cfg);
    std::cout << o.model << " with image " << o.image << ":";
  } else {
    auto policy = m.make_policy();
    e = check_stability(*policy, data, m.attractor(), cfg);
    std::cout << o.model << ":";
  }
  const bool passed = e.converged == e.starts && e.monotone == e.starts;
  std::cout << " " << m.kind() << " model: no stability structure to certify; empirical check "
            << (passed ? "passed" : "FAILED") << "\n"
            << to_text(e);
  CheckOutcome out{{{"empirical", to_json(e)}, {"passed", passed}}, passed ? 0 : 3};
  if (m.needs_image()) out.json["image"] = o.image;
  return out;
}

int run_check(const ModelOptions& o) {
  require_distinct_output(o.json, "--json", {o.model, o.demos, o.image});
  const LoadedModel loaded = load(o.model);
  const ModelFile& m = loaded.file;
  require_velocity_field(loaded, "check", "it has no stability structure to certify");
  const Mat data = data_box(loaded, o.demos);
  StabilityCheckConfig cfg;
  cfg.starts = o.starts;
  cfg.box_scale = o.box_scale;
  cfg.seed = o.seed;
  cfg.horizon = o.horizon;      // 0: the certificate's default (covers the guaranteed time)
  cfg.dt = o.dt;                // 0: resolves the fastest system
  cfg.max_steps = o.max_steps;  // 0: the step budget (kCheckStepsPerRollout, kCheckStepBudget)
  if (!o.image.empty() && !m.needs_image())
    throw std::runtime_error("--image applies to an image model; " + o.model + " is a state " + m.kind() +
                             " model");
  CheckOutcome out;
  const auto andp = m.as<AndpModel>();
  const auto seds = m.as<SedsModel>();
  const auto lpvds = m.as<LpvdsModel>();
  if (!andp && !seds && !lpvds && cfg.horizon <= 0)
    cfg.horizon = 10.0;  // no guaranteed time to cover: a plain one
  if (andp && m.needs_image() && o.image.empty()) {
    out = matrix_part_only(o, *andp, m, data, cfg);
  } else if (andp && m.needs_image()) {
    auto policy = m.make_image_policy();
    FixedImageField field = image_field(*policy, o.image);
    out = certified(certify(*andp, field, data, cfg), o.model + " with image " + o.image + ": ");
    out.json["image"] = o.image;
  } else if (andp) {
    out = certified(certify(andp, data, cfg), o.model + ": ");
  } else if (seds) {
    // SEDS is stable by construction (every A_k + A_k^T negative definite): the same two-part certificate.
    out =
        certified(certify(seds, data, cfg),
                  o.model + ": SEDS (xdot = sum_k h_k(x) A_k (x - x*); the systems below are -A_k, R = I): ");
  } else if (lpvds) {
    // LPV-DS is stable by construction (every A_k^T P + P A_k negative definite): the proof in the metric R.
    out = certified(certify(lpvds, data, cfg),
                    o.model + ": LPV-DS (xdot = sum_k gamma_k(x) A_k (x - x*); the systems below are " +
                        "-R A_k R^-1 with P = R^T R): ");
  } else {
    out = empirical_only(o, m, data, cfg);
  }
  if (!o.json.empty()) {
    nlohmann::json j = out.json;
    j["model"] = o.model;
    j["config"] = {{"starts", cfg.starts},
                   {"box_scale", cfg.box_scale},
                   {"seed", cfg.seed},
                   {"horizon", cfg.horizon},
                   {"dt", cfg.dt}};
    write_file_atomic(o.json, j.dump(2) + "\n");
  }
  return out.status;
}

// A pose policy's errors in their own units: position (the state rows before the orientation, in the
// data's units) and rotation (the geodesic angle on SO(3), in degrees), never added together.
nlohmann::json pose_errors(const EvaluationReport& r, const DemoSet& set, const PoseConversion& pc,
                           std::ostream& os) {
  const int first = pc.columns.first;
  const double deg = 180 / M_PI;
  const auto rotations = [&](const Mat& x) {
    std::vector<Mat3> out;
    for (Eigen::Index j = 0; j < x.cols(); ++j) out.push_back(rotation_of_pose_state(x.col(j), pc));
    return out;
  };
  os << "pose errors (position in the data's units over rows 0.." << first - 1
     << ", rotation in degrees on SO(3)):\n"
     << "demo   pos-DTW/N  pos-final  rot-DTW/N[deg]  rot-final[deg]\n";
  nlohmann::json rows = nlohmann::json::array();
  double sums[4] = {0, 0, 0, 0};
  for (size_t k = 0; k < r.demos.size(); ++k) {
    const Mat& roll = r.demos[k].rollout;
    const Mat& demo = set.demos[k].x;
    const double v[4] = {
        first > 0 ? metrics::dtw_per_point(roll.topRows(first), demo.topRows(first)) : 0.0,
        first > 0 ? (roll.col(roll.cols() - 1).head(first) - demo.col(demo.cols() - 1).head(first)).norm()
                  : 0.0,
        deg * metrics::dtw_per_point_rotations(rotations(roll), rotations(demo)),
        deg * rotation_angle_to_attractor(roll.col(roll.cols() - 1), pc)};
    os << std::left << std::setw(5) << r.demos[k].demo_id << std::right;
    for (int q = 0; q < 4; ++q) {
      os << "  " << std::setw(q < 2 ? 9 : 14) << std::setprecision(4) << v[q];
      sums[q] += v[q] / static_cast<double>(r.demos.size());
    }
    os << "\n";
    rows.push_back({{"demo", r.demos[k].demo_id},
                    {"position_dtw_per_point", v[0]},
                    {"position_final_error", v[1]},
                    {"rotation_dtw_per_point_deg", v[2]},
                    {"rotation_final_error_deg", v[3]}});
  }
  os << "mean ";
  for (int q = 0; q < 4; ++q) os << "  " << std::setw(q < 2 ? 9 : 14) << sums[q];
  os << "\n(pos-final: to the demo's end; rot-final: to the attractor orientation R*)\n";
  return {{"demos", rows},
          {"position_dtw_per_point", sums[0]},
          {"position_final_error", sums[1]},
          {"rotation_dtw_per_point_deg", sums[2]},
          {"rotation_final_error_deg", sums[3]}};
}

int run_eval(const ModelOptions& o) {
  require_distinct_output(o.json, "--json", {o.model, o.demos});
  const LoadedModel loaded = load(o.model);
  const ModelFile& m = loaded.file;
  require_state_model(loaded, "eval");
  const DemoSet set = load_demos_for(loaded, o.demos);
  std::vector<Vec> samples;
  for (const auto& demo : set.demos)
    for (Eigen::Index j = 0; j < demo.x.cols(); ++j) samples.push_back(demo.x.col(j));
  warn_outside_training_box(loaded, samples, "demo sample");
  auto policy = m.make_policy();
  EvaluationConfig cfg;
  cfg.integrator = parse_integrator(o.integrator);
  const EvaluationReport r = evaluate_on_demos(*policy, set, m.attractor(), cfg);
  std::cout << o.model << " on " << o.demos << ":\n" << to_text(r);
  nlohmann::json pose;
  if (loaded.pose) {
    std::cout
        << "(a pose model: DTW/N, Frechet and final-dist above mix the data's units and the rotation rows; "
           "the pose errors below keep them apart)\n";
    pose = pose_errors(r, set, *loaded.pose, std::cout);
  }
  if (!o.json.empty()) {
    nlohmann::json j = to_json(r);
    j["model"] = o.model;
    j["demos"] = o.demos;
    if (loaded.pose) j["pose"] = pose;
    write_file_atomic(o.json, j.dump(2) + "\n");
  }
  return 0;
}

int run_plot(const ModelOptions& o) {
  const std::string ext = o.out.size() >= 4 ? o.out.substr(o.out.size() - 4) : "";
  if (ext != ".png" && ext != ".PNG")
    throw std::runtime_error("--out '" + o.out + "': andp plot writes PNG only; give a name ending in .png");
  require_distinct_output(o.out, "--out", {o.model, o.demos});
  const LoadedModel loaded = load(o.model);
  const ModelFile& m = loaded.file;
  require_state_model(loaded, "plot");
  require_velocity_field(loaded, "plot", "there are no streamlines to draw");
  auto policy = m.make_policy();
  std::vector<Mat> demos, rollouts;
  DemoSet set;
  if (!o.demos.empty()) {
    set = load_demos_for(loaded, o.demos);
    EvaluationConfig cfg;
    const EvaluationReport r = evaluate_on_demos(*policy, set, m.attractor(), cfg);
    for (size_t k = 0; k < set.demos.size(); ++k) {
      demos.push_back(set.demos[k].x);
      rollouts.push_back(r.demos[k].rollout);
    }
  }
  cv::Mat image;
  if (o.time_series) {
    if (demos.empty()) throw std::runtime_error("plot --time-series needs --demos");
    std::vector<plot::Series> series;
    for (size_t k = 0; k < demos.size(); ++k) {
      const auto& demo = set.demos[k];
      series.push_back({demo.t.array() - demo.t[0], demo.x.topRows(m.controlled_dim()),
                        k == 0 ? "demonstration" : "", plot::kDemoColour, true});
      const Mat& r = rollouts[k];
      const double dt = (demo.t[demo.samples() - 1] - demo.t[0]) / std::max(1, demo.samples() - 1);
      series.push_back({Vec::LinSpaced(r.cols(), 0.0, dt * (r.cols() - 1)), r.topRows(m.controlled_dim()),
                        k == 0 ? "rollout" : "", plot::kRolloutColour, false});
    }
    plot::TimeSeriesPlotConfig cfg;
    cfg.title = o.title.empty() ? o.model : o.title;
    for (int k = 0; k < m.controlled_dim(); ++k)
      cfg.dim_names.push_back(k < static_cast<int>(m.state_names.size()) ? m.state_names[k]
                                                                         : "x" + std::to_string(k));
    image = plot::plot_time_series(series, cfg);
  } else {
    const Vec dims = parse_vector(o.dims, "--dims", 2);
    if (dims[0] != std::floor(dims[0]) || dims[1] != std::floor(dims[1]) || dims[0] == dims[1])
      throw std::runtime_error("--dims must name two different controlled dimensions by index, got '" +
                               o.dims + "'");
    plot::FieldPlotConfig cfg;
    cfg.dim_x = static_cast<int>(dims[0]);
    cfg.dim_y = static_cast<int>(dims[1]);
    if (cfg.dim_x < 0 || cfg.dim_y < 0 || cfg.dim_x >= m.controlled_dim() || cfg.dim_y >= m.controlled_dim())
      throw std::runtime_error("--dims must name two controlled dimensions (0.." +
                               std::to_string(m.controlled_dim() - 1) + ")");
    cfg.title = o.title.empty() ? o.model : o.title;
    if (static_cast<int>(m.state_names.size()) == m.state_dim()) {
      cfg.x_label = m.state_names[cfg.dim_x];
      cfg.y_label = m.state_names[cfg.dim_y];
    }
    // Other state entries are held at the attractor (x_c) / the data's centre (x_nc) on the slice.
    Vec slice = Vec::Zero(m.state_dim());
    slice.head(m.controlled_dim()) = m.attractor();
    if (m.state_dim() > m.controlled_dim()) {
      const Mat box = data_box(loaded, o.demos);
      slice.tail(m.state_dim() - m.controlled_dim()) =
          box.rowwise().mean().tail(m.state_dim() - m.controlled_dim());
    }
    if (demos.empty()) throw std::runtime_error("plot needs --demos: they set the extent of the figure");
    image = plot::plot_field(*policy, demos, rollouts, cfg, &slice);
  }
  plot::save_png(o.out, image);
  std::cout << "wrote " << o.out << "\n";
  return 0;
}

int run_info(const ModelOptions& o) {
  const LoadedModel loaded = load(o.model);
  const ModelFile& m = loaded.file;
  std::cout << o.model << "\n  kind: " << m.kind() << "\n  state_dim: " << m.state_dim()
            << "\n  controlled_dim: " << m.controlled_dim() << "\n  attractor: " << m.attractor().transpose()
            << "\n";
  if (!m.state_names.empty()) {
    std::cout << "  state names:";
    for (const auto& n : m.state_names) std::cout << " " << n;
    std::cout << "\n";
  }
  if (const auto andp = m.as<AndpModel>()) {
    const auto& a = *andp;
    std::cout << "  systems N: " << a.config().num_systems << "\n  eps: " << a.config().eps
              << "\n  parameters: " << a.num_params() << "\n  network: " << a.network().to_json().at("kind")
              << " " << a.network().to_json().value("layers", nlohmann::json::array()).dump() << "\n";
    const MatrixCertificate c = certify_matrices(a);
    std::cout << "  min lambda_min(A_i + A_i^T): " << 2 * c.mu
              << " (positive definite: " << (c.positive_definite ? "yes" : "NO") << "), Euler step bound "
              << c.euler_step_bound << " s\n";
  } else if (const auto seds = m.as<SedsModel>()) {
    std::cout << "  SEDS components: " << seds->num_components()
              << "\n  max lambda_max(A_k + A_k^T): " << seds->max_symmetric_eigenvalues().maxCoeff() << "\n";
  } else if (const auto lpvds = m.as<LpvdsModel>()) {
    std::cout << "  LPV-DS components: " << lpvds->num_components()
              << "\n  max lambda_max(A_k^T P + P A_k): " << lpvds->max_lyapunov_eigenvalue() << "\n";
  } else if (const auto dmp = m.as<DmpModel>()) {
    const DmpModel::Params& p = dmp->params();
    std::cout << "  DMP (time-indexed): " << p.centers.size() << " bases per dimension, tau " << p.tau
              << " s, alpha_z " << p.alpha_z << ", beta_z " << p.beta_z << ", alpha_s " << p.alpha_s
              << ", forcing scaled by g - y0: " << (p.scale_by_amplitude ? "yes" : "no") << "\n";
  } else if (const auto bc = m.as<BcModel>(); bc && bc->needs_image()) {
    std::cout << "  parameters: " << bc->num_params() << "\n  network: cnn " << bc->network().to_json().dump()
              << "\n";
  } else if (bc) {
    std::cout << "  parameters: " << bc->num_params()
              << "\n  network: " << bc->network().to_json().at("layers").dump() << "\n";
  }
  if (loaded.pose) {
    const Eigen::IOFormat row(Eigen::FullPrecision, Eigen::DontAlignCols, ", ", "; ", "", "", "[", "]");
    const PoseConversion& pc = *loaded.pose;
    std::cout << "  orientation: " << pc.columns.kind_name() << " columns -> chart "
              << to_string(pc.chart.chart) << " x rotation scale " << pc.chart.rotation_scale
              << " in state rows " << pc.columns.first << ".." << pc.columns.first + 2
              << ", R* = " << pc.chart.R_star.format(row) << "\n";
  }
  if (m.training.contains("result")) std::cout << "  training: " << m.training.at("result").dump() << "\n";
  if (!m.provenance.is_null()) std::cout << "  provenance: " << m.provenance.dump() << "\n";
  return 0;
}

CLI::App* add_model_command(CLI::App& app, const std::string& name, const std::string& help,
                            std::shared_ptr<ModelOptions> o) {
  auto* cmd = app.add_subcommand(name, help);
  cmd->add_option("-m,--model", o->model, "Model file written by `andp train`")->required();
  return cmd;
}

}  // namespace

void register_rollout(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<ModelOptions>();
  auto* cmd =
      add_model_command(app, "rollout", "Integrate the learned system; writes a CSV in the demo format", o);
  cmd->add_option("--start", o->start,
                  "Start state, comma-separated, in the demo file's columns (a pose model: the position and "
                  "its quaternion or rotation vector)");
  cmd->add_option("--demos", o->demos, "Also start from every demo's first state");
  cmd->add_option("-o,--out", o->out, "Output CSV")->required();
  auto* dt =
      cmd->add_option("--dt", o->dt, "Step [s] (ANDP: default lowered to a step the certificate covers)")
          ->capture_default_str()
          ->check(positive_finite());
  auto* steps = cmd->add_option("--steps", o->steps,
                                "Exactly this many steps (default: until within the convergence radius, or a "
                                "horizon of 1.5 x the certificate's guaranteed time)")
                    ->check(CLI::Range(1, kMaxRolloutSteps));
  cmd->add_option("--integrator", o->integrator, "euler or rk4")
      ->capture_default_str()
      ->check(CLI::IsMember({"euler", "rk4"}));
  cmd->callback([o, dt, steps, &commands] {
    o->dt_given = dt->count() > 0;
    o->steps_given = steps->count() > 0;
    commands.selected = [o] { return run_rollout(*o); };
  });
}

void register_check(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<ModelOptions>();
  auto* cmd = add_model_command(app, "check",
                                "Stability certificate: eigenvalues, Euler bound, random-start rollouts", o);
  cmd->add_option("--demos", o->demos, "Sample starts around these demos (default: the training data box)");
  cmd->add_option("--starts", o->starts, "Random starts")
      ->capture_default_str()
      ->check(CLI::Range(1, 1'000'000));
  cmd->add_option("--box-scale", o->box_scale, "Box size relative to the data's extent")
      ->capture_default_str()
      ->check(positive_finite());
  cmd->add_option("--seed", o->seed, "Seed of the random starts")->capture_default_str();
  cmd->add_option("--json", o->json, "Also write the certificate as JSON");
  o->dt = 0;
  cmd->add_option("--horizon", o->horizon,
                  "Seconds per rollout (default: 1.5 x the guaranteed time to reach the radius; others 10 s)")
      ->check(positive_finite());
  cmd->add_option("--dt", o->dt, "RK4 step [s] (default: 0.25 / sigma, which resolves the fastest system)")
      ->check(positive_finite());
  cmd->add_option(
      "--image", o->image,
      "Image ANDP: grey picture the network sees during the rollouts (area-averaged to its size)");
  cmd->add_option(
         "--max-steps", o->max_steps,
         "Steps per rollout at most (default: 1e5, and 1e8 over all starts); a check cut short with starts "
         "outside the radius is NOT CHECKED, exit 4")
      ->check(CLI::Range(1, kMaxRolloutSteps));
  cmd->callback([o, &commands] { commands.selected = [o] { return run_check(*o); }; });
}

void register_eval(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<ModelOptions>();
  auto* cmd = add_model_command(app, "eval",
                                "Metrics against demonstrations (velocity errors, DTW, Frechet, ...)", o);
  cmd->add_option("--demos", o->demos, "Demonstration CSV")->required();
  cmd->add_option("--integrator", o->integrator, "euler or rk4")
      ->capture_default_str()
      ->check(CLI::IsMember({"euler", "rk4"}));
  cmd->add_option("--json", o->json, "Also write the report as JSON");
  cmd->callback([o, &commands] { commands.selected = [o] { return run_eval(*o); }; });
}

void register_plot(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<ModelOptions>();
  auto* cmd = add_model_command(app, "plot", "PNG of the field's streamlines with demos and rollouts", o);
  cmd->add_option("--demos", o->demos, "Demonstrations to draw (their rollouts are drawn too)");
  cmd->add_option("-o,--out", o->out, "Output PNG")->required();
  cmd->add_option("--dims", o->dims, "Two controlled dimensions to draw, e.g. 0,1")->capture_default_str();
  cmd->add_option("--title", o->title, "Figure title");
  cmd->add_flag("--time-series", o->time_series, "Plot x_c over time (rollouts against demos) instead");
  cmd->callback([o, &commands] { commands.selected = [o] { return run_plot(*o); }; });
}

void register_info(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<ModelOptions>();
  add_model_command(app, "info", "Describe a model file", o);
  app.get_subcommand("info")->callback([o, &commands] { commands.selected = [o] { return run_info(*o); }; });
}

}  // namespace andp::cli
