#include "andp/eval/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "andp/test_helpers.hpp"

namespace {

using andp::Mat;
using andp::Vec;
namespace m = andp::metrics;
using ::testing::HasSubstr;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Columns from a list of points.
Mat cols(std::initializer_list<std::initializer_list<double>> points) {
  const int d = static_cast<int>(points.begin()->size());
  Mat out(d, static_cast<int>(points.size()));
  int j = 0;
  for (const auto& p : points) {
    int i = 0;
    for (double v : p) out(i++, j) = v;
    ++j;
  }
  return out;
}

Mat random_curve(std::mt19937& rng, int d, int T) {
  std::normal_distribution<double> n(0.0, 1.0);
  Mat c(d, T);
  for (int j = 0; j < T; ++j)
    for (int i = 0; i < d; ++i) c(i, j) = n(rng);
  return c;
}

using andp::test::expect_invalid;

// ---- Brute-force references, written from the definitions --------------------------------------------

// Every monotone warping path from (0, 0) to (n-1, m-1) with steps (1,0), (0,1), (1,1), by plain recursion.
// Calls visit(path) for each. Exponential: only for curves of a few points.
void enumerate_paths(int n, int m, std::vector<std::pair<int, int>>& path,
                     const std::function<void(const std::vector<std::pair<int, int>>&)>& visit) {
  const auto [i, j] = path.back();
  if (i == n - 1 && j == m - 1) {
    visit(path);
    return;
  }
  const int steps[3][2] = {{1, 0}, {0, 1}, {1, 1}};
  for (const auto& s : steps) {
    if (i + s[0] < n && j + s[1] < m) {
      path.emplace_back(i + s[0], j + s[1]);
      enumerate_paths(n, m, path, visit);
      path.pop_back();
    }
  }
}

struct BruteDtw {
  double distance;
  int shortest_optimal_length;
};

// Minimum over all warping paths of the summed Euclidean cost; among (near-)optimal paths, the shortest.
BruteDtw brute_dtw(const Mat& a, const Mat& b) {
  std::vector<std::pair<double, int>> all;
  std::vector<std::pair<int, int>> path{{0, 0}};
  enumerate_paths(static_cast<int>(a.cols()), static_cast<int>(b.cols()), path, [&](const auto& p) {
    double c = 0.0;
    for (auto [i, j] : p) c += (a.col(i) - b.col(j)).norm();
    all.emplace_back(c, static_cast<int>(p.size()));
  });
  double best = kInf;
  for (auto& [c, l] : all) best = std::min(best, c);
  int len = 1 << 30;
  for (auto& [c, l] : all)
    if (c <= best + 1e-12) len = std::min(len, l);
  return {best, len};
}

// Discrete Frechet straight from the definition: min over all couplings of the max matched distance.
double brute_frechet_couplings(const Mat& a, const Mat& b) {
  double best = kInf;
  std::vector<std::pair<int, int>> path{{0, 0}};
  enumerate_paths(static_cast<int>(a.cols()), static_cast<int>(b.cols()), path, [&](const auto& p) {
    double worst = 0.0;
    for (auto [i, j] : p) worst = std::max(worst, (a.col(i) - b.col(j)).norm());
    best = std::min(best, worst);
  });
  return best;
}

// Eiter & Mannila's recursive formulation, unmemoised (exponential calls): an independent code path from
// the iterative DP.
double em_recursive(const Mat& a, const Mat& b, int i, int j) {
  const double d = (a.col(i) - b.col(j)).norm();
  if (i == 0 && j == 0) return d;
  if (i == 0) return std::max(em_recursive(a, b, 0, j - 1), d);
  if (j == 0) return std::max(em_recursive(a, b, i - 1, 0), d);
  return std::max(std::min({em_recursive(a, b, i - 1, j), em_recursive(a, b, i - 1, j - 1),
                            em_recursive(a, b, i, j - 1)}),
                  d);
}

// Textbook DTW with the full (n+1) x (m+1) matrix and infinite borders.
double full_matrix_dtw(const Mat& a, const Mat& b) {
  const int n = static_cast<int>(a.cols()), mm = static_cast<int>(b.cols());
  Mat D = Mat::Constant(n + 1, mm + 1, kInf);
  D(0, 0) = 0.0;
  for (int i = 1; i <= n; ++i)
    for (int j = 1; j <= mm; ++j)
      D(i, j) = (a.col(i - 1) - b.col(j - 1)).norm() + std::min({D(i - 1, j), D(i, j - 1), D(i - 1, j - 1)});
  return D(n, mm);
}

// ---- SEDS error, RMSE, e-dot, V_rmse -------------------------------------------------------------------

TEST(SedsError, ZeroForIdenticalNonZeroFields) {
  std::mt19937 rng(1);
  const Mat v = random_curve(rng, 3, 50);
  EXPECT_NEAR(m::seds_error(v, v), 0.0, 1e-12);
}

TEST(SedsError, HandComputedCase) {
  // t0: v=(1,0), v^=(0,1): cos term 1, |v-v^|^2/|v|^2 = 2 -> sqrt(0.6 + 0.8).
  // t1: v=(2,0), v^=(1,0): cos term 0, 1/4 -> sqrt(0.4 * 0.25).
  // t2: v=(0,2), v^=(0,1): as t1; uses |v| = 2, not |v_x| = 0 (which would give ~1e20).
  const Mat v = cols({{1, 0}, {2, 0}, {0, 2}});
  const Mat vh = cols({{0, 1}, {1, 0}, {0, 1}});
  EXPECT_NEAR(m::seds_error(v, vh), (std::sqrt(1.4) + 2 * std::sqrt(0.1)) / 3.0, 1e-12);
  // r and q weight the two terms: r = 1, q = 0 leaves the cosine term only.
  EXPECT_NEAR(m::seds_error(v, vh, 1.0, 0.0), 1.0 / 3.0, 1e-12);
}

TEST(SedsError, ZeroDemoVelocityContributesSqrtR) {
  // The LASA end sample: v = 0 and v^ = 0 -> cos term 1 (v.v^ = 0), magnitude term 0.
  const Mat z = Mat::Zero(2, 1);
  EXPECT_NEAR(m::seds_error(z, z), std::sqrt(0.6), 1e-12);
}

TEST(VelocityRmse, HandComputed) {
  const Mat v = cols({{0, 0}, {1, 1}});
  const Mat vh = cols({{3, 4}, {1, 1}});
  EXPECT_NEAR(m::lpvds_rmse(v, vh), std::sqrt(12.5) / 2.0, 1e-12);
  EXPECT_NEAR(m::lpvds_rmse(vh, v), std::sqrt(12.5) / 2.0, 1e-12);
}

TEST(CosineError, SameOrthogonalOppositeAndZero) {
  const Mat v = cols({{1, 0}, {1, 0}, {1, 0}, {0, 0}, {2, 2}});
  const Mat vh = cols({{3, 0}, {0, 5}, {-1, 0}, {1, 1}, {1, 1}});
  // 0 + 1 + 2 + 0 (zero vector) + 0, over 5 samples.
  EXPECT_NEAR(m::cosine_error(v, vh), 3.0 / 5.0, 1e-12);
}

TEST(VRmse, SkipsSamplesAtTheAttractor) {
  const Vec target = Vec::Zero(2);
  const Mat x = cols({{1, 0}, {0, 2}, {0, 0}});
  const Mat v = cols({{0, 0}, {0, 0}, {0, 0}});
  const Mat vh = cols({{3, 4}, {0, 1}, {100, 100}});  // the last is inside the radius: ignored
  EXPECT_NEAR(m::rmse_away_from_attractor(x, v, vh, target), std::sqrt((25.0 + 1.0) / 2.0), 1e-12);
  expect_invalid([&] { m::rmse_away_from_attractor(Mat::Zero(2, 3), v, vh, target); },
                 "rmse_away_from_attractor: no sample");
}

// ---- DTW -------------------------------------------------------------------------------------------

TEST(Dtw, HandComputedThreePointExample) {
  // Costs |a_i - b_j|: rows a0: 0 0 2, a1: 1 1 1, a2: 2 2 0. Optimal cost 1, reached by the diagonal
  // (length 3) and by two length-4 paths through (0,1): the shortest is counted.
  const Mat a = cols({{0, 0}, {1, 0}, {2, 0}});
  const Mat b = cols({{0, 0}, {0, 0}, {2, 0}});
  const auto r = m::dtw_with_path_length(a, b);
  EXPECT_DOUBLE_EQ(r.distance, 1.0);
  EXPECT_EQ(r.path_length, 3);
  EXPECT_DOUBLE_EQ(m::dtw(a, b), 1.0);
  EXPECT_DOUBLE_EQ(m::dtw_per_point(a, b), 1.0 / 3.0);
}

TEST(Dtw, UnequalLengthsHandComputed) {
  // a = 0, 1, 2 and b = 0, 2 (1-D): D = [[0, 2], [1, 1], [3, 1]] -> 1 over a path of 3 cells.
  const Mat a = cols({{0}, {1}, {2}});
  const Mat b = cols({{0}, {2}});
  const auto r = m::dtw_with_path_length(a, b);
  EXPECT_DOUBLE_EQ(r.distance, 1.0);
  EXPECT_EQ(r.path_length, 3);
}

TEST(Dtw, MatchesPathEnumerationOnShortRandomCurves) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 1 + trial % 5, k = 1 + (trial / 5) % 5;
    const Mat a = random_curve(rng, 2, n), b = random_curve(rng, 2, k);
    const BruteDtw ref = brute_dtw(a, b);
    const auto r = m::dtw_with_path_length(a, b);
    EXPECT_NEAR(r.distance, ref.distance, 1e-10) << n << "x" << k;
    EXPECT_EQ(r.path_length, ref.shortest_optimal_length) << n << "x" << k;
  }
}

