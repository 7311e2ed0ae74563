#include "andp/data/pose_demos.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

namespace andp {
namespace {

const std::vector<std::string> kRotationVectorNames = {"rx", "ry", "rz"};
const std::vector<std::string> kQuaternionNames = {"qw", "qx", "qy", "qz"};
const std::vector<std::string> kRowNames = {"r_x", "r_y", "r_z"};

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ",") + n;
  return out;
}

// The block of `names` in state_names: nullopt if none is there; throws unless all are, adjacent, in order.
std::optional<int> find_block(const std::vector<std::string>& state_names,
                              const std::vector<std::string>& names, const std::string& source) {
  std::vector<int> at;
  for (const auto& n : names) {
    const auto it = std::find(state_names.begin(), state_names.end(), n);
    at.push_back(it == state_names.end() ? -1 : static_cast<int>(it - state_names.begin()));
  }
  if (std::all_of(at.begin(), at.end(), [](int k) { return k < 0; })) return std::nullopt;
  for (size_t k = 0; k < names.size(); ++k)
    if (at[k] < 0)
      throw std::runtime_error(source + ": orientation column '" + names[k] +
                               "' is missing (an orientation is " + "the adjacent columns " + joined(names) +
                               ")");
  for (size_t k = 1; k < names.size(); ++k)
    if (at[k] != at[0] + static_cast<int>(k))
      throw std::runtime_error(source + ": orientation columns " + joined(names) +
                               " must be adjacent and in this order; column '" + names[k] +
                               "' is not after '" + names[k - 1] + "'");
  return at[0];
}

Mat3 checked_rotation(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) throw std::runtime_error(where + ": must be 3 rows of 3 numbers");
  Mat3 R;
  for (int r = 0; r < 3; ++r) {
    if (!j[r].is_array() || j[r].size() != 3)
      throw std::runtime_error(where + ": must be 3 rows of 3 numbers");
    for (int c = 0; c < 3; ++c) {
      if (!j[r][c].is_number()) throw std::runtime_error(where + ": must be 3 rows of 3 numbers");
      R(r, c) = j[r][c].get<double>();
    }
  }
  if (!R.allFinite() || !((R.transpose() * R - Mat3::Identity()).norm() < 1e-6) ||
      !(std::abs(R.determinant() - 1) < 1e-6))
    throw std::runtime_error(where + ": is not a rotation (orthonormal with determinant 1, to 1e-6)");
  return R;
}

}  // namespace

std::vector<std::string> OrientationColumns::names() const {
  return kind == OrientationColumnsKind::kQuaternion ? kQuaternionNames : kRotationVectorNames;
}

std::string OrientationColumns::kind_name() const {
  return kind == OrientationColumnsKind::kQuaternion ? "quaternion" : "rotation_vector";
}

std::optional<OrientationColumns> find_orientation_columns(const std::vector<std::string>& state_names,
                                                           const std::string& source) {
  const std::optional<int> rv = find_block(state_names, kRotationVectorNames, source);
  const std::optional<int> q = find_block(state_names, kQuaternionNames, source);
  if (rv && q)
    throw std::runtime_error(source + ": both a rotation vector (rx,ry,rz) and a quaternion (qw,qx,qy,qz): " +
                             "give one orientation");
  if (!rv && !q) return std::nullopt;
  OrientationColumns c;
  c.kind = q ? OrientationColumnsKind::kQuaternion : OrientationColumnsKind::kRotationVector;
  c.first = q ? *q : *rv;
  return c;
}

Mat3 rotation_from_columns(const Eigen::Ref<const Vec>& values, OrientationColumnsKind kind,
                           const std::string& what) {
  const int n = kind == OrientationColumnsKind::kQuaternion ? 4 : 3;
  if (values.size() != n)
    throw std::invalid_argument(what + ": " + std::to_string(values.size()) +
                                " orientation values, expected " + std::to_string(n));
  if (!values.allFinite()) throw std::runtime_error(what + ": orientation values must be finite");
  if (kind == OrientationColumnsKind::kRotationVector) return so3_exp(values);
  const double norm = values.norm();
  if (!(std::abs(norm - 1) <= kQuaternionNormTolerance))
    throw std::runtime_error(what + ": the quaternion (qw,qx,qy,qz) has norm " + std::to_string(norm) +
                             "; a unit quaternion is needed (norm 1 within " +
                             std::to_string(kQuaternionNormTolerance) + ")");
  const Eigen::Quaterniond q(values[0] / norm, values[1] / norm, values[2] / norm, values[3] / norm);
  return q.toRotationMatrix();
}

