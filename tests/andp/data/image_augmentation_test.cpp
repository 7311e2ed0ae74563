#include "andp/data/image_augmentation.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

namespace andp {
namespace {

// A smooth 8-bit pattern, 32 x 32, values in [40, 247].
GreyPicture pattern() {
  GreyPicture img;
  img.height = img.width = 32;
  img.data.resize(32 * 32);
  for (int r = 0; r < 32; ++r)
    for (int c = 0; c < 32; ++c)
      img.data[r * 32 + c] = static_cast<std::uint8_t>(
          std::lround(100 + 60 * std::sin(0.3 * r) * std::cos(0.2 * c) + 0.09 * r * c));
  return img;
}

int max_abs_diff(const GreyPicture& a, const GreyPicture& b) {
  int d = 0;
  for (size_t k = 0; k < a.data.size(); ++k) d = std::max(d, std::abs(int(a.data[k]) - int(b.data[k])));
  return d;
}

TEST(ImageAugmentation, NoShiftNoRotationIsTheIdentity) {
  ImageAugmentationConfig cfg;
  cfg.max_shift = 0;
  cfg.max_rotation_deg = 0;
  std::mt19937_64 rng(1);
  const GreyPicture src = pattern();
  GreyPicture dst;
  random_rigid_warp(src.view(), cfg, rng, dst);
  ASSERT_EQ(dst.height, 32);
  ASSERT_EQ(dst.width, 32);
  EXPECT_EQ(max_abs_diff(dst, src), 0);
}

TEST(ImageAugmentation, WarpIsARigidMoveWithinTheConfiguredRange) {
  // With rotation off, each copy is a translation: some integer-free shift (dx, dy) with |d| <= max_shift
  // reproduces the interior of the warped image from the source by bilinear interpolation, and copies
  // differ from each other and from the source.
  ImageAugmentationConfig cfg;
  cfg.max_shift = 3;
  cfg.max_rotation_deg = 0;
  std::mt19937_64 rng(5);
  const GreyPicture src = pattern();
  GreyPicture a, b;
  random_rigid_warp(src.view(), cfg, rng, a);
  random_rigid_warp(src.view(), cfg, rng, b);
  EXPECT_GT(max_abs_diff(a, src), 2);
  EXPECT_GT(max_abs_diff(a, b), 2);
  auto at = [&](int r, int c) { return static_cast<double>(src.data[r * 32 + c]); };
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
          const double v = (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x0 + 1)) +
                           fy * ((1 - fx) * at(y0 + 1, x0) + fx * at(y0 + 1, x0 + 1));
          err = std::max(err, std::abs(v - a.data[r * 32 + c]));
        }
      best = std::min(best, err);
    }
  // A translation inside [-3, 3]^2 explains the copy to within the 8-bit rounding and the grid step.
  EXPECT_LT(best, 1.5);
}

TEST(ImageAugmentation, SameSeedSameCopiesAndBadInputIsRejected) {
  ImageAugmentationConfig cfg;
  const GreyPicture src = pattern();
  GreyPicture a, b, out;
  std::mt19937_64 r1(9), r2(9);
  random_rigid_warp(src.view(), cfg, r1, a);
  random_rigid_warp(src.view(), cfg, r2, b);
  EXPECT_EQ(a.data, b.data);
  GreyPicture constant{16, 16, std::vector<std::uint8_t>(256, 7)};
  random_rigid_warp(constant.view(), cfg, r1, out);
  EXPECT_EQ(out.data[8 * 16 + 8], 7);  // a constant picture stays constant (replicated border)
  cfg.copies = -1;
  EXPECT_THROW(validate(cfg), std::invalid_argument);
  cfg.copies = 1;
  cfg.max_shift = -1;
  EXPECT_THROW(random_rigid_warp(src.view(), cfg, r1, out), std::invalid_argument);
  cfg.max_shift = 1;
  EXPECT_THROW(random_rigid_warp(GreyImage{}, cfg, r1, out), std::invalid_argument);
  EXPECT_THROW(random_rigid_warp(GreyImage{src.data.data(), 32, 32, 16}, cfg, r1, out),
               std::invalid_argument);
}

}  // namespace
}  // namespace andp
