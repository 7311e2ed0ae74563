#pragma once
// Wording shared by the demo CSV reader (demo_csv.cpp) and velocity estimation (demonstrations.cpp), so that
// their messages name a set, count samples and print numbers alike. Not part of the library's interface.
#include <charconv>
#include <stdexcept>
#include <string>

#include "andp/data/demonstrations.hpp"

namespace andp::detail {

// The set's file, for messages.
inline std::string set_name(const DemoSet& set) { return set.source.empty() ? "<demo set>" : set.source; }

inline std::string samples_word(int n) { return std::to_string(n) + (n == 1 ? " sample" : " samples"); }

// The shortest form that parses back to the same bits.
inline std::string format_double(double v) {
  char buf[64];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  if (ec != std::errc()) throw std::runtime_error("format_double: to_chars failed");
  return std::string(buf, ptr);
}

}  // namespace andp::detail
