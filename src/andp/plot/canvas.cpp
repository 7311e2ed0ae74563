#include "andp/plot/canvas.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/run_info.hpp"

namespace andp::plot {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTickFontScale = 0.5;
constexpr double kLabelFontScale = 0.6;
constexpr double kTitleFontScale = 0.75;
constexpr double kLegendFontScale = 0.5;
constexpr int kShift = 4;  // sub-pixel bits for cv drawing: coordinates are multiplied by 16
constexpr double kSubPixel = 1 << kShift;
const cv::Scalar kFrameColour{90, 90, 90};

cv::Point fixed_point(cv::Point2d p) {
  return {static_cast<int>(std::lround(p.x * kSubPixel)), static_cast<int>(std::lround(p.y * kSubPixel))};
}

cv::Size text_size(const std::string& text, double scale, int thickness, int* baseline = nullptr) {
  int base = 0;
  cv::Size s = cv::getTextSize(text, kFont, scale, thickness, &base);
  if (baseline) *baseline = base;
  return s;
}

// `anchor` is where the text's box is aligned: h_align -1 left, 0 centre, 1 right; v_align likewise for
// top, middle, bottom (of the cap height, ignoring descenders so that rows of labels line up).
void put_text(cv::Mat& canvas, const std::string& text, cv::Point2d anchor, double scale, int thickness,
              const cv::Scalar& colour, int h_align, int v_align) {
  const cv::Size s = text_size(text, scale, thickness);
  double x = anchor.x - (h_align + 1) * 0.5 * s.width;
  double y = anchor.y + (1 - v_align) * 0.5 * s.height;  // putText's origin is the baseline
  cv::putText(canvas, text, cv::Point(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y))),
              kFont, scale, colour, thickness, cv::LINE_AA);
}