TEST(Dtw, MatchesFullMatrixReferenceAndIsSymmetric) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 10; ++trial) {
    const Mat a = random_curve(rng, 3, 20 + 7 * trial), b = random_curve(rng, 3, 45 - 3 * trial);
    const double ref = full_matrix_dtw(a, b);
    EXPECT_NEAR(m::dtw(a, b), ref, 1e-9 * ref);
    EXPECT_NEAR(m::dtw(b, a), ref, 1e-9 * ref);
    EXPECT_EQ(m::dtw_with_path_length(a, b).path_length, m::dtw_with_path_length(b, a).path_length);
  }
  const Mat a = random_curve(rng, 2, 30);
  EXPECT_EQ(m::dtw(a, a), 0.0);
  EXPECT_EQ(m::dtw_with_path_length(a, a).path_length, 30);
}

TEST(Dtw, PathLengthWithinBounds) {
  std::mt19937 rng(3);
  const Mat a = random_curve(rng, 2, 40), b = random_curve(rng, 2, 25);
  const auto r = m::dtw_with_path_length(a, b);
  EXPECT_GE(r.path_length, 40);
  EXPECT_LE(r.path_length, 40 + 25 - 1);
  EXPECT_DOUBLE_EQ(m::dtw_per_point(a, b), r.distance / r.path_length);
}

