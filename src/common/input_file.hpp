#pragma once
// Opening the files a user hands us. A path may name a FIFO (opening it blocks until a writer comes), a
// device such as /dev/zero (reading never ends), a folder, or a file far larger than anything the project
// writes; every reader checks first, so such a path is refused with its name instead of hanging or
// exhausting memory. Outputs are checked against the inputs so that a command never overwrites what it reads.
#include <cstdint>
#include <string>
#include <vector>

namespace andp {

// The largest input file read whole into memory (demo CSVs, model and results JSON, scenes). The biggest file
// the project writes (a multi-task model or data set) is a few MB.
inline constexpr std::uintmax_t kMaxInputFileBytes = 256ull << 20;

// The size of `path` in bytes. Throws std::runtime_error "<what> '<path>': <problem>" ("" what: "<path>:
// <problem>") unless `path` is a regular file (symbolic links followed) of at most max_bytes.
std::uintmax_t require_input_file(const std::string& path, const std::string& what = "",
                                  std::uintmax_t max_bytes = kMaxInputFileBytes);

// The whole content of `path`, after require_input_file. Throws std::runtime_error naming the path.
std::string read_input_file(const std::string& path, const std::string& what = "",
                            std::uintmax_t max_bytes = kMaxInputFileBytes);

// Throws std::runtime_error "<option> '<output>' is also the input <input>; ..." when `output` names an
// existing file that is one of `inputs` (the same file, through any path or link).
void require_distinct_output(const std::string& output, const std::string& option,
                             const std::vector<std::string>& inputs);

}  // namespace andp
