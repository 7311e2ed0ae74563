#include "sim/run_log.hpp"

#include <sstream>
#include <stdexcept>

#include "common/run_info.hpp"
#include "sim/panda_sim.hpp"

namespace andp::sim {

RunLogRow make_row(const PandaSim& sim, const Vector6d& commanded, int image_index) {
  RunLogRow r;
  r.time = sim.time();
  r.q = sim.joint_positions();
  r.tcp_position = sim.tcp_position();
  r.tcp_orientation = sim.tcp_orientation();
  r.commanded_velocity = commanded;
  r.achieved_velocity = sim.tcp_velocity();
  r.image_index = image_index;
  return r;
}

RunLog::RunLog(const RunLogConfig& config) : config_(config) { rows_.reserve(config.reserve_rows); }

std::string RunLog::header() {
  return "time,q1,q2,q3,q4,q5,q6,q7,x,y,z,qw,qx,qy,qz,cmd_vx,cmd_vy,cmd_vz,cmd_wx,cmd_wy,cmd_wz,"
         "vx,vy,vz,wx,wy,wz,image_index";
}

std::string RunLog::to_csv() const {
  std::ostringstream ss;
  ss.precision(config_.precision);
  ss << header() << "\n";
  for (const RunLogRow& r : rows_) {
    ss << r.time;
    for (int i = 0; i < kPandaDof; ++i) ss << "," << r.q[i];
    for (int i = 0; i < 3; ++i) ss << "," << r.tcp_position[i];
    ss << "," << r.tcp_orientation.w() << "," << r.tcp_orientation.x() << "," << r.tcp_orientation.y() << ","
       << r.tcp_orientation.z();
    for (int i = 0; i < 6; ++i) ss << "," << r.commanded_velocity[i];
    for (int i = 0; i < 6; ++i) ss << "," << r.achieved_velocity[i];
    ss << "," << r.image_index << "\n";
  }
  return ss.str();
}

void RunLog::write_csv(const std::string& path) const {
  try {
    andp::write_file_atomic(path, to_csv());
  } catch (const std::exception& e) {  // the filesystem error may name only the parent folder
    throw std::runtime_error("RunLog: cannot write '" + path + "': " + e.what());
  }
}

}  // namespace andp::sim