TEST(Dtw, OpenBeginEqualsTheBestSuffixOfTheReference) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 20; ++trial) {
    const Mat q = random_curve(rng, 3, 5 + trial % 7), ref = random_curve(rng, 3, 8 + trial % 11);
    m::DtwResult best{std::numeric_limits<double>::infinity(), 0};
    for (Eigen::Index j0 = 0; j0 < ref.cols(); ++j0) {
      const auto r = m::dtw_with_path_length(q, ref.middleCols(j0, ref.cols() - j0));
      if (r.distance < best.distance || (r.distance == best.distance && r.path_length < best.path_length))
        best = r;
    }
    const auto open = m::dtw_open_begin(q, ref);
    EXPECT_NEAR(open.distance, best.distance, 1e-10) << trial;
    EXPECT_EQ(open.path_length, best.path_length) << trial;
    EXPECT_LE(open.distance, m::dtw(q, ref) + 1e-12);
  }
  // A query that is exactly the second half of the reference matches it at zero cost.
  const Mat ref = random_curve(rng, 2, 30);
  EXPECT_EQ(m::dtw_open_begin_per_point(ref.rightCols(12), ref), 0.0);
  EXPECT_THROW(m::dtw_open_begin(ref, Mat(3, 4)), std::invalid_argument);
}

