// CI regression check: compares the metrics of a results folder (written by the drivers, usually with
// --quick) with the thresholds committed in benchmarks/regression_thresholds.json. Exit 0 when every metric
// is inside its bounds, 1 otherwise (each violation is printed), 2 on a missing or malformed file, a
// thresholds file that checks nothing (empty, only comments, a misspelled bound) or an --only naming no
// driver in it.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "common/json_file.hpp"
#include "tools/regression_thresholds.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Compare driver metrics with committed regression thresholds"};
  std::string results, thresholds = std::string(ANDP_SOURCE_DIR) + "/benchmarks/regression_thresholds.json";
  std::vector<std::string> only;
  app.add_option("--results", results, "Folder holding <driver>/<driver>.json")->required();
  app.add_option("--thresholds", thresholds, "Thresholds file")->capture_default_str();
  app.add_option("--only", only, "Check only these drivers")->delimiter(',');
  CLI11_PARSE(app, argc, argv);
  try {
    const auto t = andp::read_json_file(thresholds);
    andp::validate_thresholds(t, thresholds);
    for (const auto& name : only)
      if (!t.contains(name) || name.rfind("_", 0) == 0)
        throw std::runtime_error("--only names '" + name + "', which has no thresholds in " + thresholds);
    int violations = 0, checked = 0;
    for (auto driver = t.begin(); driver != t.end(); ++driver) {
      if (driver.key().rfind("_", 0) == 0) continue;  // comments
      if (!only.empty() && std::find(only.begin(), only.end(), driver.key()) == only.end()) continue;
      const std::string file = results + "/" + driver.key() + "/" + driver.key() + ".json";
      if (!std::filesystem::exists(file)) {
        std::cout << "MISSING " << file << " (driver did not run or failed)\n";
        ++violations;
        continue;
      }
      const auto result = andp::read_json_file(file);
      if (!result.is_object() || !result.contains("metrics") || !result.at("metrics").is_object())
        throw std::runtime_error(file + ": no 'metrics' object");
      const auto& metrics = result.at("metrics");
      for (auto m = driver->begin(); m != driver->end(); ++m) {
        ++checked;
        if (!metrics.contains(m.key()) || !metrics.at(m.key()).is_number()) {
          std::cout << "MISSING " << driver.key() << ": metric " << m.key() << "\n";
          ++violations;
          continue;
        }
        const double v = metrics.at(m.key()).get<double>();
        const bool low = m->contains("min") && !(v >= m->at("min").get<double>());
        const bool high = m->contains("max") && !(v <= m->at("max").get<double>());
        std::cout << (low || high ? "FAIL " : "ok   ") << driver.key() << ": " << m.key() << " = " << v
                  << (m->contains("min") ? " (min " + m->at("min").dump() + ")" : "")
                  << (m->contains("max") ? " (max " + m->at("max").dump() + ")" : "") << "\n";
        violations += low || high;
      }
    }
    if (checked == 0 && violations == 0) throw std::runtime_error("no metric was checked");
    std::cout << "regression: " << checked - violations << " passed, " << violations << " failed\n";
    return violations == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "check_regression: error: " << e.what() << "\n";
    return 2;
  }
}
