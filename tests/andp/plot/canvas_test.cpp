#include "andp/plot/canvas.hpp"

#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "scratch_dir.hpp"

namespace {

namespace fs = std::filesystem;
using namespace andp::plot;

TEST(NiceTicks, OneTwoFiveStepsCoverTheRange) {
  const std::vector<std::pair<double, double>> ranges = {
      {0.0, 1.0}, {-3.7, 12.2}, {0.001, 0.0047}, {-1e5, 3e5}, {2.5, 2.6}, {-0.3, -0.1}, {17.0, 1234.0}};
  for (auto [lo, hi] : ranges)
    for (int max_ticks : {4, 6, 9}) {
      const auto ticks = nice_ticks(lo, hi, max_ticks);
      const double step = nice_step(lo, hi, max_ticks);
      const double mantissa = step / std::pow(10.0, std::floor(std::log10(step) + 1e-12));
      EXPECT_TRUE(std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 ||
                  std::abs(mantissa - 5) < 1e-9)
          << step;
      ASSERT_GE(ticks.size(), 2u) << lo << " " << hi;
      EXPECT_LE(static_cast<int>(ticks.size()), max_ticks);
      EXPECT_GE(ticks.front(), lo - 1e-9 * step);
      EXPECT_LE(ticks.back(), hi + 1e-9 * step);
      EXPECT_LT(ticks.front() - lo, step * (1 + 1e-9));  // no gap of a whole step at either end
      EXPECT_LT(hi - ticks.back(), step * (1 + 1e-9));
      for (size_t i = 0; i < ticks.size(); ++i) {
        EXPECT_NEAR(ticks[i] / step, std::round(ticks[i] / step), 1e-9);  // multiples of the step
        if (i > 0) {
          EXPECT_NEAR(ticks[i] - ticks[i - 1], step, 1e-9 * step);
        }
      }
    }
  EXPECT_THAT(nice_ticks(0.0, 1.0, 6), testing::Pointwise(testing::DoubleNear(1e-12),
                                                          std::vector<double>{0, 0.2, 0.4, 0.6, 0.8, 1.0}));
  EXPECT_THAT(nice_ticks(-3.7, 12.2, 7), testing::ElementsAre(0.0, 5.0, 10.0));
  EXPECT_THROW(nice_ticks(1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(nice_ticks(0.0, INFINITY), std::invalid_argument);
}

TEST(NiceTicks, LabelsHaveJustEnoughDecimals) {
  EXPECT_EQ(format_tick(0.4, 0.2), "0.4");
  EXPECT_EQ(format_tick(-1e-17, 0.5), "0.0");  // same decimals as its neighbours, and no "-0.0"
  EXPECT_EQ(format_tick(-1e-17, 2.0), "0");
  EXPECT_EQ(format_tick(1500.0, 500.0), "1500");
  EXPECT_EQ(format_tick(0.0025, 0.0005), "0.0025");
  EXPECT_EQ(format_tick(-2.0, 1.0), "-2");
}

TEST(Axes, MapsDataCornersToTheArea) {
  const Axes axes(cv::Rect(100, 50, 400, 200), -1.0, 3.0, 10.0, 20.0);
  EXPECT_NEAR(axes.to_pixel(-1.0, 10.0).x, 100.0, 1e-12);
  EXPECT_NEAR(axes.to_pixel(-1.0, 10.0).y, 250.0, 1e-12);  // y grows upwards
  EXPECT_NEAR(axes.to_pixel(3.0, 20.0).x, 500.0, 1e-12);
  EXPECT_NEAR(axes.to_pixel(3.0, 20.0).y, 50.0, 1e-12);
  EXPECT_NEAR(axes.to_pixel(1.0, 15.0).x, 300.0, 1e-12);
  EXPECT_THROW(Axes(cv::Rect(0, 0, 100, 100), 1.0, 0.0, 0.0, 1.0), std::invalid_argument);
}

TEST(SavePng, WritesADecodablePngAndBadPathThrows) {
  const andp::test::ScratchDir scratch("andp_plot");
  const fs::path dir = scratch.path();
  cv::Mat img(120, 200, CV_8UC3, cv::Scalar(10, 200, 30));
  cv::circle(img, {100, 60}, 30, cv::Scalar(0, 0, 255), cv::FILLED);
  const std::string path = (dir / "sub" / "img.png").string();
  save_png(path, img);
  const cv::Mat back = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(cv::norm(back, img, cv::NORM_INF), 0.0);  // PNG is lossless
  int files = 0;
  for (auto& e : fs::recursive_directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);  // no temporary left behind

  // A path under a regular file can never be created.
  const std::string bad = path + "/nested.png";
  EXPECT_THAT([&] { save_png(bad, img); },
              testing::ThrowsMessage<std::runtime_error>(testing::HasSubstr(bad)));
  EXPECT_THROW(save_png((dir / "e.png").string(), cv::Mat()), std::invalid_argument);
  EXPECT_THROW(save_png((dir / "f.png").string(), cv::Mat(10, 10, CV_64FC1, 0.5)), std::invalid_argument);
}

}  // namespace
