#include "andp/eval/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace andp {
namespace {

void check_values(const char* fn, const std::vector<double>& values) {
  if (values.empty()) throw std::invalid_argument(std::string(fn) + ": no values");
  for (size_t i = 0; i < values.size(); ++i) {
    if (std::isnan(values[i])) {
      throw std::invalid_argument(std::string(fn) + ": value " + std::to_string(i) + " is NaN");
    }
  }
}

// Percentile of an already sorted, validated sample.
double sorted_percentile(const std::vector<double>& v, double p) {
  const double h = static_cast<double>(v.size() - 1) * p / 100.0;
  const size_t lo = static_cast<size_t>(std::floor(h));
  const double frac = h - static_cast<double>(lo);
  if (frac == 0.0 || lo + 1 >= v.size()) return v[lo];
  const double a = v[lo], b = v[lo + 1];
  if (a == b) return a;  // also inf == inf, where b - a would be NaN
  if (std::isinf(a) || std::isinf(b))
    return (std::isinf(a) && std::isinf(b)) ? std::nan("") : (std::isinf(a) ? a : b);
  // numpy's lerp: the form that is exact at both ends.
  return frac < 0.5 ? a + (b - a) * frac : b - (b - a) * (1.0 - frac);
}

void check_p(const char* fn, double p) {
  if (!(p >= 0.0 && p <= 100.0)) {
    throw std::invalid_argument(std::string(fn) + ": p = " + std::to_string(p) + " is outside [0, 100]");
  }
}

}  // namespace

double percentile(std::vector<double> values, double p) {
  check_values("percentile", values);
  check_p("percentile", p);
  std::sort(values.begin(), values.end());
  return sorted_percentile(values, p);
}

Summary summarize(const std::vector<double>& values) {
  check_values("summarize", values);
  std::vector<double> v = values;
  std::sort(v.begin(), v.end());
  Summary s;
  s.p25 = sorted_percentile(v, 25.0);
  s.median = sorted_percentile(v, 50.0);
  s.p75 = sorted_percentile(v, 75.0);
  double sum = 0.0;
  for (double x : v) sum += x;  // +inf and -inf together give NaN: the mean is undefined then
  s.mean = sum / static_cast<double>(v.size());
  s.min = v.front();
  s.max = v.back();
  s.count = static_cast<int>(v.size());
  return s;
}

}  // namespace andp
