#pragma once
// Pose demonstrations: demo-CSV columns that hold an orientation, and the states a pose policy learns on.
//
// Column convention (docs/demo_format.md): an orientation is a block of adjacent state columns named, in this
// order,
//   rx,ry,rz     a rotation vector (axis * angle, radians, world frame): R = exp([r]x);
//   qw,qx,qy,qz  a unit quaternion, scalar first (Hamilton), R the rotation it describes; its norm must be 1
//                within kQuaternionNormTolerance (it is normalised before use); q and -q are the same.
// The state columns before the block are usually the position (x,y,z); all other columns keep their meaning.
//
// A pose policy learns on the block replaced by three rows s * r, r = phi(R*^T R) the chart coordinates
// (orientation.hpp) relative to the attractor orientation R*, s the rotation scale (state units per radian):
// r = 0 exactly at R = R*, so the ANDP's guarantee x_c -> x*_c (orientation rows 0) means R -> R*. Mapping
// back: R = R* phi^-1(rows / s) (orientation_from_coordinates). The rows are named r_x, r_y, r_z.
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/data/demonstrations.hpp"
#include "andp/data/orientation.hpp"

namespace andp {

enum class OrientationColumnsKind { kRotationVector, kQuaternion };

struct OrientationColumns {
  OrientationColumnsKind kind = OrientationColumnsKind::kRotationVector;
  int first = 0;  // state index of the block's first column
  int count() const { return kind == OrientationColumnsKind::kQuaternion ? 4 : 3; }
  std::vector<std::string> names() const;  // rx,ry,rz or qw,qx,qy,qz
  std::string kind_name() const;           // "rotation_vector" or "quaternion"
};

inline constexpr double kQuaternionNormTolerance = 1e-3;

// The orientation block among `state_names`; std::nullopt when no column bears one of the names above.
// Throws std::runtime_error naming `source` and the column when the names are there only in part (one
// missing), out of order or not adjacent, or when both kinds are.
std::optional<OrientationColumns> find_orientation_columns(const std::vector<std::string>& state_names,
                                                           const std::string& source);

// The rotation of one block's values (3 or 4 numbers, in column order). Throws std::runtime_error
// "<what>: ..." for a quaternion whose norm is farther than kQuaternionNormTolerance from 1, or any
// non-finite value.
Mat3 rotation_from_columns(const Eigen::Ref<const Vec>& values, OrientationColumnsKind kind,
                           const std::string& what);

// The chordal mean of rotations: the rotation nearest their sum in the Frobenius norm. Throws
// std::invalid_argument on an empty list.
Mat3 chordal_mean(const std::vector<Mat3>& rotations);

struct PoseChart {
  OrientationChart chart = OrientationChart::kRotationVector;
  Mat3 R_star = Mat3::Identity();  // the attractor orientation
  double rotation_scale = 1.0;     // state units per radian
};

// s * phi(R*^T R): the three orientation rows of a pose state.
Vec3 pose_orientation_rows(const Mat3& R, const PoseChart& chart);
// Positions and rotations of one trajectory as 6 x T states [p; s r]. Throws std::invalid_argument when the
// lists differ in length.
Mat pose_states(const std::vector<Vec3>& positions, const std::vector<Mat3>& rotations,
                const PoseChart& chart);

// The recorded final orientation of every demo (the block's values at its last sample), for R*. Throws as
// rotation_from_columns, naming set.source, the demo and the columns.
std::vector<Mat3> final_orientations(const DemoSet& set, const OrientationColumns& columns);

// The demos with the orientation block replaced by the rows s * r (named r_x, r_y, r_z) at every sample,
// every other column and the image columns unchanged; velocities are not carried (estimate them after).
// Throws std::runtime_error naming set.source, the demo id, the sample and the columns for a bad quaternion.
DemoSet to_pose_states(const DemoSet& set, const OrientationColumns& columns, const PoseChart& chart);

// The model file's record of the conversion (training.orientation), from which a user maps back:
//   {"chart": "rotation_vector"|"euler_xyz", "input": "rotation_vector"|"quaternion", "columns": [...],
//    "first_state_row": k, "R_star": 3x3 rows, "R_star_quaternion": [w, x, y, z], "rotation_scale": s,
//    "map_back": "R = R_star * phi^-1(rows / rotation_scale)"}
struct PoseConversion {
  OrientationColumns columns;
  PoseChart chart;
};
nlohmann::json to_json(const PoseConversion& conversion);
// Reads that record; throws std::runtime_error "<where>: <field>: ..." for a missing or bad field (R_star
// must be a rotation to 1e-6).
PoseConversion pose_conversion_from_json(const nlohmann::json& j, const std::string& where);

// Pose demos as every front end trains on them (andp train --orientation, andp.train_demos(orientation=)).
struct PoseOptions {
  OrientationChart chart = OrientationChart::kRotationVector;
  double rotation_scale = 1.0;  // state units per radian of the orientation rows
  // The attractor in the file's controlled columns (its orientation part gives R*); empty: the demos' mean
  // recorded end position and the chordal mean of their final orientations.
  std::optional<Vec> attractor;
};
struct PoseDemos {
  DemoSet set;  // the demos in pose states (velocities not carried: estimate them after)
  PoseConversion conversion;
  Vec attractor;           // x*_c in pose states: [p*; 0] (the orientation rows of R* are exactly 0)
  int controlled_dim = 0;  // of the pose states (a quaternion's 4 columns are 3 rows)
};
// Throws std::runtime_error naming set.source when the file has no orientation block, or when the block is
// not inside the first `controlled_columns` columns (the orientation must be controlled).
PoseDemos prepare_pose_demos(const DemoSet& set, int controlled_columns, const PoseOptions& options);

// One sample in the file's columns (the orientation block as its columns) to the pose state, and back. The
// way back writes a quaternion with w >= 0 (q and -q are one rotation) and a rotation vector with |r| <= pi.
// `what` names the sample in errors (a quaternion of the wrong norm, a wrong length).
Vec pose_state_from_columns(const Eigen::Ref<const Vec>& columns, const PoseConversion& conversion,
                            const std::string& what);
Vec columns_from_pose_state(const Eigen::Ref<const Vec>& state, const PoseConversion& conversion);
// A trajectory (one state per column) back to the file's columns, a quaternion's sign kept continuous along
// it (the hemisphere of the previous sample).
Mat columns_from_pose_states(const Mat& states, const PoseConversion& conversion);
// The file's column names of a pose state's names (r_x, r_y, r_z back to the orientation columns).
std::vector<std::string> column_names_from_pose_state_names(const std::vector<std::string>& names,
                                                            const PoseConversion& conversion);
// The angle [rad] of the rotation between a pose state's orientation and R* (0 at the attractor).
double rotation_angle_to_attractor(const Eigen::Ref<const Vec>& state, const PoseConversion& conversion);
// The orientation of a pose state, R = R* phi^-1(rows / s).
Mat3 rotation_of_pose_state(const Eigen::Ref<const Vec>& state, const PoseConversion& conversion);

// Throws std::runtime_error when the state columns hold a complete orientation block (rx,ry,rz or
// qw,qx,qy,qz) that `what` would otherwise read as Euclidean coordinates; `remedy` says what to do. Every
// front end (CLI, Python) refuses the same way.
void refuse_orientation_columns(const DemoSet& set, const std::string& what, const std::string& remedy);

}  // namespace andp