// ---- Resampling ----------------------------------------------------------------------------------

TEST(Resample, KeepsEndpointsAndSpacesEquallyAroundACorner) {
  const Mat a = cols({{0, 0}, {1, 0}, {1, 1}});
  const Mat r = m::resample_by_arc_length(a, 5);
  const Mat expected = cols({{0, 0}, {0.5, 0}, {1, 0}, {1, 0.5}, {1, 1}});
  EXPECT_TRUE(r.isApprox(expected, 1e-12)) << r;
}

TEST(Resample, UnevenSamplingAndRepeatedPointsGiveEqualSpacing) {
  // A straight line sampled unevenly, with repeated points at the start, middle and end.
  const Mat a = cols({{0, 0}, {0, 0}, {0.1, 0}, {1, 0}, {1, 0}, {1, 0}, {2.5, 0}, {3, 0}, {3, 0}});
  const int n = 13;
  const Mat r = m::resample_by_arc_length(a, n);
  ASSERT_EQ(r.cols(), n);
  EXPECT_EQ(r.col(0), a.col(0));
  EXPECT_EQ(r.col(n - 1), a.col(a.cols() - 1));
  for (int k = 0; k + 1 < n; ++k) EXPECT_NEAR((r.col(k + 1) - r.col(k)).norm(), 3.0 / (n - 1), 1e-12);
}

TEST(Resample, RandomCurveSpacingAlongArcLength) {
  // On a zig-zag, each resampled point sits at arc length k L / (n-1): check by re-measuring arc length.
  std::mt19937 rng(5);
  const Mat a = random_curve(rng, 2, 12);
  double L = 0.0;
  for (int t = 1; t < a.cols(); ++t) L += (a.col(t) - a.col(t - 1)).norm();
  const int n = 50;
  const Mat r = m::resample_by_arc_length(a, n);
  // Every resampled point must lie on the polyline at arc length s_k: find it by brute force.
  for (int k = 0; k < n; ++k) {
    const double s = L * k / (n - 1);
    double acc = 0.0;
    Vec p = a.col(a.cols() - 1);
    for (int t = 1; t < a.cols(); ++t) {
      const double len = (a.col(t) - a.col(t - 1)).norm();
      if (acc + len >= s) {
        p = a.col(t - 1) + (s - acc) / len * (a.col(t) - a.col(t - 1));
        break;
      }
      acc += len;
    }
    EXPECT_NEAR((r.col(k) - p).norm(), 0.0, 1e-9) << "k = " << k;
  }
}

TEST(Resample, DegenerateCurvesAndBadN) {
  const Mat single = cols({{2, 3}});
  const Mat r = m::resample_by_arc_length(single, 4);
  ASSERT_EQ(r.cols(), 4);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(r.col(k), single.col(0));
  const Mat still = cols({{1, 1}, {1, 1}, {1, 1}});
  EXPECT_EQ(m::resample_by_arc_length(still, 3), Mat::Ones(2, 3));
  expect_invalid([&] { m::resample_by_arc_length(still, 1); }, "resample_by_arc_length: n = 1");
}

// ---- Frechet ---------------------------------------------------------------------------------------

TEST(Frechet, MatchesBruteForceOnShortRandomCurves) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 36; ++trial) {
    const int n = 1 + trial % 6, k = 1 + trial / 6;
    const Mat a = random_curve(rng, 2, n), b = random_curve(rng, 2, k);
    const double got = m::frechet_discrete(a, b);
    EXPECT_DOUBLE_EQ(got, brute_frechet_couplings(a, b)) << n << "x" << k;
    EXPECT_DOUBLE_EQ(got, em_recursive(a, b, n - 1, k - 1)) << n << "x" << k;
    EXPECT_DOUBLE_EQ(got, m::frechet_discrete(b, a));
  }
}

