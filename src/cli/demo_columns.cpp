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

}  // namespace andp::cli