Mat3 chordal_mean(const std::vector<Mat3>& rotations) {
  if (rotations.empty()) throw std::invalid_argument("chordal_mean: no rotations");
  Mat3 sum = Mat3::Zero();
  for (const Mat3& R : rotations) sum += R;
  return nearest_rotation(sum);
}

Vec3 pose_orientation_rows(const Mat3& R, const PoseChart& chart) {
  return chart.rotation_scale * orientation_coordinates(R, chart.R_star, chart.chart);
}

Mat pose_states(const std::vector<Vec3>& positions, const std::vector<Mat3>& rotations,
                const PoseChart& chart) {
  if (positions.size() != rotations.size())
    throw std::invalid_argument("pose_states: " + std::to_string(positions.size()) + " positions but " +
                                std::to_string(rotations.size()) + " rotations");
  Mat x(6, static_cast<Eigen::Index>(positions.size()));
  for (size_t k = 0; k < positions.size(); ++k) {
    x.col(k).head<3>() = positions[k];
    x.col(k).tail<3>() = pose_orientation_rows(rotations[k], chart);
  }
  return x;
}

namespace {

std::string sample_context(const DemoSet& set, const Demonstration& demo, int j,
                           const OrientationColumns& c) {
  return set.source + ": demo " + std::to_string(demo.id) + ", sample " + std::to_string(j) +
         " (t = " + std::to_string(demo.t[j]) + " s), columns " + joined(c.names());
}

void check_block(const DemoSet& set, const OrientationColumns& c) {
  if (c.first < 0 || c.first + c.count() > set.state_dim())
    throw std::invalid_argument(set.source + ": orientation columns " + joined(c.names()) +
                                " at state column " + std::to_string(c.first) + " do not fit the " +
                                std::to_string(set.state_dim()) + " state columns");
}

}  // namespace

std::vector<Mat3> final_orientations(const DemoSet& set, const OrientationColumns& columns) {
  check_block(set, columns);
  std::vector<Mat3> out;
  for (const auto& demo : set.demos) {
    const int j = demo.samples() - 1;
    out.push_back(rotation_from_columns(demo.x.col(j).segment(columns.first, columns.count()), columns.kind,
                                        sample_context(set, demo, j, columns)));
  }
  return out;
}

DemoSet to_pose_states(const DemoSet& set, const OrientationColumns& columns, const PoseChart& chart) {
  check_block(set, columns);
  const int n = columns.count(), first = columns.first, rest = set.state_dim() - first - n;
  DemoSet out = set;
  out.state_names.erase(out.state_names.begin() + first, out.state_names.begin() + first + n);
  out.state_names.insert(out.state_names.begin() + first, kRowNames.begin(), kRowNames.end());
  for (size_t d = 0; d < set.demos.size(); ++d) {
    const Demonstration& in = set.demos[d];
    Demonstration& demo = out.demos[d];
    demo.x.resize(first + 3 + rest, in.samples());
    demo.x.topRows(first) = in.x.topRows(first);
    demo.x.bottomRows(rest) = in.x.bottomRows(rest);
    for (int j = 0; j < in.samples(); ++j)
      demo.x.col(j).segment<3>(first) =
          pose_orientation_rows(rotation_from_columns(in.x.col(j).segment(first, n), columns.kind,
                                                      sample_context(set, in, j, columns)),
                                chart);
    demo.xdot.resize(0, 0);
  }
  return out;
}