// Text rotated 90 degrees counter-clockwise, centred on `centre`; drawn by darkening, which on a light
// background is the same as painting it.
void put_text_vertical(cv::Mat& canvas, const std::string& text, cv::Point2d centre, double scale,
                       int thickness, const cv::Scalar& colour) {
  int base = 0;
  const cv::Size s = text_size(text, scale, thickness, &base);
  cv::Mat patch(s.height + base + 4, s.width + 4, canvas.type(), kWhite);
  cv::putText(patch, text, cv::Point(2, s.height + 2), kFont, scale, colour, thickness, cv::LINE_AA);
  cv::Mat rotated;
  cv::rotate(patch, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  cv::Rect dst(static_cast<int>(std::lround(centre.x - rotated.cols / 2.0)),
               static_cast<int>(std::lround(centre.y - rotated.rows / 2.0)), rotated.cols, rotated.rows);
  const cv::Rect clipped = dst & cv::Rect(0, 0, canvas.cols, canvas.rows);
  if (clipped.empty()) return;
  cv::Mat src = rotated(cv::Rect(clipped.x - dst.x, clipped.y - dst.y, clipped.width, clipped.height));
  cv::Mat target = canvas(clipped);
  cv::min(target, src, target);
}

// The points of a polyline, in pixels relative to the ROI, split into dashes of `on` px every `on + off` px.
std::vector<std::vector<cv::Point>> dash_pattern(const std::vector<cv::Point2d>& px, double on, double off) {
  std::vector<std::vector<cv::Point>> dashes;
  std::vector<cv::Point> current;
  double phase = 0.0;  // distance travelled within the current on/off period
  bool drawing = true;
  current.push_back(fixed_point(px.front()));
  for (size_t i = 1; i < px.size(); ++i) {
    cv::Point2d a = px[i - 1];
    const cv::Point2d b = px[i];
    double remaining = std::hypot(b.x - a.x, b.y - a.y);
    while (remaining > 0.0) {
      const double limit = drawing ? on : off;
      const double step = std::min(remaining, limit - phase);
      const cv::Point2d dir = (b - a) * (1.0 / remaining);
      a += dir * step;
      remaining -= step;
      phase += step;
      if (drawing) current.push_back(fixed_point(a));
      if (phase >= limit - 1e-9) {
        phase = 0.0;
        drawing = !drawing;
        if (!drawing) {
          if (current.size() >= 2) dashes.push_back(current);
          current.clear();
        } else {
          current.push_back(fixed_point(a));
        }
      }
    }
  }
  if (drawing && current.size() >= 2) dashes.push_back(current);
  return dashes;
}

void draw_swatch_line(cv::Mat& canvas, cv::Point2d a, cv::Point2d b, const cv::Scalar& colour, int thickness,
                      bool dashed) {
  if (!dashed) {
    cv::line(canvas, fixed_point(a), fixed_point(b), colour, thickness, cv::LINE_AA, kShift);
    return;
  }
  for (const auto& d : dash_pattern({a, b}, 8.0, 5.0))
    cv::polylines(canvas, d, false, colour, thickness, cv::LINE_AA, kShift);
}

void draw_marker_px(cv::Mat& canvas, cv::Point2d p, Marker kind, const cv::Scalar& colour, int size) {
  switch (kind) {
    case Marker::kLine:
      draw_swatch_line(canvas, p - cv::Point2d(size, 0), p + cv::Point2d(size, 0), colour, 2, false);
      return;
    case Marker::kCircle:
      cv::circle(canvas, fixed_point(p), size << kShift, colour, cv::FILLED, cv::LINE_AA, kShift);
      cv::circle(canvas, fixed_point(p), size << kShift, kTextColour, 1, cv::LINE_AA, kShift);
      return;
    case Marker::kOpenCircle:
      cv::circle(canvas, fixed_point(p), size << kShift, kWhite, cv::FILLED, cv::LINE_AA, kShift);
      cv::circle(canvas, fixed_point(p), size << kShift, colour, 2, cv::LINE_AA, kShift);
      return;
    case Marker::kStar: {
      std::vector<cv::Point> star;
      for (int k = 0; k < 10; ++k) {
        const double r = (k % 2 == 0) ? size : 0.45 * size;
        const double a = -CV_PI / 2 + k * CV_PI / 5;
        star.push_back(fixed_point(p + cv::Point2d(r * std::cos(a), r * std::sin(a))));
      }
      // A white halo keeps the star visible on top of dark trajectories.
      cv::polylines(canvas, star, true, kWhite, 3, cv::LINE_AA, kShift);
      cv::fillPoly(canvas, std::vector<std::vector<cv::Point>>{star}, colour, cv::LINE_AA, kShift);
      return;
    }
    case Marker::kCross: {
      const double h = size;
      cv::line(canvas, fixed_point(p + cv::Point2d(-h, -h)), fixed_point(p + cv::Point2d(h, h)), colour, 2,
               cv::LINE_AA, kShift);
      cv::line(canvas, fixed_point(p + cv::Point2d(-h, h)), fixed_point(p + cv::Point2d(h, -h)), colour, 2,
               cv::LINE_AA, kShift);
      return;
    }
  }
}

constexpr int kLegendSwatch = 30, kLegendGap = 8, kLegendRowGap = 24;  // px

int legend_entry_width(const LegendEntry& e) {
  return kLegendSwatch + kLegendGap + text_size(e.label, kLegendFontScale, 1).width;
}

// A swatch then its label, starting at `left_centre`.
void draw_legend_entry(cv::Mat& canvas, const LegendEntry& e, cv::Point2d left_centre) {
  const cv::Point2d a = left_centre, b(left_centre.x + kLegendSwatch, left_centre.y);
  if (e.kind == Marker::kLine)
    draw_swatch_line(canvas, a, b, e.colour, e.thickness, e.dashed);
  else
    draw_marker_px(canvas, (a + b) * 0.5, e.kind, e.colour, e.kind == Marker::kStar ? 9 : 5);
  put_text(canvas, e.label, {b.x + kLegendGap, a.y}, kLegendFontScale, 1, kTextColour, -1, 0);
}

void check_range(const char* what, double lo, double hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi))
    throw std::invalid_argument(std::string("plot: ") + what + " range [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "] must be finite with lo < hi");
}

}  // namespace

