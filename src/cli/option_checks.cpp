#include "option_checks.hpp"

#include <cmath>
#include <string>

namespace andp::cli {
namespace {

bool parse_number(const std::string& text, double* v) {
  size_t used = 0;
  try {
    *v = std::stod(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used > 0 && used == text.size() && std::isfinite(*v);
}

CLI::Validator number_check(bool (*accept)(double), const std::string& requirement, const std::string& name) {
  return CLI::Validator(
      [accept, requirement](std::string& text) -> std::string {
        double v = 0;
        if (!parse_number(text, &v) || !accept(v)) return "must be " + requirement + ", got '" + text + "'";
        return "";
      },
      name);
}

}  // namespace

CLI::Validator positive_finite() {
  return number_check([](double v) { return v > 0; }, "a finite number > 0", "POSITIVE");
}

CLI::Validator non_negative_finite() {
  return number_check([](double v) { return v >= 0; }, "a finite number >= 0", "NON-NEGATIVE");
}

CLI::Validator odd_positive() {
  return number_check(
      [](double v) { return v >= 1 && v == std::floor(v) && std::fmod(v, 2.0) == 1.0 && v < 1e6; },
      "an odd integer >= 1", "ODD");
}

}  // namespace andp::cli
