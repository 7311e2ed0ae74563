#include "sim/demonstrators.hpp"

#include <cmath>
#include <stdexcept>

namespace andp::sim {

const char* motion_name(DemoMotion motion) {
  switch (motion) {
    case DemoMotion::kCurve:
      return "curve";
    case DemoMotion::kLine:
      return "line";
    case DemoMotion::kSine:
      return "sine";
  }
  return "?";
}

DemoMotion motion_from_name(const std::string& name) {
  if (name == "curve" || name == "angle") return DemoMotion::kCurve;
  if (name == "line") return DemoMotion::kLine;
  if (name == "sine") return DemoMotion::kSine;
  throw std::runtime_error("unknown demonstration motion '" + name + "' (expected curve, line or sine)");
}

Eigen::Vector3d demo_velocity(DemoMotion motion, int k, double t, const Eigen::Vector3d& p,
                              const Eigen::Vector3d& g) {
  if (k >= 1000) return Eigen::Vector3d::Zero();
  switch (motion) {
    case DemoMotion::kCurve:
      if (k >= 350) return 2.0 * (g - p);
      return Eigen::Vector3d(2.0 * (g.x() - p.x()), 0.5 * (g.y() - p.y()), 0.1 * std::cos(M_PI * t / 6.0));
    case DemoMotion::kLine:
      if (k >= 800) return 2.0 * (g - p);
      return 0.5 * (g - p);
    case DemoMotion::kSine:
      if (k >= 350) return 5.0 * (g - p);
      return Eigen::Vector3d(0.5 * (g.x() - p.x()), 0.12, -0.3 * std::sin(M_PI * t));
  }
  return Eigen::Vector3d::Zero();
}

DemoRun run_demonstration(PandaSim& sim, DemoMotion motion, const DemonstratorConfig& config,
                          const DemoStepCallback& callback) {
  if (config.steps <= 0) throw std::runtime_error("DemonstratorConfig.steps must be > 0");
  if (!config.goal.allFinite()) throw std::runtime_error("DemonstratorConfig.goal must be finite");
  if (config.reset_to_start) sim.reset(config.start_pose);
  const int T = config.steps;
  const double dt = sim.config().control_dt;
  DemoRun demo;
  demo.motion = motion;
  demo.time.resize(T);
  demo.position.resize(3, T);
  demo.commanded_velocity.resize(3, T);
  demo.measured_velocity.resize(3, T);
  const double t0 = sim.time();
  for (int k = 0; k < T; ++k) {
    sim.observe();
    const Eigen::Vector3d p = sim.tcp_position();
    const Eigen::Vector3d v = demo_velocity(motion, k, k * dt, p, config.goal);
    demo.time[k] = sim.time() - t0;
    demo.position.col(k) = p;
    demo.commanded_velocity.col(k) = v;
    demo.measured_velocity.col(k) = sim.tcp_velocity().head<3>();
    if (callback) callback(k, sim.model(), sim.data());
    sim.control_step_linear(v);
  }
  return demo;
}

}  // namespace andp::sim
