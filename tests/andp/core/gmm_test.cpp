// The GMM of the GMM-based baselines: EM recovers a known mixture, the BIC elbow picks its number of
// components, the elbow rule on hand-made curves, determinism for a seed.
#include "andp/core/gmm.hpp"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

namespace andp {
namespace {

// Three well-separated 2-D clusters of 300 samples: means (0, 0), (10, 0), (0, 10), isotropic sigma 1.
Mat three_clusters() {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double centres[3][2] = {{0, 0}, {10, 0}, {0, 10}};
  Mat z(2, 900);
  for (int c = 0; c < 3; ++c)
    for (int t = 0; t < 300; ++t) z.col(c * 300 + t) << centres[c][0] + n01(rng), centres[c][1] + n01(rng);
  return z;
}

TEST(Gmm, EmRecoversAKnownMixture) {
  std::mt19937_64 rng(1);
  const GmmFit f = fit_gmm(three_clusters(), 3, EmOptions{}, rng);
  ASSERT_EQ(f.gmm.num_components(), 3);
  EXPECT_NEAR(f.gmm.priors.sum(), 1.0, 1e-12);
  const double centres[3][2] = {{0, 0}, {10, 0}, {0, 10}};
  for (const auto& c : centres) {
    double nearest = 1e300;
    int k_near = 0;
    for (int k = 0; k < 3; ++k) {
      const double dist = (f.gmm.means.col(k) - (Vec(2) << c[0], c[1]).finished()).norm();
      if (dist < nearest) nearest = dist, k_near = k;
    }
    EXPECT_LT(nearest, 0.2);  // 300 samples of sigma 1: the mean's standard error is 0.06
    EXPECT_NEAR(f.gmm.priors[k_near], 1.0 / 3, 0.02);
    EXPECT_NEAR(f.gmm.covs[k_near](0, 0), 1.0, 0.25);
  }
  EXPECT_TRUE(std::isfinite(f.mean_log_likelihood));
}

TEST(Gmm, BicSelectionFindsTheThreeClusters) {
  std::mt19937_64 rng(2);
  const GmmSelection s = select_gmm(three_clusters(), 8, 3, EmOptions{}, rng);
  EXPECT_EQ(s.components, 3);
  ASSERT_EQ(s.bic.size(), 8u);
  EXPECT_EQ(s.best.gmm.num_components(), 3);
  // The BIC falls steeply to K = 3 and barely after it.
  EXPECT_LT(s.bic[2], s.bic[1] - 500);
  EXPECT_GT(s.bic[3], s.bic[2] - 50);
}

TEST(Gmm, ElbowRuleOnHandMadeCurves) {
  // A knee at K = 4: the chord rule finds K = 4, the second difference peaks one past it (K = 5, where the
  // slope has changed), and the larger is taken, as in the LPV-DS code.
  EXPECT_EQ(bic_elbow({1000, 700, 400, 100, 95, 90, 85, 80}), 5);
  // Chord K = 2; second-difference peaks at K = 3 (790) and K = 6 (75): the largest peak, K = 3.
  EXPECT_EQ(bic_elbow({1000, 200, 190, 180, 100, 95, 94, 93}), 3);
  EXPECT_EQ(bic_elbow({5}), 1);
}

TEST(Gmm, FitsAreDeterministicForASeed) {
  std::mt19937_64 a(9), b(9);
  const GmmFit fa = fit_gmm(three_clusters(), 4, EmOptions{}, a);
  const GmmFit fb = fit_gmm(three_clusters(), 4, EmOptions{}, b);
  EXPECT_EQ(fa.gmm.means, fb.gmm.means);
  EXPECT_EQ(fa.mean_log_likelihood, fb.mean_log_likelihood);
}

TEST(Gmm, TooFewDistinctSamplesIsAClearError) {
  const Mat z = Mat::Ones(2, 50);
  std::mt19937_64 rng(1);
  EmOptions o;
  o.context = "test fit";
  try {
    fit_gmm(z, 2, o, rng);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("test fit: the data have fewer distinct samples"),
              std::string::npos);
  }
  // The selection stops where the data run out instead of failing.
  Mat two(2, 40);
  two.leftCols(20).setZero();
  two.rightCols(20).setOnes();
  std::mt19937_64 rng2(1);
  const GmmSelection s = select_gmm(two, 5, 2, o, rng2);
  EXPECT_EQ(s.bic.size(), 2u);
}

}  // namespace
}  // namespace andp
