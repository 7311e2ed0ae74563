#include "andp/plot/figures.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "andp/eval/rollout.hpp"
#include "scratch_dir.hpp"

namespace {

namespace fs = std::filesystem;
using andp::Mat;
using andp::Vec;
using namespace andp::plot;

// xdot_c = -A (x_c - x*) with a state of controlled_dim + nc entries.
class LinearField : public andp::VelocityField {
 public:
  LinearField(Mat a, Vec target, int nc = 0) : a_(std::move(a)), target_(std::move(target)), nc_(nc) {}
  int state_dim() const override { return static_cast<int>(target_.size()) + nc_; }
  int controlled_dim() const override { return static_cast<int>(target_.size()); }
  void evaluate(const andp::ConstVecRef& x, andp::VecRef xdot_c) override {
    xdot_c.noalias() = -a_ * (x.head(target_.size()) - target_);
  }
  Vec attractor() const override { return target_; }

 private:
  Mat a_;
  Vec target_;
  int nc_;
};

// A uniform flow along +x: no attractor.
class ConstantField : public andp::VelocityField {
 public:
  int state_dim() const override { return 2; }
  int controlled_dim() const override { return 2; }
  void evaluate(const andp::ConstVecRef&, andp::VecRef xdot_c) override { xdot_c << 1.0, 0.0; }
};

LinearField stable_field() {
  Mat a(2, 2);
  a << 1.0, -1.2, 1.2, 1.0;  // a stable spiral into the origin
  return LinearField(a, Vec::Zero(2));
}

// Two hand-made demonstrations: curved paths ending at the origin.
std::vector<Mat> fake_demos() {
  std::vector<Mat> demos;
  for (int k = 0; k < 2; ++k) {
    Mat m(2, 200);
    for (int c = 0; c < 200; ++c) {
      const double s = 1.0 - c / 199.0;  // 1 -> 0
      const double angle = (k == 0 ? 2.6 : -0.9) + 1.4 * (1.0 - s);
      const double radius = (k == 0 ? 3.0 : 2.4) * s;
      m(0, c) = radius * std::cos(angle);
      m(1, c) = radius * std::sin(angle) + 0.3 * std::sin(3.0 * s) * s;
    }
    demos.push_back(m);
  }
  return demos;
}

bool near_colour(const cv::Vec3b& p, const cv::Scalar& c, int tol) {
  for (int i = 0; i < 3; ++i)
    if (std::abs(p[i] - static_cast<int>(c[i])) > tol) return false;
  return true;
}

// Is there a pixel of colour c within `radius` px of p?
bool colour_near(const cv::Mat& img, cv::Point2d p, const cv::Scalar& c, int radius, int tol = 30) {
  const int x0 = static_cast<int>(std::lround(p.x)), y0 = static_cast<int>(std::lround(p.y));
  for (int y = y0 - radius; y <= y0 + radius; ++y)
    for (int x = x0 - radius; x <= x0 + radius; ++x)
      if (x >= 0 && y >= 0 && x < img.cols && y < img.rows && near_colour(img.at<cv::Vec3b>(y, x), c, tol))
        return true;
  return false;
}

// Streamline pixels: grey (all channels about equal), clearly darker than the grid, lighter than text.
bool is_stream_grey(const cv::Vec3b& p) {
  return std::abs(p[0] - p[1]) < 6 && std::abs(p[1] - p[2]) < 6 && p[0] >= 150 && p[0] <= 222;
}

// The lower-left quadrant of a plot area: away from the legend (top right) and, in these tests, the attractor
// star, whose anti-aliased edges are grey too.
cv::Rect lower_left(const cv::Rect& a) {
  return cv::Rect(a.x, a.y + a.height / 2, a.width / 2, a.height / 2);
}

int count_stream_pixels(const cv::Mat& img, const cv::Rect& area, int row = -1) {
  int n = 0;
  const cv::Rect inner(area.x + 2, area.y + 2, area.width - 4, area.height - 4);
  for (int y = inner.y; y < inner.br().y; ++y) {
    if (row >= 0 && y != row) continue;
    for (int x = inner.x; x < inner.br().x; ++x) n += is_stream_grey(img.at<cv::Vec3b>(y, x));
  }
  return n;
}

TEST(PlotField, DrawsDemosRolloutsAttractorAtTheirPixels) {
  auto field = stable_field();
  const auto demos = fake_demos();
  andp::RolloutConfig rc;
  rc.max_steps = 800;
  std::vector<Mat> rollouts;
  for (const Mat& d : demos) rollouts.push_back(andp::rollout(field, d.col(0), rc).x);
  FieldPlotConfig cfg;
  cfg.grid = 0;  // nothing else drawn under the demos
  const cv::Mat img = plot_field(field, demos, {}, cfg);
  ASSERT_EQ(img.rows, cfg.height);
  ASSERT_EQ(img.cols, cfg.width);
  ASSERT_EQ(img.type(), CV_8UC3);
  const Axes axes = field_plot_axes(field, demos, {}, cfg);
  for (const Mat& d : demos)
    for (int c : {40, 80, 120}) {
      const cv::Point2d p = axes.to_pixel(d(0, c), d(1, c));
      EXPECT_TRUE(colour_near(img, p, kDemoColour, 1)) << "demo sample " << c << " at " << p;
    }
  // Far from every demo (bottom-left corner of the plot area) there is no demo colour.
  EXPECT_FALSE(colour_near(img, cv::Point2d(axes.area().x + 15, axes.area().br().y - 15), kDemoColour, 8));
  const cv::Point2d star = axes.to_pixel(0.0, 0.0);
  EXPECT_TRUE(near_colour(img.at<cv::Vec3b>(static_cast<int>(star.y), static_cast<int>(star.x)),
                          kAttractorColour, 10));

  // With rollouts: their colour along them, and the demo starts marked.
  const cv::Mat both = plot_field(field, demos, rollouts, cfg);
  const Axes axes2 = field_plot_axes(field, demos, rollouts, cfg);
  const Mat& r = rollouts[1];
  const cv::Point2d p = axes2.to_pixel(r(0, 60), r(1, 60));
  EXPECT_TRUE(colour_near(both, p, kRolloutColour, 1));
  // A start marker is an open circle: white centre, ring of the demo colour 5 px out.
  const cv::Point2d s = axes2.to_pixel(demos[0](0, 0), demos[0](1, 0));
  EXPECT_TRUE(
      near_colour(both.at<cv::Vec3b>(static_cast<int>(std::lround(s.y)), static_cast<int>(std::lround(s.x))),
                  cv::Scalar(255, 255, 255), 40));
  EXPECT_TRUE(colour_near(both, s + cv::Point2d(5, 0), kDemoColour, 1));
}

TEST(PlotField, FieldTowardTheOriginProducesStreamlines) {
  auto field = stable_field();
  FieldPlotConfig cfg;
  cfg.grid = 15;
  const cv::Mat with = plot_field(field, fake_demos(), {}, cfg);
  cfg.grid = 0;
  const cv::Mat without = plot_field(field, fake_demos(), {}, cfg);
  const Axes axes = field_plot_axes(field, fake_demos(), {}, cfg);
  const cv::Rect quadrant = lower_left(axes.area());
  const int n_with = count_stream_pixels(with, quadrant), n_without = count_stream_pixels(without, quadrant);
  EXPECT_GT(n_with, 7 * 7 * 8);  // every seed draws a visible stroke
  EXPECT_LT(n_without, 20);      // and nothing else is that grey
}

TEST(PlotField, StreamlinesFollowTheField) {
  // A uniform flow along +x gives horizontal strokes through the seed rows and nothing halfway between them.
  ConstantField field;
  Mat box(2, 2);
  box << -1.0, 1.0, -1.0, 1.0;
  FieldPlotConfig cfg;
  cfg.grid = 10;
  cfg.equal_aspect = false;
  const cv::Mat img = plot_field(field, {box}, {}, cfg);
  const Axes axes = field_plot_axes(field, {box}, {}, cfg);
  const double cell = (axes.y_hi() - axes.y_lo()) / cfg.grid;
  int on_rows = 0, off_rows = 0;
  for (int j = 2; j < 8; ++j) {
    const int seed_row = static_cast<int>(std::lround(axes.to_pixel(0, axes.y_lo() + (j + 0.5) * cell).y));
    const int between = static_cast<int>(std::lround(axes.to_pixel(0, axes.y_lo() + (j + 1.0) * cell).y));
    on_rows += count_stream_pixels(img, axes.area(), seed_row);
    off_rows += count_stream_pixels(img, axes.area(), between);
  }
  EXPECT_GT(on_rows, 6 * 10 * 15);
  EXPECT_EQ(off_rows, 0);
}

TEST(PlotField, BadInputThrowsNamingIt) {
  LinearField field(Mat::Identity(2, 2), Vec::Zero(2), 1);  // state [x_c(2), x_nc(1)]
  FieldPlotConfig cfg;
  const auto throws = [&](const std::vector<Mat>& demos, const FieldPlotConfig& c, const std::string& what,
                          const Vec* slice = nullptr) {
    EXPECT_THAT([&] { plot_field(field, demos, {}, c, slice); },
                testing::ThrowsMessage<std::invalid_argument>(testing::HasSubstr(what)))
        << what;
  };
  throws({Mat::Zero(2, 10)}, cfg, "demos[0] has 2 rows");
  Mat nan_demo = Mat::Zero(3, 10);
  nan_demo(1, 4) = std::nan("");
  throws({Mat::Zero(3, 5), nan_demo}, cfg, "demos[1] column 4");
  auto c = cfg;
  c.dim_y = 2;  // not controlled
  throws({}, c, "dim_y");
  c = cfg;
  c.dim_x = 1;
  throws({}, c, "dim_x == dim_y");
  c = cfg;
  c.width = 10;
  throws({}, c, "width");
  const Vec slice = Vec::Zero(2);
  throws({}, cfg, "slice_state has 2", &slice);
}

TEST(PlotField, SliceStateReachesTheField) {
  // xdot_c = (x_nc, 0): the flow exists only where the slice's x_nc is non-zero.
  class ContextField : public andp::VelocityField {
   public:
    int state_dim() const override { return 3; }
    int controlled_dim() const override { return 2; }
    void evaluate(const andp::ConstVecRef& x, andp::VecRef v) override { v << x(2), 0.0; }
  } field;
  Mat box(3, 2);
  box << -1, 1, -1, 1, 0, 0;
  FieldPlotConfig cfg;
  cfg.grid = 10;
  const Axes axes = field_plot_axes(field, {box}, {}, cfg);
  const cv::Rect quadrant = lower_left(axes.area());
  EXPECT_LT(count_stream_pixels(plot_field(field, {box}, {}, cfg), quadrant), 20);  // null slice: zeros
  Vec slice(3);
  slice << 0.0, 0.0, 1.0;
  EXPECT_GT(count_stream_pixels(plot_field(field, {box}, {}, cfg, &slice), quadrant), 5 * 5 * 8);
}

TEST(PlotTimeSeries, OnePanelPerDimensionSharedTime) {
  Series flat;
  flat.t = Vec::LinSpaced(100, 0.0, 2.0);
  flat.x = Mat::Ones(3, 100);
  flat.colour = kRolloutColour;
  TimeSeriesPlotConfig cfg;
  const cv::Mat img = plot_time_series({flat}, cfg);
  ASSERT_EQ(img.rows, cfg.height);
  ASSERT_EQ(img.cols, cfg.width);
  // A flat series is one horizontal stroke per panel: three separate bands of rows hold its colour.
  std::vector<int> rows;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      if (near_colour(img.at<cv::Vec3b>(y, x), kRolloutColour, 40)) {
        rows.push_back(y);
        break;
      }
  int bands = rows.empty() ? 0 : 1;
  for (size_t i = 1; i < rows.size(); ++i) bands += rows[i] - rows[i - 1] > 5;
  EXPECT_EQ(bands, 3);
}

TEST(PlotTimeSeries, DashedDrawsFewerPixelsThanSolid) {
  Series s;
  s.t = Vec::LinSpaced(300, 0.0, 3.0);
  s.x.resize(2, 300);
  s.x.row(0) = s.t.array().sin().transpose();
  s.x.row(1) = s.t.array().cos().transpose();
  s.colour = kDemoColour;
  const auto count = [](const cv::Mat& img) {
    int n = 0;
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) n += near_colour(img.at<cv::Vec3b>(y, x), kDemoColour, 30);
    return n;
  };
  TimeSeriesPlotConfig cfg;
  const int solid = count(plot_time_series({s}, cfg));
  s.dashed = true;
  const int dashed = count(plot_time_series({s}, cfg));
  EXPECT_GT(solid, 1000);
  EXPECT_GT(dashed, solid / 3);
  EXPECT_LT(dashed, solid * 4 / 5);
}