void pad_range(double& lo, double& hi, double fraction) {
  double span = hi - lo;
  if (!(span > 1e-12 * std::max(1.0, std::abs(lo)))) {
    const double half = std::max(0.5, 0.1 * std::abs(lo));
    const double mid = 0.5 * (lo + hi);
    lo = mid - half;
    hi = mid + half;
    span = hi - lo;
  }
  lo -= fraction * span;
  hi += fraction * span;
}

void check_image_size(const char* who, int width, int height) {
  if (width < 200 || height < 200 || width > 16384 || height > 16384)
    throw std::invalid_argument(std::string(who) + ": width x height = " + std::to_string(width) + " x " +
                                std::to_string(height) + " must be within [200, 16384] px");
}

double nice_step(double lo, double hi, int max_ticks) {
  check_range("tick", lo, hi);
  if (max_ticks < 2)
    throw std::invalid_argument("nice_ticks: max_ticks = " + std::to_string(max_ticks) + " < 2");
  const double min_step = (hi - lo) / (max_ticks - 1);
  double step = std::pow(10.0, std::floor(std::log10(min_step)));
  for (int guard = 0; guard < 8; ++guard) {
    for (double m : {1.0, 2.0, 5.0}) {
      const double s = m * step;
      // Count the multiples of s in [lo, hi]; the smallest 1-2-5 step that fits max_ticks wins.
      const double first = std::ceil(lo / s - 1e-9), last = std::floor(hi / s + 1e-9);
      if (last - first + 1 <= max_ticks) return s;
    }
    step *= 10.0;
  }
  return step;
}

std::vector<double> nice_ticks(double lo, double hi, int max_ticks) {
  const double s = nice_step(lo, hi, max_ticks);
  const long long first = static_cast<long long>(std::ceil(lo / s - 1e-9));
  const long long last = static_cast<long long>(std::floor(hi / s + 1e-9));
  std::vector<double> ticks;
  for (long long k = first; k <= last; ++k) ticks.push_back(k * s);  // k * s: no accumulated rounding
  return ticks;
}

std::string format_tick(double value, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  if (std::abs(value) < 0.5 * step) value = 0.0;  // no "-0" or "1e-17"
  std::array<char, 64> buf{};
  std::snprintf(buf.data(), buf.size(), "%.*f", decimals, value);
  return buf.data();
}

Axes::Axes(cv::Rect area, double x_lo, double x_hi, double y_lo, double y_hi, int max_x_ticks,
           int max_y_ticks)
    : area_(area),
      x_lo_(x_lo),
      x_hi_(x_hi),
      y_lo_(y_lo),
      y_hi_(y_hi),
      max_x_ticks_(max_x_ticks),
      max_y_ticks_(max_y_ticks) {
  if (area.width < 10 || area.height < 10)
    throw std::invalid_argument("Axes: plot area " + std::to_string(area.width) + " x " +
                                std::to_string(area.height) + " px is too small");
  check_range("x", x_lo, x_hi);
  check_range("y", y_lo, y_hi);
  if (max_x_ticks < 2 || max_y_ticks < 2) throw std::invalid_argument("Axes: max ticks must be >= 2");
}

cv::Point2d Axes::to_pixel(double x, double y) const {
  return {area_.x + (x - x_lo_) * pixels_per_x(), area_.y + (y_hi_ - y) * pixels_per_y()};
}

void Axes::draw_grid(cv::Mat& canvas) const {
  for (double t : x_ticks()) {
    const double px = to_pixel(t, y_lo_).x;
    cv::line(canvas, fixed_point({px, double(area_.y)}), fixed_point({px, double(area_.br().y)}), kGridColour,
             1, cv::LINE_AA, kShift);
  }
  for (double t : y_ticks()) {
    const double py = to_pixel(x_lo_, t).y;
    cv::line(canvas, fixed_point({double(area_.x), py}), fixed_point({double(area_.br().x), py}), kGridColour,
             1, cv::LINE_AA, kShift);
  }
}

