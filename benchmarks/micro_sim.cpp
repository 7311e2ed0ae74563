// Physics + task-space controller speed of the simulated Panda (models/panda.xml, 1 ms implicit steps,
// 100 Hz control). Counter `real_time_factor` = simulated seconds per wall second on one core (goal >= 40).
#include <cmath>

#include <benchmark/benchmark.h>

#include "sim/panda_sim.hpp"
#include "sim/pouring.hpp"

namespace {

using andp::sim::PandaSim;
using andp::sim::PandaSimConfig;
using andp::sim::Scene;

void run(benchmark::State& state, const PandaSimConfig& cfg) {
  Scene scene(std::string(ANDP_SOURCE_DIR) + "/models/panda.xml");
  PandaSim sim(scene, cfg);
  long control_steps = 0;
  for (auto _ : state) {
    // A 0.1 m circle at 0.16 m/s; restart from the start pose every 4 s of simulated time.
    if (sim.time() > 4.0) sim.reset();
    const double t = sim.time(), w = 1.6;
    sim.control_step_linear(Eigen::Vector3d(-0.16 * std::sin(w * t), 0.16 * std::cos(w * t), 0));
    benchmark::DoNotOptimize(sim.data()->qpos[0]);
    ++control_steps;
  }
  const double simulated = control_steps * cfg.control_dt;
  state.counters["real_time_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["physics_steps_per_s"] =
      benchmark::Counter(control_steps * sim.physics_steps_per_control(), benchmark::Counter::kIsRate);
}

void BM_PandaSimControlStep(benchmark::State& state) { run(state, PandaSimConfig{}); }
BENCHMARK(BM_PandaSimControlStep)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_PandaSimTwistMode(benchmark::State& state) {
  PandaSimConfig cfg;
  cfg.controller.mode = andp::sim::TaskMode::kTwist;
  run(state, cfg);
}
BENCHMARK(BM_PandaSimTwistMode)->Unit(benchmark::kMicrosecond)->UseRealTime();

// Physics alone (mj_step, servos holding the start pose), for comparison.
void BM_PhysicsOnly(benchmark::State& state) {
  Scene scene(std::string(ANDP_SOURCE_DIR) + "/models/panda.xml");
  PandaSim sim(scene);
  long steps = 0;
  for (auto _ : state) {
    mj_step(scene.model(), scene.data());
    ++steps;
  }
  state.counters["real_time_factor"] =
      benchmark::Counter(steps * scene.model()->opt.timestep, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PhysicsOnly)->UseRealTime();

// The pouring scene (Panda with the cup, the bowl and `spheres` particles, 2 ms Euler steps, CG solver)
// under the scripted expert in twist mode, particles placed in the cup and poured; restarted when the pour
// ends. The experiment's physics + controller cost per simulated second (goal: real_time_factor >= 8 with 30
// spheres). The policy evaluation (~1 us) is not included.
void BM_PouringControlStep(benchmark::State& state) {
  andp::sim::PouringSceneConfig sc;
  sc.num_particles = static_cast<int>(state.range(0));
  andp::sim::PouringScene ps(sc);
  const PandaSimConfig cfg = andp::sim::pouring_sim_config();
  PandaSim sim(ps.scene(), cfg);
  const andp::sim::PouringExpertConfig ec;
  const int pour_steps = static_cast<int>(std::lround(andp::sim::expert_duration(ec) / cfg.control_dt));
  auto restart = [&] {
    sim.reset(andp::sim::kStartPose);
    ps.place_particles_in_cup(sim.mutable_data());
  };
  restart();
  andp::sim::PosePolicy expert = andp::sim::make_expert_policy(ec, sim.tcp_position(), sim.tcp_rotation());
  long control_steps = 0;
  int k = 0;
  for (auto _ : state) {
    if (k == pour_steps) {
      state.PauseTiming();
      restart();
      k = 0;
      state.ResumeTiming();
    }
    sim.observe();
    sim.control_step(expert(k, k * cfg.control_dt, sim.tcp_position(), sim.tcp_rotation()));
    ++k;
    ++control_steps;
  }
  state.counters["real_time_factor"] =
      benchmark::Counter(control_steps * cfg.control_dt, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PouringControlStep)->Arg(20)->Arg(30)->Arg(50)->Unit(benchmark::kMicrosecond)->UseRealTime();

// One whole replicate as the pouring experiment runs it (andp::sim::run_pouring_episode: spheres placed,
// 0.3 s settle, 15 s of control, 1 s drain), the scripted expert as the policy: it pours in the first ~5 s
// and then holds, as a converged ANDP rollout does. Counter `real_time_factor` = the episode's simulated
// seconds per wall second (the pour phase alone, above, is its most expensive part).
void BM_PouringEpisode(benchmark::State& state) {
  andp::sim::PouringSceneConfig sc;
  sc.num_particles = static_cast<int>(state.range(0));
  andp::sim::PouringScene ps(sc);
  PandaSim sim(ps.scene(), andp::sim::pouring_sim_config());
  const andp::sim::PouringExpertConfig ec;
  andp::sim::PouringEpisodeConfig epc;
  epc.duration = 15.0;
  epc.record = false;
  double simulated = 0;
  for (auto _ : state) {
    sim.reset(andp::sim::kStartPose);
    const andp::sim::PosePolicy expert =
        andp::sim::make_expert_policy(ec, sim.tcp_position(), sim.tcp_rotation());
    const andp::sim::PouringEpisode ep = andp::sim::run_pouring_episode(ps, sim, expert, epc);
    benchmark::DoNotOptimize(ep.in_bowl);
    simulated += epc.settle_time + epc.duration + epc.drain_time;
  }
  state.counters["real_time_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PouringEpisode)->Arg(20)->Arg(30)->Arg(50)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
BENCHMARK_MAIN();