TEST(PlotTimeSeries, BadInputThrowsNamingTheSeries) {
  Series a;
  a.t = Vec::LinSpaced(10, 0.0, 1.0);
  a.x = Mat::Zero(3, 10);
  a.label = "demo";
  Series b = a;
  b.label = "rollout";
  b.x = Mat::Zero(2, 10);
  TimeSeriesPlotConfig cfg;
  EXPECT_THAT(
      [&] {
        plot_time_series({a, b}, cfg);
      },
      testing::ThrowsMessage<std::invalid_argument>(testing::HasSubstr("series[1] 'rollout' has 2 rows")));
  b = a;
  b.t = Vec::LinSpaced(9, 0.0, 1.0);
  EXPECT_THAT(
      [&] {
        plot_time_series({a, b}, cfg);
      },
      testing::ThrowsMessage<std::invalid_argument>(testing::HasSubstr("t has 9 entries")));
  b = a;
  b.x(2, 3) = INFINITY;
  EXPECT_THAT(
      [&] {
        plot_time_series({a, b}, cfg);
      },
      testing::ThrowsMessage<std::invalid_argument>(testing::HasSubstr("column 3")));
  cfg.dim_names = {"x", "y"};
  EXPECT_THAT([&] { plot_time_series({a}, cfg); },
              testing::ThrowsMessage<std::invalid_argument>(testing::HasSubstr("dim_names has 2")));
  EXPECT_THROW(plot_time_series({}, TimeSeriesPlotConfig{}), std::invalid_argument);
}