TEST(Frechet, KnownValues) {
  // Parallel lines at distance 1, different sampling: every coupling has max >= 1, the natural one = 1.
  const Mat a = cols({{0, 0}, {1, 0}, {2, 0}});
  const Mat b = cols({{0, 1}, {2, 1}});
  EXPECT_DOUBLE_EQ(m::frechet_discrete(a, b), std::sqrt(2.0));  // a_1 must match b_0 or b_1
  const Mat b3 = cols({{0, 1}, {1, 1}, {2, 1}});
  EXPECT_DOUBLE_EQ(m::frechet_discrete(a, b3), 1.0);
  EXPECT_EQ(m::frechet_discrete(a, a), 0.0);
  // Unlike DTW, Frechet is bounded below by the endpoint distances.
  const Mat c = cols({{0, 0}, {2, 0}, {5, 0}});
  EXPECT_GE(m::frechet_discrete(a, c), 3.0);
}

// ---- Swept error area ------------------------------------------------------------------------------

TEST(SweptErrorArea, UnitSquareSweep) {
  const Mat a = cols({{0, 0}, {1, 0}});
  const Mat b = cols({{0, 1}, {1, 1}});
  EXPECT_DOUBLE_EQ(m::swept_error_area(a, b), 1.0);
  EXPECT_DOUBLE_EQ(m::swept_error_area(b, a), 1.0);
  // The same sweep in 11 steps: the strips sum to the square.
  Mat a11(2, 11), b11(2, 11);
  for (int t = 0; t < 11; ++t) {
    a11.col(t) << t / 10.0, 0.0;
    b11.col(t) << t / 10.0, 1.0;
  }
  EXPECT_NEAR(m::swept_error_area(a11, b11), 1.0, 1e-12);
  EXPECT_EQ(m::swept_error_area(a11, a11), 0.0);
}

TEST(SweptErrorArea, TrapezoidAndBowTieShoelaceVariant) {
  // Trapezoid (0,0),(2,0),(1,1),(0,1): area 1.5.
  EXPECT_DOUBLE_EQ(m::swept_error_area(cols({{0, 0}, {2, 0}}), cols({{0, 1}, {1, 1}})), 1.5);
  // Crossing segments: the two lobes of the bow tie cancel under the shoelace formula (documented).
  EXPECT_NEAR(m::swept_error_area(cols({{0, 0}, {1, 1}}), cols({{0, 1}, {1, 0}})), 0.0, 1e-15);
}

TEST(SweptErrorArea, ThreeDUsesTriangles) {
  // Unit square in the x-z plane, and the trapezoid lifted into 3-D: same areas as in 2-D.
  EXPECT_NEAR(m::swept_error_area(cols({{0, 5, 0}, {1, 5, 0}}), cols({{0, 5, 1}, {1, 5, 1}})), 1.0, 1e-12);
  EXPECT_NEAR(m::swept_error_area(cols({{0, 0, 0}, {2, 0, 0}}), cols({{0, 1, 0}, {1, 1, 0}})), 1.5, 1e-12);
}

TEST(SweptErrorArea, UnequalLengthsThrowOrResample) {
  const Mat a = cols({{0, 0}, {0.2, 0}, {1, 0}});
  const Mat b = cols({{0, 1}, {1, 1}});
  expect_invalid([&] { m::swept_error_area(a, b); }, "swept_error_area: a has 3 samples");
  EXPECT_NEAR(m::swept_error_area_resampled(a, b, 20), 1.0, 1e-12);
  expect_invalid([&] { m::swept_error_area(cols({{0}, {1}}), cols({{1}, {2}})); }, "needs d >= 2");
}

// ---- Convergence -----------------------------------------------------------------------------------

TEST(Convergence, FinalDistance) {
  const Mat x = cols({{5, 5}, {3, 4}});
  EXPECT_DOUBLE_EQ(m::final_distance(x, Vec::Zero(2)), 5.0);
  Vec target(2);
  target << 3, 4;
  EXPECT_DOUBLE_EQ(m::final_distance(x, target), 0.0);
}

