#pragma once
// Provenance written into every results file: git revision, machine, time, so a table can be traced back.
#include <string>

#include <nlohmann/json.hpp>

namespace andp {

struct RunInfo {
  std::string git_revision;  // `git rev-parse --short HEAD` of the source tree, "+dirty" if modified
  std::string machine;       // hostname, CPU model and core count
  std::string started_utc;   // ISO 8601
  std::string build;         // compiler, build type, flags, instruction set (ANDP_BUILD_DESCRIPTION)
};

RunInfo collect_run_info();
// The CPU's model name from /proc/cpuinfo ("unknown cpu" when absent).
std::string cpu_model();
nlohmann::json to_json(const RunInfo& info);

// Writes `text` to `path` atomically (temporary file + rename), so a crash never leaves a half-written file
// in place of a good one. Throws std::runtime_error naming the path on failure.
void write_file_atomic(const std::string& path, const std::string& text);

}  // namespace andp