nlohmann::json to_json(const PoseConversion& c) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 3; ++r)
    rows.push_back({c.chart.R_star(r, 0), c.chart.R_star(r, 1), c.chart.R_star(r, 2)});
  const Eigen::Quaterniond q(c.chart.R_star);
  return {
      {"chart", to_string(c.chart.chart)},
      {"input", c.columns.kind_name()},
      {"columns", c.columns.names()},
      {"first_state_row", c.columns.first},
      {"R_star", rows},
      {"R_star_quaternion", {q.w(), q.x(), q.y(), q.z()}},
      {"rotation_scale", c.chart.rotation_scale},
      {"map_back", "R = R_star * phi^-1(rows / rotation_scale), rows the 3 state rows from first_state_row"}};
}

PoseConversion pose_conversion_from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw std::runtime_error(where + ": must be an object");
  auto field = [&](const char* name) -> const nlohmann::json& {
    if (!j.contains(name)) throw std::runtime_error(where + ": field '" + name + "' is missing");
    return j.at(name);
  };
  PoseConversion c;
  const nlohmann::json& chart = field("chart");
  const nlohmann::json& input = field("input");
  try {
    if (!chart.is_string()) throw std::invalid_argument("must be a string");
    c.chart.chart = orientation_chart_from_string(chart.get<std::string>());
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(where + ": chart: " + e.what());
  }
  if (input == "quaternion")
    c.columns.kind = OrientationColumnsKind::kQuaternion;
  else if (input != "rotation_vector")
    throw std::runtime_error(where + ": input: must be \"rotation_vector\" or \"quaternion\"");
  const nlohmann::json& first = field("first_state_row");
  if (!first.is_number_integer() || first.get<long long>() < 0 || first.get<long long>() > 1'000'000)
    throw std::runtime_error(where + ": first_state_row: must be an integer >= 0");
  c.columns.first = first.get<int>();
  c.chart.R_star = checked_rotation(field("R_star"), where + ": R_star");
  const nlohmann::json& scale = field("rotation_scale");
  if (!scale.is_number() || !(scale.get<double>() > 0) || !std::isfinite(scale.get<double>()))
    throw std::runtime_error(where + ": rotation_scale: must be a finite number > 0");
  c.chart.rotation_scale = scale.get<double>();
  return c;
}

PoseDemos prepare_pose_demos(const DemoSet& set, int controlled_columns, const PoseOptions& options) {
  const auto oc = find_orientation_columns(set.state_names, set.source);
  if (!oc)
    throw std::runtime_error(
        set.source +
        " has no orientation columns (rx,ry,rz: a rotation vector, or qw,qx,qy,qz: a unit "
        "quaternion; docs/demo_format.md)");
  if (oc->first + oc->count() > controlled_columns)
    throw std::runtime_error("the " + std::to_string(controlled_columns) +
                             " controlled columns leave the orientation column '" + oc->names().back() +
                             "' of " + set.source +
                             " out of the controlled part; the orientation must be controlled");
  PoseDemos out;
  PoseConversion& pc = out.conversion;
  pc.columns = *oc;
  pc.chart.chart = options.chart;
  pc.chart.rotation_scale = options.rotation_scale;
  if (!(options.rotation_scale > 0) || !std::isfinite(options.rotation_scale))
    throw std::runtime_error("rotation scale must be finite and > 0");
  const Vec* given = options.attractor ? &*options.attractor : nullptr;
  if (given && given->size() != controlled_columns)
    throw std::runtime_error("attractor: expected " + std::to_string(controlled_columns) + " values, got " +
                             std::to_string(given->size()));
  pc.chart.R_star = given ? rotation_from_columns(given->segment(oc->first, oc->count()), oc->kind,
                                                  "attractor (orientation part)")
                          : chordal_mean(final_orientations(set, *oc));
  out.set = to_pose_states(set, *oc, pc.chart);
  out.controlled_dim = controlled_columns - (oc->count() - 3);
  if (given) {
    out.attractor = pose_state_from_columns(*given, pc, "attractor");
  } else {
    out.attractor =
        mean_final_point(out.set, out.controlled_dim);  // the recorded ends, as prepare() takes them
  }
  out.attractor.segment<3>(oc->first).setZero();
  return out;
}