TEST(Convergence, TimeToConvergeOnAHandBuiltTrajectory) {
  // Distances to x* = 0: 5, 3, 0.5, 2, 0.5, 0.2, 0.1 at t = 0, 0.1, ..., 0.6. With radius 1 the trajectory
  // enters at t = 0.2, leaves at 0.3 and re-enters for good at t = 0.4.
  const Mat x = cols({{5, 0}, {0, 3}, {0.5, 0}, {0, -2}, {-0.3, 0.4}, {0.2, 0}, {0, 0.1}});
  Vec t(7);
  t << 0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  const Vec target = Vec::Zero(2);
  EXPECT_DOUBLE_EQ(m::time_to_converge(t, x, target, 1.0), 0.4);
  EXPECT_DOUBLE_EQ(m::time_to_converge(t, x, target, 0.15), 0.6);
  EXPECT_DOUBLE_EQ(m::time_to_converge(t, x, target, 10.0), 0.0);
  EXPECT_EQ(m::time_to_converge(t, x, target, 0.05), kInf);
  Vec bad = t;
  bad(3) = 0.05;
  expect_invalid([&] { m::time_to_converge(bad, x, target, 1.0); },
                 "time_to_converge: t decreases at entry 3");
  expect_invalid([&] { m::time_to_converge(t.head(6), x, target, 1.0); }, "t has 6 entries, x has 7");
  expect_invalid([&] { m::time_to_converge(t, x, target, -1.0); }, "radius");
}

TEST(Convergence, MaxDistanceIncrease) {
  // V = 4, 1, 2.25, 0: increases by 1.25 once.
  const Mat x = cols({{2, 0}, {1, 0}, {0, 1.5}, {0, 0}});
  EXPECT_DOUBLE_EQ(m::max_distance_increase(x, Vec::Zero(2)), 1.25);
  const Mat mono = cols({{2, 0}, {1, 0}, {0.5, 0}, {0, 0}});
  EXPECT_DOUBLE_EQ(m::max_distance_increase(mono, Vec::Zero(2)), -0.25);
  expect_invalid([&] { m::max_distance_increase(cols({{1, 1}}), Vec::Zero(2)); }, "at least 2 samples");
}

// ---- Validation ------------------------------------------------------------------------------------

TEST(Validation, DimensionAndSampleMismatchesNameTheFunction) {
  const Mat a2 = Mat::Ones(2, 5), a3 = Mat::Ones(3, 5), a2_4 = Mat::Ones(2, 4);
  expect_invalid([&] { m::dtw(a2, a3); }, "dtw: a has 2 rows, b has 3");
  expect_invalid([&] { m::dtw_per_point(a2, a3); }, "dtw_per_point: a has 2 rows, b has 3");
  expect_invalid([&] { m::frechet_discrete(a2, a3); }, "frechet_discrete: a has 2 rows, b has 3");
  expect_invalid([&] { m::seds_error(a2, a2_4); },
                 "seds_error: v_demo has 5 samples (columns), v_pred has 4");
  expect_invalid([&] { m::lpvds_rmse(a2, a3); }, "lpvds_rmse: v_demo has 2 rows");
  expect_invalid([&] { m::cosine_error(a2, a2_4); }, "cosine_error: v_demo has 5 samples");
  expect_invalid([&] { m::rmse_away_from_attractor(a3, a2, a2, Vec::Zero(3)); },
                 "rmse_away_from_attractor: x has 3 rows, v_demo has 2");
  expect_invalid([&] { m::rmse_away_from_attractor(a2, a2, a2, Vec::Zero(3)); },
                 "rmse_away_from_attractor: attractor has 3 entries, x has 2 rows");
  expect_invalid([&] { m::final_distance(a2, Vec::Zero(3)); }, "final_distance: attractor has 3 entries");
  expect_invalid([&] { m::swept_error_area(a2, a3); }, "swept_error_area: a has 2 rows, b has 3");
}

