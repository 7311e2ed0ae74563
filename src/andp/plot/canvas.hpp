#pragma once
// The drawing library of the figures (figures.hpp), on OpenCV (the only drawing library in the stack):
// tick values, axes that map data to pixels and draw lines, markers and arrows on them, legends, titles, PNG.
// Conventions: images are CV_8UC3 BGR, white background; colours are cv::Scalar(B, G, R); pixel (0, 0) is
// the top-left corner and data y grows upwards.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace andp::plot {

// A colour-blind-friendly palette (matplotlib "tab10"), BGR.
inline const cv::Scalar kDemoColour{180, 119, 31};     // blue
inline const cv::Scalar kRolloutColour{40, 39, 214};   // red
inline const cv::Scalar kAttractorColour{0, 0, 0};     // black
inline const cv::Scalar kStreamColour{175, 175, 175};  // light grey
inline const cv::Scalar kTextColour{40, 40, 40};
inline const cv::Scalar kGridColour{232, 232, 232};
inline const cv::Scalar kWhite{255, 255, 255};  // the background

// Tick values with a "1-2-5" step (1, 2 or 5 times a power of ten): at most max_ticks (>= 2) multiples of the
// step inside [lo, hi], the smallest such step. Throws std::invalid_argument for lo >= hi or non-finite.
std::vector<double> nice_ticks(double lo, double hi, int max_ticks = 7);
// The tick step nice_ticks uses, and a label with just enough decimals for that step ("-0" printed as "0").
double nice_step(double lo, double hi, int max_ticks = 7);
std::string format_tick(double value, double step);

enum class Marker { kLine, kCircle, kOpenCircle, kStar, kCross };

struct LegendEntry {
  std::string label;
  cv::Scalar colour;
  Marker kind = Marker::kLine;  // kLine: a line swatch; otherwise that marker
  int thickness = 2;            // px, for kLine
  bool dashed = false;
};

// One 2-D data-to-pixel mapping onto a rectangle of a canvas, and the drawing on it. Data drawn with the
// draw_* calls is clipped to the rectangle and anti-aliased (cv::LINE_AA with sub-pixel coordinates).
class Axes {
 public:
  // Throws std::invalid_argument for an empty rectangle or a range with lo >= hi / non-finite ends.
  Axes(cv::Rect area, double x_lo, double x_hi, double y_lo, double y_hi, int max_x_ticks = 7,
       int max_y_ticks = 7);

  cv::Point2d to_pixel(double x, double y) const;  // canvas pixel coordinates (sub-pixel)
  const cv::Rect& area() const { return area_; }
  double x_lo() const { return x_lo_; }
  double x_hi() const { return x_hi_; }
  double y_lo() const { return y_lo_; }
  double y_hi() const { return y_hi_; }
  double pixels_per_x() const { return area_.width / (x_hi_ - x_lo_); }
  double pixels_per_y() const { return area_.height / (y_hi_ - y_lo_); }
  std::vector<double> x_ticks() const { return nice_ticks(x_lo_, x_hi_, max_x_ticks_); }
  std::vector<double> y_ticks() const { return nice_ticks(y_lo_, y_hi_, max_y_ticks_); }

  void draw_grid(cv::Mat& canvas) const;  // light lines at the ticks: draw first
  // The frame, outward tick marks and their labels: draw after the data.
  void draw_frame(cv::Mat& canvas, bool x_tick_labels = true, bool y_tick_labels = true) const;
  void draw_x_label(cv::Mat& canvas, const std::string& text) const;  // centred below the tick labels
  void draw_y_label(cv::Mat& canvas, const std::string& text) const;  // rotated, left of the tick labels
  void draw_polyline(cv::Mat& canvas, const std::vector<cv::Point2d>& data, const cv::Scalar& colour,
                     int thickness, bool dashed = false) const;
  // size: radius in px for circles, outer radius for the star, half-width for the cross.
  void draw_marker(cv::Mat& canvas, cv::Point2d data, Marker kind, const cv::Scalar& colour, int size) const;
  // A filled arrowhead whose tip is at `data`, pointing along `direction` (a unit vector in pixels).
  void draw_arrowhead(cv::Mat& canvas, cv::Point2d data, cv::Point2d direction,
                      const cv::Scalar& colour) const;
  void draw_legend(cv::Mat& canvas, const std::vector<LegendEntry>& entries) const;  // top-right, inside

 private:
  cv::Rect area_;
  double x_lo_, x_hi_, y_lo_, y_hi_;
  int max_x_ticks_, max_y_ticks_;
};

// Entries side by side, the last one ending at right_centre.x, vertically centred on right_centre.y.
void draw_legend_row(cv::Mat& canvas, const std::vector<LegendEntry>& entries, cv::Point2d right_centre);
int legend_row_width(const std::vector<LegendEntry>& entries);  // px

// Centred at the top of the canvas.
void draw_title(cv::Mat& canvas, const std::string& title);
int title_width(const std::string& title);  // px, as draw_title draws it

// Pads [lo, hi] by `fraction` of its length on each side; a degenerate range gets a unit-ish width.
void pad_range(double& lo, double& hi, double fraction);

// Throws std::invalid_argument, naming `who`, for a figure size outside [200, 16384] px.
void check_image_size(const char* who, int width, int height);

// Encodes PNG in memory and writes it with andp::write_file_atomic, so a crash never leaves a truncated
// PNG. Throws std::runtime_error naming the path (std::invalid_argument for an empty or non-8/16-bit image).
void save_png(const std::string& path, const cv::Mat& image);

}  // namespace andp::plot
