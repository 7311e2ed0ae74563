#include "sim/sign_textures.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace andp::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr unsigned char kBackground = 235;
constexpr unsigned char kInk = 25;
constexpr int kSamples = 200;  // points per stroke polyline

// Stroke centre line in unit coordinates (x right, y down, [0, 1]^2), t in [0, 1].
cv::Point2d stroke_point(const std::string& kind, double t) {
  if (kind == "sine") return {0.14 + 0.68 * t, 0.5 - 0.22 * std::sin(2.0 * kPi * 1.5 * t)};
  if (kind == "line") return {0.16 + 0.62 * t, 0.78 - 0.56 * t};
  // "curve": a quadratic Bezier bulging towards the top-left corner.
  const cv::Point2d p0(0.18, 0.82), p1(0.18, 0.15), p2(0.80, 0.22);
  return (1 - t) * (1 - t) * p0 + 2 * (1 - t) * t * p1 + t * t * p2;
}

std::string known_kinds() {
  std::string s;
  for (const auto& k : sign_kinds()) s += (s.empty() ? "" : ", ") + k;
  return s;
}

}  // namespace

const std::vector<std::string>& sign_kinds() {
  static const std::vector<std::string> kinds = {"sine", "line", "curve"};
  return kinds;
}

cv::Mat draw_sign(const std::string& kind, int size) {
  bool known = false;
  for (const auto& k : sign_kinds()) known = known || k == kind;
  if (!known)
    throw std::runtime_error("draw_sign: unknown sign kind '" + kind + "' (known: " + known_kinds() + ")");
  if (size < 32) throw std::runtime_error("draw_sign: size " + std::to_string(size) + " is below 32 pixels");

  cv::Mat img(size, size, CV_8UC1, cv::Scalar(kBackground));
  const double s = size;
  const int frame = std::max(2, size / 32);
  cv::rectangle(img, cv::Point(frame / 2, frame / 2), cv::Point(size - 1 - frame / 2, size - 1 - frame / 2),
                cv::Scalar(kInk), frame, cv::LINE_AA);

  // Stop the stroke short of its end so the arrowhead tip marks where the motion ends.
  const double head = 0.11;  // arrowhead length (unit coordinates)
  std::vector<cv::Point> pts;
  const cv::Point2d tip = stroke_point(kind, 1.0);
  std::vector<cv::Point2d> centre;
  for (int i = 0; i <= kSamples; ++i) {
    const cv::Point2d p = stroke_point(kind, static_cast<double>(i) / kSamples);
    if (cv::norm(tip - p) < 0.7 * head) break;
    centre.push_back(p);
  }
  for (const auto& p : centre) pts.emplace_back(cvRound(p.x * s), cvRound(p.y * s));
  const int thickness = std::max(3, size / 11);
  cv::polylines(img, pts, false, cv::Scalar(kInk), thickness, cv::LINE_AA);

  // Filled arrowhead along the end tangent.
  cv::Point2d dir = tip - stroke_point(kind, 0.99);  // tangent at the end
  dir *= 1.0 / std::max(1e-9, cv::norm(dir));
  const cv::Point2d normal(-dir.y, dir.x);
  const cv::Point2d base = tip - head * dir;
  const double half_width = 0.075;
  const std::vector<cv::Point> tri = {
      cv::Point(cvRound(tip.x * s), cvRound(tip.y * s)),
      cv::Point(cvRound((base + half_width * normal).x * s), cvRound((base + half_width * normal).y * s)),
      cv::Point(cvRound((base - half_width * normal).x * s), cvRound((base - half_width * normal).y * s))};
  cv::fillConvexPoly(img, tri, cv::Scalar(kInk), cv::LINE_AA);
  return img;
}

void write_sign_texture(const std::string& kind, const std::string& path, int size) {
  const cv::Mat img = draw_sign(kind, size);
  // imwrite picks the codec from the extension, so the temporary name keeps ".png" at the end.
  const std::string tmp = path + ".tmp.png";
  bool ok = false;
  try {
    ok = cv::imwrite(tmp, img);
  } catch (const cv::Exception& e) {
    std::remove(tmp.c_str());
    throw std::runtime_error("write_sign_texture: cannot write '" + path + "': " + e.what());
  }
  if (!ok) {
    std::remove(tmp.c_str());
    throw std::runtime_error("write_sign_texture: cannot write '" + path +
                             "' (folder missing or not writable?)");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("write_sign_texture: cannot rename the temporary file onto '" + path + "'");
  }
}

}  // namespace andp::sim