Vec pose_state_from_columns(const Eigen::Ref<const Vec>& columns, const PoseConversion& c,
                            const std::string& what) {
  const int n = c.columns.count(), first = c.columns.first;
  if (columns.size() < first + n)
    throw std::runtime_error(what + ": expected at least " + std::to_string(first + n) +
                             " values (the orientation columns " + joined(c.columns.names()) +
                             " from column " + std::to_string(first + 1) + "), got " +
                             std::to_string(columns.size()));
  const Eigen::Index rest = columns.size() - first - n;
  Vec state(first + 3 + rest);
  state.head(first) = columns.head(first);
  state.segment<3>(first) =
      pose_orientation_rows(rotation_from_columns(columns.segment(first, n), c.columns.kind, what), c.chart);
  state.tail(rest) = columns.tail(rest);
  return state;
}

Mat3 rotation_of_pose_state(const Eigen::Ref<const Vec>& state, const PoseConversion& c) {
  const Vec3 r = state.segment<3>(c.columns.first) / c.chart.rotation_scale;
  return orientation_from_coordinates(r, c.chart.R_star, c.chart.chart);
}

double rotation_angle_to_attractor(const Eigen::Ref<const Vec>& state, const PoseConversion& c) {
  return so3_log(c.chart.R_star.transpose() * rotation_of_pose_state(state, c)).norm();
}

namespace {
// The orientation block's values of R: a quaternion (w, x, y, z) in the hemisphere of `previous` (w >= 0
// without one), or a rotation vector.
Vec block_values(const Mat3& R, OrientationColumnsKind kind, const Vec* previous) {
  if (kind == OrientationColumnsKind::kRotationVector) return so3_log(R);
  const Eigen::Quaterniond q(R);
  Vec v(4);
  v << q.w(), q.x(), q.y(), q.z();
  v.normalize();
  const bool flip = previous ? v.dot(*previous) < 0 : v(0) < 0;
  return flip ? Vec(-v) : v;
}
}  // namespace

Vec columns_from_pose_state(const Eigen::Ref<const Vec>& state, const PoseConversion& c) {
  const Mat states = state;
  return columns_from_pose_states(states, c).col(0);
}

Mat columns_from_pose_states(const Mat& states, const PoseConversion& c) {
  const int n = c.columns.count(), first = c.columns.first;
  if (states.rows() < first + 3)
    throw std::invalid_argument("columns_from_pose_states: a state has " + std::to_string(states.rows()) +
                                " rows, the orientation rows start at " + std::to_string(first));
  const Eigen::Index rest = states.rows() - first - 3;
  Mat out(first + n + rest, states.cols());
  Vec previous;
  for (Eigen::Index j = 0; j < states.cols(); ++j) {
    out.col(j).head(first) = states.col(j).head(first);
    const Vec v =
        block_values(rotation_of_pose_state(states.col(j), c), c.columns.kind, j > 0 ? &previous : nullptr);
    out.col(j).segment(first, n) = v;
    out.col(j).tail(rest) = states.col(j).tail(rest);
    previous = v;
  }
  return out;
}

std::vector<std::string> column_names_from_pose_state_names(const std::vector<std::string>& names,
                                                            const PoseConversion& c) {
  const int first = c.columns.first;
  if (static_cast<int>(names.size()) < first + 3)
    throw std::invalid_argument("column_names_from_pose_state_names: fewer names than orientation rows");
  std::vector<std::string> out(names.begin(), names.begin() + first);
  for (const auto& n : c.columns.names()) out.push_back(n);
  out.insert(out.end(), names.begin() + first + 3, names.end());
  return out;
}

void refuse_orientation_columns(const DemoSet& set, const std::string& what, const std::string& remedy) {
  std::optional<OrientationColumns> c;
  try {
    c = find_orientation_columns(set.state_names, set.source);
  } catch (const std::runtime_error&) {
    return;  // an incomplete block (a lone 'rx', say) is not an orientation: plain state columns
  }
  if (!c) return;
  throw std::runtime_error(set.source + ": columns " + joined(c->names()) + " hold an orientation (" +
                           c->kind_name() + ", docs/demo_format.md), which " + what +
                           " would read as Euclidean coordinates: " + remedy);
}

}  // namespace andp
