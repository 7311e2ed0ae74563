#pragma once
// Per-control-step log of a simulated run, written as CSV (atomically: temporary file + rename).
// Columns: time (s), q1..q7 (rad), TCP position x y z (m), TCP orientation qw qx qy qz, commanded TCP twist
// (cmd_vx cmd_vy cmd_vz m/s, cmd_wx cmd_wy cmd_wz rad/s), achieved TCP twist (vx.. wz), image index.
// All values of one row belong to the same instant.
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/config_json.hpp"
#include "sim/panda.hpp"

namespace andp::sim {

class PandaSim;

struct RunLogRow {
  double time = 0;
  Vector7d q = Vector7d::Zero();
  Eigen::Vector3d tcp_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond tcp_orientation = Eigen::Quaterniond::Identity();
  Vector6d commanded_velocity = Vector6d::Zero();  // [v; w], world frame
  Vector6d achieved_velocity = Vector6d::Zero();   // [v; w], world frame
  int image_index = -1;                            // set by the caller; -1: no image
};

// The row for the sim's current (observed) state and the command about to be applied.
RunLogRow make_row(const PandaSim& sim, const Vector6d& commanded, int image_index);

struct RunLogConfig {
  size_t reserve_rows = 4096;  // preallocated, so append() does not allocate below this many rows
  int precision = 10;          // significant digits in the CSV
};
ANDP_CONFIG_JSON(RunLogConfig, reserve_rows, precision)

class RunLog {
 public:
  explicit RunLog(const RunLogConfig& config = {});

  void append(const RunLogRow& row) { rows_.push_back(row); }
  void clear() { rows_.clear(); }
  size_t size() const { return rows_.size(); }
  const std::vector<RunLogRow>& rows() const { return rows_; }

  static std::string header();
  std::string to_csv() const;
  // Throws std::runtime_error naming the path on failure; a failed write leaves no partial file.
  void write_csv(const std::string& path) const;

 private:
  RunLogConfig config_;
  std::vector<RunLogRow> rows_;
};

}  // namespace andp::sim