// The real figure: a stable linear field, two demos, rollouts from their starts, and a time-series figure.
// Written to $TMPDIR/andp_plot_example/ to be looked at.
TEST(PlotExample, WritesFieldAndTimeSeriesFigures) {
  auto field = stable_field();
  const auto demos = fake_demos();
  andp::RolloutConfig rc;
  rc.max_steps = 600;
  rc.integrator = andp::Integrator::kRk4;
  std::vector<Mat> rollouts;
  for (const Mat& d : demos) rollouts.push_back(andp::rollout(field, d.col(0), rc).x);
  FieldPlotConfig cfg;
  cfg.title = "Linear stable field: demonstrations and rollouts";
  cfg.x_label = "x [m]";
  cfg.y_label = "y [m]";
  const andp::test::ScratchDir scratch("andp_plot_example");
  const fs::path dir = scratch.path();
  const std::string field_png = (dir / "field.png").string();
  save_png(field_png, plot_field(field, demos, rollouts, cfg));

  Series demo{Vec::LinSpaced(200, 0.0, 6.0), demos[0], "demonstration", kDemoColour, true};
  const auto r = andp::rollout(field, demos[0].col(0), rc);
  Series roll{r.t, r.x, "rollout (RK4)", kRolloutColour, false};
  TimeSeriesPlotConfig tcfg;
  tcfg.dim_names = {"x [m]", "y [m]"};
  tcfg.title = "Rollout against a demonstration";
  const std::string ts_png = (dir / "time_series.png").string();
  save_png(ts_png, plot_time_series({demo, roll}, tcfg));
  EXPECT_EQ(cv::imread(field_png).size(), cv::Size(900, 800));
  EXPECT_EQ(cv::imread(ts_png).size(), cv::Size(1200, 800));
}

}  // namespace