TEST(Validation, EmptyAndNonFiniteInputs) {
  const Mat empty(2, 0), ok = Mat::Ones(2, 3);
  expect_invalid([&] { m::dtw(empty, ok); }, "dtw: a is empty (2 x 0)");
  expect_invalid([&] { m::frechet_discrete(ok, empty); }, "frechet_discrete: b is empty");
  expect_invalid([&] { m::resample_by_arc_length(empty, 5); }, "resample_by_arc_length: a is empty");
  expect_invalid([&] { m::final_distance(empty, Vec::Zero(2)); }, "final_distance: x is empty");
  Mat nan = ok;
  nan(1, 2) = std::nan("");
  expect_invalid([&] { m::seds_error(ok, nan); }, "seds_error: v_pred(1, 2) is NaN");
  expect_invalid([&] { m::dtw(nan, ok); }, "dtw: a(1, 2) is NaN");
  Mat inf = ok;
  inf(0, 1) = kInf;
  expect_invalid([&] { m::frechet_discrete(ok, inf); }, "frechet_discrete: b(0, 1) is infinite");
  Vec bad_target = Vec::Zero(2);
  bad_target(0) = std::nan("");
  expect_invalid([&] { m::final_distance(ok, bad_target); }, "final_distance: attractor(0) is not finite");
}

// A sine-like path: y runs 0 -> 1, z = 0.1 cos(4 pi y) - 0.02 + a 3 mm wiggle at y = 0.5 (not a dip): dips
// at y = 0.25 and 0.75 (z = -0.12), separated by the maximum at y = 0.5.
Mat dip_path(int n, double depth_scale = 1.0) {
  const double pi = 3.14159265358979323846;
  Mat x(2, n);
  for (int k = 0; k < n; ++k) {
    const double y = static_cast<double>(k) / (n - 1);
    x(0, k) = y;
    x(1, k) = depth_scale * 0.1 * std::cos(4 * pi * y) - 0.02 +
              0.003 * std::sin(60 * pi * y) * std::exp(-2000 * (y - 0.5) * (y - 0.5));
  }
  return x;
}

TEST(Shape, FindsTheProminentDipsAndTheirStretches) {
  const Mat demo = dip_path(401);
  const Eigen::RowVectorXd u = demo.row(0);
  const auto dips = m::find_dips(demo, 1, u, 0.02);
  ASSERT_EQ(dips.size(), 2u);
  EXPECT_NEAR(u[dips[0].index], 0.25, 1e-9);
  EXPECT_NEAR(u[dips[1].index], 0.75, 1e-9);
  EXPECT_NEAR(dips[0].depth, -0.12, 1e-9);
  EXPECT_EQ(dips[0].lo, -kInf);
  EXPECT_EQ(dips[1].hi, kInf);
  EXPECT_NEAR(dips[0].hi, 0.5, 0.02);  // the highest point between them (the wiggle moves it a little)
  EXPECT_EQ(dips[0].hi, dips[1].lo);
  // A bar higher than every wiggle leaves no dip at all.
  EXPECT_TRUE(m::find_dips(demo, 1, u, 0.25).empty());
  // A 5 mm bump at the bottom of the first dip splits its minimum in two: still one dip, the lower side.
  Mat bumpy = demo;
  for (int k = 0; k < bumpy.cols(); ++k) bumpy(1, k) += 0.005 * std::exp(-20000 * std::pow(u[k] - 0.25, 2));
  const auto split = m::find_dips(bumpy, 1, u, 0.02);
  ASSERT_EQ(split.size(), 2u);
  EXPECT_NEAR(u[split[0].index], 0.25, 0.03);
  EXPECT_NEAR(split[0].hi, dips[0].hi, 0.02);
}

TEST(Shape, DipErrorIsTheRunsLowestPointInTheStretchMinusTheDemos) {
  const Mat demo = dip_path(401);
  const auto dips = m::find_dips(demo, 1, demo.row(0), 0.02);
  ASSERT_EQ(dips.size(), 2u);
  const Mat shallow = dip_path(157, 0.8);  // depth -0.1: 2 cm too shallow, sampled elsewhere
  const Eigen::RowVectorXd u = shallow.row(0);
  for (const auto& d : dips) EXPECT_NEAR(m::dip_error(shallow, 1, u, d), 0.02, 1e-4);
  // From the middle on, only the second stretch has samples left; a run that never gets there gives NaN.
  EXPECT_TRUE(std::isnan(m::dip_error(shallow.leftCols(40), 1, u.head(40), dips[1])));
  EXPECT_NEAR(m::dip_error(shallow, 1, u, dips[1], 100), 0.02, 1e-4);
  expect_invalid([&] { m::dip_error(shallow, 2, u, dips[0]); }, "dip_error: row 2 is outside");
  expect_invalid([&] { m::dip_error(shallow, 1, u.head(3), dips[0]); }, "dip_error: progress has 3 entries");
  expect_invalid([&] { m::find_dips(demo, 1, demo.row(0), 0.0); }, "find_dips: prominence must be positive");
}

