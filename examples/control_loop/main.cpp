// A fixed-rate control loop around a trained policy, as a robot controller runs it: load the model file
// once, make the policy (its own preallocated workspace), then at every tick read the state, evaluate the
// policy and command the velocity. Here the "robot" integrates the commanded velocity itself (x_c += dt
// xdot_c), so the program runs anywhere.
//   control_loop MODEL.json [--rate HZ] [--steps N] [--start x1,x2,...]
// The default start is the corner box_hi of the training data the model file records. Prints the distance
// to the attractor at the start and at the end, and the ticks that overran their period; exits 1 if the
// state did not get closer to the attractor.
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "andp/io/model_io.hpp"

namespace {

andp::Vec parse_start(const std::string& text, int d) {
  andp::Vec x(d);
  std::stringstream in(text);
  std::string item;
  int k = 0;
  while (std::getline(in, item, ',')) {
    if (k == d) throw std::runtime_error("--start: more than " + std::to_string(d) + " values");
    x(k++) = std::stod(item);
  }
  if (k != d)
    throw std::runtime_error("--start: expected " + std::to_string(d) + " values, got " + std::to_string(k));
  return x;
}

int run(int argc, char** argv) {
  if (argc < 2)
    throw std::runtime_error("usage: control_loop MODEL.json [--rate HZ] [--steps N] [--start x,...]");
  const std::string model_path = argv[1];
  double rate = 1000;
  long steps = 2000;
  std::string start;
  for (int k = 2; k < argc; ++k) {
    const std::string arg = argv[k];
    if (k + 1 >= argc) throw std::runtime_error(arg + ": needs a value");
    const std::string value = argv[++k];
    if (arg == "--rate")
      rate = std::stod(value);
    else if (arg == "--steps")
      steps = std::stol(value);
    else if (arg == "--start")
      start = value;
    else
      throw std::runtime_error("unknown option " + arg);
  }
  if (!(rate > 0 && rate <= 100000)) throw std::runtime_error("--rate must be in (0, 100000] Hz");
  if (steps < 1) throw std::runtime_error("--steps must be at least 1");

  const andp::ModelFile file = andp::load_model(model_path);
  if (file.needs_image())
    throw std::runtime_error(model_path + ": an image model needs a camera; not this example");
  const auto policy = file.make_policy();
  const int d = file.state_dim(), dc = file.controlled_dim();
  andp::Vec x =
      start.empty() ? andp::read_json_vector(file.training.at("data"), "box_hi", d) : parse_start(start, d);
  const andp::Vec attractor = file.attractor();
  andp::Vec xdot(dc);  // allocated once: the loop itself does not touch the heap

  const double start_distance = (x.head(dc) - attractor).norm();
  const double dt = 1.0 / rate;
  const auto period =
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(dt));
  auto next = std::chrono::steady_clock::now();
  long overruns = 0;
  for (long k = 0; k < steps; ++k) {
    policy->evaluate(x, xdot);  // the control-loop call
    x.head(dc) += dt * xdot;    // the robot follows the commanded velocity
    next += period;
    if (std::chrono::steady_clock::now() > next) ++overruns;
    std::this_thread::sleep_until(next);
  }
  const double final_distance = (x.head(dc) - attractor).norm();
  std::cout << "model " << model_path << " (" << file.kind() << ", d=" << d << ", d_c=" << dc << ")\n"
            << "control loop: " << steps << " ticks at " << rate << " Hz, " << overruns << " overran\n"
            << "distance to the attractor: start " << start_distance << ", final " << final_distance << "\n";
  return final_distance < start_distance ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "control_loop: " << e.what() << "\n";
    return 2;
  }
}
