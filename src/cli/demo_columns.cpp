#include "demo_columns.hpp"

#include <iostream>
#include <stdexcept>

#include "andp/data/pose_demos.hpp"

namespace andp::cli {

void report_unused_columns(const std::string& csv, const std::vector<UnusedColumn>& unused) {
  if (unused.empty()) return;
  std::cerr << "[data] " << csv << ": columns not used:";
  for (size_t k = 0; k < unused.size(); ++k)
    std::cerr << (k == 0 ? " " : ", ") << unused[k].name << " (" << unused[k].reason << ")";
  std::cerr << "\n";
}

std::vector<UnusedColumn> unused_image_columns(const DemoSet& set, bool image_read,
                                               const std::string& reason) {
  std::vector<UnusedColumn> out;
  if (set.has_image_column && !image_read) out.push_back({"image", reason});
  for (const auto& name : set.extra_image_names)
    out.push_back({name, "only the column named exactly 'image' is read"});
  return out;
}

void refuse_orientation_columns(const DemoSet& set, const std::string& what, const std::string& remedy) {
  std::optional<OrientationColumns> c;
  try {
    c = find_orientation_columns(set.state_names, set.source);
  } catch (const std::runtime_error&) {
    return;  // an incomplete block (a lone 'rx', say) is not an orientation: plain state columns
  }
  if (!c) return;
  std::string names;
  for (const auto& n : c->names()) names += (names.empty() ? "" : ",") + n;
  throw std::runtime_error(set.source + ": columns " + names + " hold an orientation (" + c->kind_name() +
                           ", docs/demo_format.md), which " + what +
                           " would read as Euclidean coordinates: " + remedy);
}

}  // namespace andp::cli
