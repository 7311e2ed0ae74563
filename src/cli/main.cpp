// The `andp` command line: train, rollout, check, eval, plot, info. Every command validates its inputs and
// exits non-zero with a message that names the input and the problem.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include "commands.hpp"

namespace {

// Levenshtein distance (for "did you mean").
size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// " (did you mean --epochs?)" for the first unknown --option of the command line that is near one of the
// subcommand's options; "" when there is none.
std::string suggestion(CLI::App& app, int argc, char** argv) {
  CLI::App* sub = nullptr;
  for (int k = 1; k < argc && !sub; ++k) {
    try {
      sub = app.get_subcommand(argv[k]);
    } catch (const CLI::OptionNotFound&) {
    }
  }
  CLI::App* scope = sub ? sub : &app;
  for (int k = 1; k < argc; ++k) {
    std::string arg = argv[k];
    if (arg.rfind("--", 0) != 0 || arg.size() < 3) continue;
    arg = arg.substr(2, arg.find('=') == std::string::npos ? std::string::npos : arg.find('=') - 2);
    std::string best;
    size_t best_d = 3;  // at most two edits, and fewer than the name is long
    bool known = false;
    for (const CLI::Option* opt : scope->get_options()) {
      for (const std::string& name : opt->get_lnames()) {
        if (name == arg) known = true;
        const size_t d = edit_distance(arg, name);
        if (d < best_d && d < name.size()) best_d = d, best = name;
      }
    }
    if (!known && !best.empty()) return " (did you mean --" + best + "?)";
  }
  return "";
}

}  // namespace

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
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // The command line's errors in the CLI's own format and exit status, like every other input error.
    std::cerr << "andp: error: " << e.what() << suggestion(app, argc, argv) << "\n"
              << "Run with --help for more information.\n";
    return 1;
  }
  try {
    return commands.run();
  } catch (const std::exception& e) {
    std::cerr << "andp: error: " << e.what() << "\n";
    return 1;
  }
}
