// Regenerates results/README.md (the front-door README links to it) from the JSON files the drivers and
// micro-benchmarks wrote. Only reads results; never runs anything.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/json_file.hpp"
#include "common/run_info.hpp"

namespace fs = std::filesystem;

namespace {

std::string number_text(const nlohmann::json& v, int digits) {
  if (v.is_string()) return v.get<std::string>();  // "inf", "nan"
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  std::ostringstream os;
  os.precision(digits);
  os << v.get<double>();
  return os.str();
}

// The drivers' table cells (benchmarks/support/results.hpp): numbers, strings, percentiles
// {"p25", "median", "p75", ...} shown as in their Markdown, and counts {"count", "of"} as "k/n".
std::string cell(const nlohmann::json& v) {
  if (v.is_string() || v.is_number()) return number_text(v, 4);
  if (v.is_object() && v.contains("median")) {
    if (v.value("n", 0) == 0) return "-";
    return number_text(v.at("p25"), 3) + " / " + number_text(v.at("median"), 3) + " / " +
           number_text(v.at("p75"), 3);
  }
  if (v.is_object() && v.contains("count") && v.contains("of"))
    return number_text(v.at("count"), 4) + "/" + number_text(v.at("of"), 4);
  return v.dump();
}

std::string table_markdown(const nlohmann::json& t) {
  std::ostringstream os;
  os << "|";
  for (const auto& c : t.at("columns")) os << " " << c.get<std::string>() << " |";
  os << "\n|";
  for (size_t k = 0; k < t.at("columns").size(); ++k) os << (k ? " ---: |" : " --- |");
  os << "\n";
  for (const auto& row : t.at("rows")) {
    os << "|";
    for (const auto& c : row) os << " " << cell(c) << " |";
    os << "\n";
  }
  return os.str();
}

// A measurement of its own format (python/tools/measure_overhead.py): its numbers and its note, one line.
std::string measurement_markdown(const std::string& name, const nlohmann::json& j) {
  std::ostringstream os;
  os << "**" << name << "**";
  if (j.contains("what") && j.at("what").is_string()) os << ": " << j.at("what").get<std::string>();
  os << "\n\n| quantity | value |\n| --- | ---: |\n";
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it->is_number()) os << "| " << it.key() << " | " << cell(*it) << " |\n";
  return os.str();
}

// Google Benchmark JSON: one row per benchmark (medians when repetitions ran), times in the file's unit.
// Other JSON in results/micro/ (no "context" and "benchmarks") is a measurement of its own format.
std::string micro_markdown(const std::string& name, const nlohmann::json& j) {
  if (!j.is_object() || !j.contains("context") || !j.contains("benchmarks"))
    return measurement_markdown(name, j);
  std::ostringstream os;
  os << "**" << name << "** (" << j.at("context").value("date", "") << ", "
     << j.at("context").value("num_cpus", 0)
     << " CPUs)\n\n| benchmark | wall | CPU | counters |\n| --- | ---: | ---: | --- |\n";
  for (const auto& b : j.at("benchmarks")) {
    const std::string agg = b.value("aggregate_name", "");
    if (!agg.empty() && agg != "median") continue;
    std::ostringstream counters;
    static const std::vector<std::string> standard = {"name",
                                                      "family_index",
                                                      "per_family_instance_index",
                                                      "run_name",
                                                      "run_type",
                                                      "repetitions",
                                                      "repetition_index",
                                                      "threads",
                                                      "iterations",
                                                      "real_time",
                                                      "cpu_time",
                                                      "time_unit",
                                                      "aggregate_name",
                                                      "aggregate_unit",
                                                      "label",
                                                      "error_occurred",
                                                      "error_message"};
    for (auto it = b.begin(); it != b.end(); ++it)
      if (std::find(standard.begin(), standard.end(), it.key()) == standard.end() && it->is_number())
        counters << it.key() << "=" << cell(*it) << " ";
    const std::string unit = b.value("time_unit", "ns");
    os << "| " << b.at("name").get<std::string>() << " | " << cell(b.at("real_time")) << " " << unit << " | "
       << cell(b.at("cpu_time")) << " " << unit << " | " << counters.str() << b.value("label", "") << " |\n";
  }
  return os.str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Collect results/*.json into results/README.md"};
  std::string root = ANDP_SOURCE_DIR;
  app.add_option("--root", root, "Project root")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    const fs::path results = fs::path(root) / "results";
    std::ostringstream summary, index;
    std::vector<fs::path> reports, micros;
    if (fs::exists(results))
      for (const auto& e : fs::recursive_directory_iterator(results)) {
        if (e.path().extension() != ".json" || e.path().string().find("/shards/") != std::string::npos)
          continue;
        if (e.path().parent_path().filename() == "micro")
          micros.push_back(e.path());
        else if (e.path().stem() == e.path().parent_path().filename())
          reports.push_back(e.path());
      }
    std::sort(reports.begin(), reports.end());
    std::sort(micros.begin(), micros.end());
    for (const auto& p : reports) {
      const auto j = andp::read_json_file(p.string());
      const std::string rel =
          fs::relative(p.parent_path(), results).string() + "/" + p.stem().string() + ".md";
      summary << "### [" << j.value("title", p.stem().string()) << "](" << rel << ")\n\n";
      if (!j.at("tables").empty()) {
        // The headline is the first table of percentiles if there is one (that is what the paper reports),
        // else the first table.
        nlohmann::json headline = j.at("tables")[0];
        for (const auto& t : j.at("tables")) {
          std::string title = t.value("title", "");
          std::transform(title.begin(), title.end(), title.begin(), ::tolower);
          if (title.find("percentile") != std::string::npos) {
            headline = t;
            break;
          }
        }
        summary << "*" << headline.value("title", "") << "*\n\n" << table_markdown(headline) << "\n";
      }
      summary << "wall time " << cell(j.value("wall_seconds", 0.0)) << " s, seed " << j.value("seed", 0)
              << ", git " << j.at("provenance").value("git_revision", "?") << "\n\n";
    }
    for (const auto& p : micros)
      summary << micro_markdown(p.stem().string(), andp::read_json_file(p.string())) << "\n";
    index << "# Results\n\nGenerated by `build/bin/collect_results` from the JSON files in this folder; "
             "regenerate everything with `scripts/bench.sh`.\n\n"
          << summary.str();
    andp::write_file_atomic((results / "README.md").string(), index.str());

    std::cout << "collected " << reports.size() << " reports and " << micros.size() << " micro-benchmarks\n";
    return 0;
  } catch (const std::exception& ex) {
    std::cerr << "collect_results: error: " << ex.what() << "\n";
    return 1;
  }
}
