#include "tools/regression_thresholds.hpp"

#include <cmath>
#include <stdexcept>

#include "common/json_file.hpp"

namespace andp {

void validate_thresholds(const nlohmann::json& t, const std::string& path) {
  if (!t.is_object())
    throw std::runtime_error(path + ": must be an object of drivers, found " + t.type_name());
  int drivers = 0;
  for (auto driver = t.begin(); driver != t.end(); ++driver) {
    if (driver.key().rfind("_", 0) == 0) continue;  // comments
    const std::string where = path + ": " + excerpt(driver.key());
    if (!driver->is_object() || driver->empty())
      throw std::runtime_error(where + ": must be a non-empty object of metrics");
    for (auto m = driver->begin(); m != driver->end(); ++m) {
      const std::string at = where + "." + excerpt(m.key());
      if (!m->is_object() || m->empty())
        throw std::runtime_error(at + ": must be an object with min and/or max");
      for (auto b = m->begin(); b != m->end(); ++b) {
        if (b.key() != "min" && b.key() != "max")
          throw std::runtime_error(at + ": unknown bound '" + excerpt(b.key()) + "' (min or max)");
        if (!b->is_number() || !std::isfinite(b->get<double>()))
          throw std::runtime_error(at + "." + b.key() + ": must be a finite number");
      }
    }
    ++drivers;
  }
  if (drivers == 0) throw std::runtime_error(path + ": no thresholds (only comments or nothing)");
}

nlohmann::json parse_thresholds(const std::string& text, const std::string& source) {
  nlohmann::json t = parse_json(text);
  validate_thresholds(t, source);
  return t;
}

}  // namespace andp
