#include "common/run_info.hpp"

#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>

namespace andp {
namespace {

std::string run_command(const std::string& cmd) {
  std::array<char, 256> buf{};
  std::string out;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return out;
  while (fgets(buf.data(), buf.size(), pipe)) out += buf.data();
  pclose(pipe);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

}  // namespace

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      auto pos = line.find(':');
      if (pos != std::string::npos) return line.substr(pos + 2);
    }
  }
  return "unknown cpu";
}

RunInfo collect_run_info() {
  RunInfo info;
  const std::string src = ANDP_SOURCE_DIR;
  info.git_revision = run_command("git -C '" + src + "' rev-parse --short HEAD 2>/dev/null");
  if (info.git_revision.empty()) info.git_revision = "unknown";
  // Generated results are tracked but are outputs, not sources: a suite run rewriting them is not "dirty".
  if (!run_command("git -C '" + src +
                   "' status --porcelain --untracked-files=no -- . ':!results' 2>/dev/null")
           .empty())
    info.git_revision += "+dirty";
  std::array<char, 256> host{};
  gethostname(host.data(), host.size() - 1);
  info.machine = std::string(host.data()) + ", " + cpu_model() + ", " +
                 std::to_string(std::thread::hardware_concurrency()) + " cores";
  std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::array<char, 32> stamp{};
  std::strftime(stamp.data(), stamp.size(), "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  info.started_utc = stamp.data();
#ifdef ANDP_BUILD_DESCRIPTION
  info.build = ANDP_BUILD_DESCRIPTION;
#else
  info.build = "unknown";
#endif
  return info;
}

nlohmann::json to_json(const RunInfo& info) {
  return {{"git_revision", info.git_revision},
          {"machine", info.machine},
          {"started_utc", info.started_utc},
          {"build", info.build}};
}

void write_file_atomic(const std::string& path, const std::string& text) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  if (target.has_parent_path()) {
    std::error_code dir_ec;
    fs::create_directories(target.parent_path(), dir_ec);
    if (dir_ec)
      throw std::runtime_error(path + ": cannot create folder " + target.parent_path().string() + ": " +
                               dir_ec.message());
  }
  const fs::path tmp = target.string() + ".tmp." + std::to_string(getpid());
  std::error_code ec;
  bool written = false;
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot open for writing");
    out << text;
    out.flush();
    written = static_cast<bool>(out);
  }
  if (!written) {
    fs::remove(tmp, ec);  // the previous file, if any, is untouched
    throw std::runtime_error(path + ": write failed (disk full?)");
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    const std::string why = ec.message();
    fs::remove(tmp, ec);
    throw std::runtime_error(path + ": cannot replace: " + why);
  }
}

}  // namespace andp
