#pragma once
// Ranges of the command-line options. CLI11 runs a validator on every value given and puts the option's name
// in front of the message ("--box-scale: must be a finite number > 0, got '-5'"), so no out-of-range value
// reaches the library. Integer options use CLI::Range, whose conversion already refuses "32.5" and "1e3".
#include <CLI/CLI.hpp>

namespace andp::cli {

CLI::Validator positive_finite();      // a finite number > 0 (CLI::PositiveNumber lets "inf" through)
CLI::Validator non_negative_finite();  // a finite number >= 0
CLI::Validator odd_positive();         // an odd integer >= 1 (a centred moving-average window)

}  // namespace andp::cli
