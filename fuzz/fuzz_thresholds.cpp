// libFuzzer target: the regression thresholds reader of check_regression (parse_json + validate_thresholds).
// Any input must be refused with an exception or give thresholds that check something; a crash, a sanitizer
// report, a hang or an accepted document that checks nothing (the vacuous pass) is a bug.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <new>
#include <string>

#include "tools/regression_thresholds.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  nlohmann::json t;
  try {
    t = andp::parse_thresholds(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
  } catch (const std::bad_alloc&) {
    std::abort();
  } catch (const std::exception&) {
    return 0;
  }
  // Accepted: at least one driver with at least one finite bound, as check_regression relies on.
  int bounds = 0;
  for (auto driver = t.begin(); driver != t.end(); ++driver) {
    if (driver.key().rfind("_", 0) == 0) continue;
    for (const auto& metric : *driver)
      for (auto b = metric.begin(); b != metric.end(); ++b)
        bounds += (b.key() == "min" || b.key() == "max") && std::isfinite(b->get<double>());
  }
  if (bounds == 0) {
    std::fprintf(stderr, "parse_thresholds accepted a document that checks nothing\n");
    std::abort();
  }
  return 0;
}
