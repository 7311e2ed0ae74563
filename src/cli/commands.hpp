#pragma once
// Sub-commands of the `andp` tool. Each register_* adds a CLI11 sub-command whose callback selects what
// Commands::run() executes after parsing.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "andp/core/types.hpp"

namespace andp::cli {

struct Commands {
  std::function<int()> selected;
  int run() const { return selected ? selected() : 2; }
};

void register_train(CLI::App& app, Commands& commands);
void register_rollout(CLI::App& app, Commands& commands);
void register_check(CLI::App& app, Commands& commands);
void register_eval(CLI::App& app, Commands& commands);
void register_plot(CLI::App& app, Commands& commands);
void register_info(CLI::App& app, Commands& commands);
void register_synth(CLI::App& app, Commands& commands);

// "1.5,-2,3" -> vector; throws std::runtime_error naming `what` on a bad number or wrong count
// (expected_size < 0: any).
Vec parse_vector(const std::string& text, const std::string& what, int expected_size = -1);

}  // namespace andp::cli