void Axes::draw_frame(cv::Mat& canvas, bool x_tick_labels, bool y_tick_labels) const {
  cv::rectangle(canvas, area_, kFrameColour, 1, cv::LINE_8);
  const double xs = nice_step(x_lo_, x_hi_, max_x_ticks_), ys = nice_step(y_lo_, y_hi_, max_y_ticks_);
  const int bottom = area_.y + area_.height, left = area_.x;
  for (double t : x_ticks()) {
    const int px = static_cast<int>(std::lround(to_pixel(t, y_lo_).x));
    cv::line(canvas, {px, bottom}, {px, bottom + 5}, kFrameColour, 1, cv::LINE_8);
    if (x_tick_labels)
      put_text(canvas, format_tick(t, xs), {double(px), bottom + 10.0}, kTickFontScale, 1, kTextColour, 0,
               -1);
  }
  for (double t : y_ticks()) {
    const int py = static_cast<int>(std::lround(to_pixel(x_lo_, t).y));
    cv::line(canvas, {left - 5, py}, {left, py}, kFrameColour, 1, cv::LINE_8);
    if (y_tick_labels)
      put_text(canvas, format_tick(t, ys), {left - 9.0, double(py)}, kTickFontScale, 1, kTextColour, 1, 0);
  }
}

void Axes::draw_x_label(cv::Mat& canvas, const std::string& text) const {
  const int tick_h = text_size("0", kTickFontScale, 1).height;
  put_text(canvas, text, {area_.x + area_.width / 2.0, area_.br().y + 10.0 + tick_h + 14.0}, kLabelFontScale,
           1, kTextColour, 0, -1);
}

void Axes::draw_y_label(cv::Mat& canvas, const std::string& text) const {
  int widest = 0;
  const double ys = nice_step(y_lo_, y_hi_, max_y_ticks_);
  for (double t : y_ticks())
    widest = std::max(widest, text_size(format_tick(t, ys), kTickFontScale, 1).width);
  const int h = text_size(text, kLabelFontScale, 1).height;
  put_text_vertical(canvas, text, {area_.x - 9.0 - widest - 10.0 - h / 2.0, area_.y + area_.height / 2.0},
                    kLabelFontScale, 1, kTextColour);
}

void Axes::draw_polyline(cv::Mat& canvas, const std::vector<cv::Point2d>& data, const cv::Scalar& colour,
                         int thickness, bool dashed) const {
  if (data.empty()) return;
  // Drawing into the ROI clips at the frame; coordinates are relative to it.
  cv::Mat roi = canvas(area_);
  std::vector<cv::Point2d> px;
  px.reserve(data.size());
  const cv::Point2d origin(area_.x, area_.y);
  for (const auto& p : data) {
    const cv::Point2d q = to_pixel(p.x, p.y) - origin;
    // Skip samples closer than 0.3 px to the last one kept: a 1000-sample demo is a few hundred pixels long.
    if (!px.empty() && std::hypot(q.x - px.back().x, q.y - px.back().y) < 0.3) continue;
    px.push_back(q);
  }
  if (px.size() == 1) {
    cv::circle(roi, fixed_point(px[0]), std::max(1, thickness / 2) << kShift, colour, cv::FILLED, cv::LINE_AA,
               kShift);
    return;
  }
  if (dashed) {
    for (const auto& d : dash_pattern(px, 9.0, 6.0))
      cv::polylines(roi, d, false, colour, thickness, cv::LINE_AA, kShift);
    return;
  }
  std::vector<cv::Point> pts;
  pts.reserve(px.size());
  for (const auto& q : px) pts.push_back(fixed_point(q));
  cv::polylines(roi, pts, false, colour, thickness, cv::LINE_AA, kShift);
}

void Axes::draw_marker(cv::Mat& canvas, cv::Point2d data, Marker kind, const cv::Scalar& colour,
                       int size) const {
  cv::Mat roi = canvas(area_);
  draw_marker_px(roi, to_pixel(data.x, data.y) - cv::Point2d(area_.x, area_.y), kind, colour, size);
}

