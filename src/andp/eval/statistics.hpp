#pragma once
// Order statistics for result tables (median and quartiles over seeds, demos or rollouts), matching numpy's
// default percentile ("linear" method) so numbers are comparable with the papers' Python tooling.
//
// Values: NaN is rejected (std::invalid_argument naming the function and the index), because a NaN has no
// rank and would silently corrupt every order statistic; map failures to +inf (or drop them) explicitly
// before summarising. Infinities are allowed and rank as the extreme values, e.g. the time to converge of
// a rollout that never converges is +inf: interpolating between a finite value and +inf gives +inf, and a
// percentile that falls exactly on a finite rank stays finite. (-inf with +inf interpolates to NaN, as in
// numpy.)
#include <vector>

namespace andp {

// The p-th percentile, p in [0, 100], of a non-empty sample: with the values sorted ascending and
// h = (n - 1) p / 100, v[floor(h)] + (h - floor(h)) (v[floor(h) + 1] - v[floor(h)]).
double percentile(std::vector<double> values, double p);

struct Summary {
  double p25 = 0.0, median = 0.0, p75 = 0.0;  // percentile() at 25, 50, 75
  double mean = 0.0;                          // +inf if any value is +inf (NaN if +inf and -inf)
  double min = 0.0, max = 0.0;
  int count = 0;
};

// All of Summary for a non-empty sample without NaN.
Summary summarize(const std::vector<double>& values);

}  // namespace andp
