#include <iostream>
#include <memory>

#include "andp/data/demo_csv.hpp"
#include "andp/data/demonstrations.hpp"
#include "andp/data/synthetic_shapes.hpp"
#include "commands.hpp"
#include "option_checks.hpp"

namespace andp::cli {

void register_synth(CLI::App& app, Commands& commands) {
  auto cfg = std::make_shared<ShapeConfig>();
  auto out = std::make_shared<std::string>();
  std::string names;
  for (const auto& n : synthetic_shape_names()) names += (names.empty() ? "" : ", ") + n;
  auto* cmd = app.add_subcommand(
      "synth", "Write synthetic LASA-like 2-D demonstrations (" + names + ") as a demo CSV");
  cmd->add_option("--shape", cfg->name, "Shape name")->capture_default_str();
  cmd->add_option("--demos", cfg->demos, "Number of demonstrations")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--samples", cfg->samples, "Samples per demonstration")
      ->capture_default_str()
      ->check(CLI::Range(2, 1000000));
  cmd->add_option("--duration", cfg->duration, "Seconds per demonstration")
      ->capture_default_str()
      ->check(positive_finite());
  cmd->add_option("--variation", cfg->variation, "Demo-to-demo variation")
      ->capture_default_str()
      ->check(non_negative_finite());
  cmd->add_option("--seed", cfg->seed, "Seed")->capture_default_str();
  cmd->add_option("-o,--out", *out, "Output CSV")->required();
  cmd->callback([cfg, out, &commands] {
    commands.selected = [cfg, out] {
      const DemoSet set = make_synthetic_shape(*cfg);
      save_demo_csv(*out, set);
      std::cout << "wrote " << *out << " (" << set.demos.size() << " demos of shape " << cfg->name << ")\n";
      return 0;
    };
  });
}

}  // namespace andp::cli
