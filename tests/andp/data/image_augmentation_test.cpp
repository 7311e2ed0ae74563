#include "andp/data/image_augmentation.hpp"

#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

namespace andp {
namespace {

cv::Mat pattern() {
  cv::Mat img(32, 32, CV_64FC1);
  for (int r = 0; r < 32; ++r)
    for (int c = 0; c < 32; ++c) img.at<double>(r, c) = std::sin(0.3 * r) * std::cos(0.2 * c) + 0.01 * r * c;
  return img;
}

TEST(ImageAugmentation, NoShiftNoRotationIsTheIdentity) {
  ImageAugmentationConfig cfg;
  cfg.max_shift = 0;
  cfg.max_rotation_deg = 0;
  std::mt19937_64 rng(1);
  const cv::Mat src = pattern();
  cv::Mat dst;
  random_rigid_warp(src, cfg, rng, dst);
  EXPECT_LT(cv::norm(dst, src, cv::NORM_INF), 1e-12);
}

TEST(ImageAugmentation, WarpIsARigidMoveWithinTheConfiguredRange) {
  // With rotation off, each copy is a translation: some integer-free shift (dx, dy) with |d| <= max_shift
  // reproduces the interior of the warped image from the source by bilinear interpolation; the interior
  // mean stays close and copies differ from each other and from the source.
  ImageAugmentationConfig cfg;
  cfg.max_shift = 3;
  cfg.max_rotation_deg = 0;
  std::mt19937_64 rng(5);
  const cv::Mat src = pattern();
  cv::Mat a, b;
  random_rigid_warp(src, cfg, rng, a);
  random_rigid_warp(src, cfg, rng, b);
  EXPECT_GT(cv::norm(a, src, cv::NORM_INF), 1e-3);
  EXPECT_GT(cv::norm(a, b, cv::NORM_INF), 1e-3);
  // Recover the shift by brute force over a 0.05 px grid and check the residual on the interior.
  double best = 1e9;
  for (double dx = -3; dx <= 3.0001; dx += 0.05)
    for (double dy = -3; dy <= 3.0001; dy += 0.05) {
      double err = 0;
      for (int r = 8; r < 24; ++r)
        for (int c = 8; c < 24; ++c) {
          const double x = c - dx, y = r - dy;
          const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
          const double fx = x - x0, fy = y - y0;
          const double v = (1 - fy) * ((1 - fx) * src.at<double>(y0, x0) + fx * src.at<double>(y0, x0 + 1)) +
                           fy * ((1 - fx) * src.at<double>(y0 + 1, x0) + fx * src.at<double>(y0 + 1, x0 + 1));
          err = std::max(err, std::abs(v - a.at<double>(r, c)));
        }
      best = std::min(best, err);
    }
  EXPECT_LT(best, 0.05);  // a translation inside [-3, 3]^2 explains the copy (grid step 0.05 px)
}

TEST(ImageAugmentation, SameSeedSameCopiesAndBadInputIsRejected) {
  ImageAugmentationConfig cfg;
  const cv::Mat src = pattern();
  cv::Mat a, b;
  std::mt19937_64 r1(9), r2(9);
  random_rigid_warp(src, cfg, r1, a);
  random_rigid_warp(src, cfg, r2, b);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  cv::Mat grey8(16, 16, CV_8UC1, cv::Scalar(7)), out;
  random_rigid_warp(grey8, cfg, r1, out);
  EXPECT_EQ(out.type(), CV_8UC1);
  EXPECT_EQ(out.at<unsigned char>(8, 8), 7);  // a constant picture stays constant (replicated border)
  cfg.copies = -1;
  EXPECT_THROW(validate(cfg), std::invalid_argument);
  cfg.copies = 1;
  cfg.max_shift = -1;
  EXPECT_THROW(random_rigid_warp(src, cfg, r1, out), std::invalid_argument);
  cfg.max_shift = 1;
  EXPECT_THROW(random_rigid_warp(cv::Mat(), cfg, r1, out), std::invalid_argument);
  EXPECT_THROW(random_rigid_warp(cv::Mat(4, 4, CV_32FC1), cfg, r1, out), std::invalid_argument);
}

}  // namespace
}  // namespace andp