// A reference along +x at 0.1 m/s for 1 s, then back along -x (it falls behind its start after 1.98 s).
struct ExcursionCase {
  Vec t_ref;
  Mat ref;
  ExcursionCase() {
    const int n = 201;
    t_ref = Vec::LinSpaced(n, 0, 2);
    ref = Mat::Zero(3, n);
    for (int k = 0; k < n; ++k) ref(0, k) = t_ref[k] <= 1 ? 0.1 * t_ref[k] : 0.1 * (2 - t_ref[k]) - 0.0015;
  }
};

TEST(Excursion, APathThatFollowsTheReferenceHasNoneAndOneThatBacksOffHasItsDepth) {
  const ExcursionCase c;
  // Following the reference exactly: never behind its start along the heading (+x) within the window.
  EXPECT_NEAR(m::excursion_against_heading(c.t_ref, c.ref, 0, c.t_ref, c.ref, 0.02), 0.0, 1e-12);
  // Backed off to 3 cm behind the start from 0.1 s to 0.3 s, then following: 0.03.
  Mat x = c.ref;
  for (int k = 0; k < x.cols(); ++k)
    if (c.t_ref[k] >= 0.1 && c.t_ref[k] <= 0.3) x(0, k) = -0.03;
  EXPECT_NEAR(m::excursion_against_heading(c.t_ref, x, 0, c.t_ref, c.ref, 0.02), 0.03, 1e-12);
  // Sideways motion (y) is not against the heading.
  Mat side = c.ref;
  side.row(1).setConstant(0.05);
  side(1, 0) = 0;
  EXPECT_NEAR(m::excursion_against_heading(c.t_ref, side, 0, c.t_ref, c.ref, 0.02), 0.0, 1e-12);
}

TEST(Excursion, TheWindowEndsWhereTheReferenceFallsBehindItsStartAndStartsAtTheSwitch) {
  const ExcursionCase c;
  // A path that stops at the start for 1.5 s and then runs back 5 cm: the reference itself is behind its
  // start only after 1.98 s, so a run-back from 1.6 s counts; the same run-back from 2.5 s does not.
  const int n = 301;
  const Vec t = Vec::LinSpaced(n, 0, 3);
  Mat early = Mat::Zero(3, n), late = Mat::Zero(3, n);
  for (int k = 0; k < n; ++k) {
    early(0, k) = t[k] > 1.6 ? -0.05 : 0.0;
    late(0, k) = t[k] > 2.5 ? -0.05 : 0.0;
  }
  EXPECT_NEAR(m::excursion_against_heading(t, early, 0, c.t_ref, c.ref, 0.02), 0.05, 1e-12);
  EXPECT_NEAR(m::excursion_against_heading(t, late, 0, c.t_ref, c.ref, 0.02), 0.0, 1e-12);
  // Joined at k0 = 100 (t = 1 s, at the reference's far end x = 0.1): the heading there is back (-x), so
  // running on to +x is against it.
  Mat on = Mat::Zero(3, n);
  for (int k = 0; k < n; ++k) on(0, k) = t[k] <= 1 ? 0.1 * t[k] : 0.1 + 0.02 * (t[k] - 1);
  EXPECT_NEAR(m::excursion_against_heading(t, on, 100, c.t_ref, c.ref, 0.02), 0.02, 1e-9);
  // Bad input is named.
  EXPECT_THROW(m::excursion_against_heading(t, on, n, c.t_ref, c.ref, 0.02), std::invalid_argument);
  EXPECT_THROW(m::excursion_against_heading(t, on, 0, c.t_ref, c.ref, 0), std::invalid_argument);
  EXPECT_THROW(m::excursion_against_heading(c.t_ref, on, 0, c.t_ref, c.ref, 0.02), std::invalid_argument);
}

}  // namespace