void Axes::draw_arrowhead(cv::Mat& canvas, cv::Point2d data, cv::Point2d direction,
                          const cv::Scalar& colour) const {
  const cv::Point2d tip = to_pixel(data.x, data.y) - cv::Point2d(area_.x, area_.y);
  const cv::Point2d back = -direction * 5.0, side(-direction.y * 2.6, direction.x * 2.6);
  std::vector<cv::Point> head = {fixed_point(tip + direction * 1.5), fixed_point(tip + back + side),
                                 fixed_point(tip + back - side)};
  cv::Mat roi = canvas(area_);
  cv::fillConvexPoly(roi, head, colour, cv::LINE_AA, kShift);
}

void Axes::draw_legend(cv::Mat& canvas, const std::vector<LegendEntry>& entries) const {
  if (entries.empty()) return;
  constexpr int kPad = 10;
  int text_w = 0, row_h = 0;
  for (const auto& e : entries) {
    const cv::Size s = text_size(e.label, kLegendFontScale, 1);
    text_w = std::max(text_w, s.width);
    row_h = std::max(row_h, s.height);
  }
  row_h += 10;
  const int w = kPad + kLegendSwatch + kLegendGap + text_w + kPad;
  const int h = kPad + row_h * static_cast<int>(entries.size()) + kPad - 10;
  const cv::Rect box(area_.br().x - w - 10, area_.y + 10, w, h);
  const cv::Rect clipped = box & cv::Rect(0, 0, canvas.cols, canvas.rows);
  // Mostly opaque white, so the data behind stays faintly visible.
  cv::Mat region = canvas(clipped);
  cv::addWeighted(region, 0.12, cv::Mat(region.size(), region.type(), kWhite), 0.88, 0.0, region);
  cv::rectangle(canvas, box, cv::Scalar(200, 200, 200), 1, cv::LINE_8);
  for (size_t i = 0; i < entries.size(); ++i) {
    const auto& e = entries[i];
    const double cy = box.y + kPad + (row_h - 10) / 2.0 + row_h * static_cast<double>(i);
    draw_legend_entry(canvas, e, {double(box.x + kPad), cy});
  }
}

int legend_row_width(const std::vector<LegendEntry>& entries) {
  int w = 0;
  for (const auto& e : entries) w += (w > 0 ? kLegendRowGap : 0) + legend_entry_width(e);
  return w;
}

void draw_legend_row(cv::Mat& canvas, const std::vector<LegendEntry>& entries, cv::Point2d right_centre) {
  double x = right_centre.x - legend_row_width(entries);
  for (const auto& e : entries) {
    draw_legend_entry(canvas, e, {x, right_centre.y});
    x += legend_entry_width(e) + kLegendRowGap;
  }
}

void draw_title(cv::Mat& canvas, const std::string& title) {
  if (title.empty()) return;
  put_text(canvas, title, {canvas.cols / 2.0, 22.0}, kTitleFontScale, 2, kTextColour, 0, -1);
}

int title_width(const std::string& title) { return text_size(title, kTitleFontScale, 2).width; }

void save_png(const std::string& path, const cv::Mat& image) {
  if (image.empty()) throw std::invalid_argument("save_png: " + path + ": image is empty");
  if (image.depth() != CV_8U && image.depth() != CV_16U)
    throw std::invalid_argument("save_png: " + path + ": PNG needs an 8- or 16-bit image");
  if (image.channels() != 1 && image.channels() != 3 && image.channels() != 4)
    throw std::invalid_argument("save_png: " + path + ": PNG needs 1, 3 or 4 channels, got " +
                                std::to_string(image.channels()));
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", image, bytes))
    throw std::runtime_error("save_png: " + path + ": PNG encoding failed");
  try {
    write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
  } catch (const std::exception& e) {
    // write_file_atomic may fail in create_directories with a filesystem_error: give one message style.
    const std::string what = e.what();
    throw std::runtime_error(what.find(path) == 0 ? "save_png: " + what : "save_png: " + path + ": " + what);
  }
}

}  // namespace andp::plot
