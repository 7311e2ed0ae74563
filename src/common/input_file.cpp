#include "common/input_file.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace andp {
namespace {

std::string prefix(const std::string& path, const std::string& what) {
  return what.empty() ? path + ": " : what + " '" + path + "': ";
}

std::string file_type(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "a device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

std::string megabytes(std::uintmax_t bytes) { return std::to_string(bytes >> 20) + " MB"; }

}  // namespace

std::uintmax_t require_input_file(const std::string& path, const std::string& what,
                                  std::uintmax_t max_bytes) {
  struct stat st {};
  if (path.empty()) throw std::runtime_error((what.empty() ? "input" : what) + ": empty file name");
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    throw std::runtime_error(prefix(path, what) + "cannot open: " +
                             (err == ENOENT ? std::string("no such file") : std::strerror(err)));
  }
  if (!S_ISREG(st.st_mode))
    throw std::runtime_error(prefix(path, what) + "cannot read: is " + file_type(st.st_mode) +
                             ", not a regular file");
  const auto size = static_cast<std::uintmax_t>(st.st_size);
  if (size > max_bytes)
    throw std::runtime_error(prefix(path, what) + "cannot read: " + megabytes(size) + ", above the " +
                             megabytes(max_bytes) + " this reader accepts");
  return size;
}

std::string read_input_file(const std::string& path, const std::string& what, std::uintmax_t max_bytes) {
  require_input_file(path, what, max_bytes);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(prefix(path, what) + "cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw std::runtime_error(prefix(path, what) + "read error");
  std::string text = ss.str();
  // The file may have grown after the check (it is being written): the limit holds for what was read too.
  if (text.size() > max_bytes)
    throw std::runtime_error(prefix(path, what) + "grew above " + megabytes(max_bytes) + " while being read");
  return text;
}

void require_distinct_output(const std::string& output, const std::string& option,
                             const std::vector<std::string>& inputs) {
  struct stat out {};
  if (output.empty() || ::stat(output.c_str(), &out) != 0) return;  // a new file cannot be an input
  for (const auto& input : inputs) {
    struct stat in {};
    if (input.empty() || ::stat(input.c_str(), &in) != 0) continue;
    if (in.st_dev == out.st_dev && in.st_ino == out.st_ino)
      throw std::runtime_error(option + " '" + output + "' is the input file '" + input +
                               "': writing it would destroy what this command reads; choose another name");
  }
}

}  // namespace andp
