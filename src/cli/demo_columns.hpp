#pragma once
// What the commands say about a demo file's columns: the ones they do not read, named on one line, and the
// orientation columns that must not be read as Euclidean coordinates.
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

// Throws std::runtime_error when the state columns hold a complete orientation block (rx,ry,rz or
// qw,qx,qy,qz) that `what` would otherwise read as Euclidean coordinates; `remedy` says what to do.
void refuse_orientation_columns(const DemoSet& set, const std::string& what, const std::string& remedy);

}  // namespace andp::cli
