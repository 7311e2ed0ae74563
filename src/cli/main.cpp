// The `andp` command line: train, rollout, check, eval, plot, info. Every command validates its inputs and
// exits non-zero with a message that names the input and the problem.
#include <CLI/CLI.hpp>
#include <iostream>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"andp: learn stable Autonomous Neural Dynamic Policies from demonstrations"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "andp 0.1.0");
  // Options from a file: TOML or INI, one [section] per command, e.g. [train] epochs = 200 (CLI11's reader;
  // an unknown key is an error).
  app.set_config("--config", "", "Read options from a TOML/INI file ([train] epochs = 200, ...)");
  app.allow_config_extras(false);
  andp::cli::Commands commands;
  andp::cli::register_train(app, commands);
  andp::cli::register_rollout(app, commands);
  andp::cli::register_check(app, commands);
  andp::cli::register_eval(app, commands);
  andp::cli::register_plot(app, commands);
  andp::cli::register_info(app, commands);
  andp::cli::register_synth(app, commands);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return commands.run();
  } catch (const std::exception& e) {
    std::cerr << "andp: error: " << e.what() << "\n";
    return 1;
  }
}
