#pragma once
// What the commands say about a demo file's columns: the ones they do not read, named on one line
// (refuse_orientation_columns, for the orientation columns, is the learner's: andp/data/pose_demos.hpp).
#include <string>
#include <utility>
#include <vector>

#include "andp/data/demonstrations.hpp"

namespace andp::cli {

// A column a command does not read, and why.
struct UnusedColumn {
  std::string name, reason;
};

// "[data] <csv>: columns not used: image_wrist (...), gripper (...)" on std::cerr; nothing when `unused` is
// empty.
void report_unused_columns(const std::string& csv, const std::vector<UnusedColumn>& unused);

// The `image*` columns other than `image` (no command reads them), and `image` itself when `image_read` is
// false, with `reason` for it.
std::vector<UnusedColumn> unused_image_columns(const DemoSet& set, bool image_read,
                                               const std::string& reason);

}  // namespace andp::cli
