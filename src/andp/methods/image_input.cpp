#include "andp/methods/image_input.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <stdexcept>
#include <string>

namespace andp {

Mat image_network_input(const ConstMatRef& pixels, const ConstMatRef& xc) {
  if (pixels.cols() != xc.cols())
    throw std::invalid_argument("image_network_input: " + std::to_string(pixels.cols()) + " images but " +
                                std::to_string(xc.cols()) + " states");
  Mat in(pixels.rows() + xc.rows(), pixels.cols());
  in.topRows(pixels.rows()) = pixels;
  in.bottomRows(xc.rows()) = xc;
  return in;
}

void network_pixels(const GreyImage& picture, int height, int width, Vec& scratch, VecRef out) {
  if (!picture.data || picture.height < 1 || picture.width < 1 || picture.stride < picture.width)
    throw std::invalid_argument("network_pixels: need a non-empty 8-bit grey picture (got " +
                                std::to_string(picture.height) + "x" + std::to_string(picture.width) +
                                ", stride " + std::to_string(picture.stride) + ")");
  if (height < 1 || width < 1) throw std::invalid_argument("network_pixels: the size must be positive");
  if (out.size() != static_cast<Eigen::Index>(height) * width)
    throw std::invalid_argument("network_pixels: the output needs " + std::to_string(height * width) +
                                " entries, has " + std::to_string(out.size()));
  // OpenCV headers over the caller's memory: convertTo and resize write in place, allocating nothing.
  const cv::Mat src(picture.height, picture.width, CV_8UC1, const_cast<std::uint8_t*>(picture.data),
                    static_cast<size_t>(picture.stride));
  cv::Mat dst(height, width, CV_64FC1, out.data());
  if (picture.height == height && picture.width == width) {
    src.convertTo(dst, CV_64F, 1.0 / 255.0);
    return;
  }
  const Eigen::Index full = static_cast<Eigen::Index>(picture.height) * picture.width;
  if (scratch.size() != full) scratch.resize(full);
  cv::Mat f(picture.height, picture.width, CV_64FC1, scratch.data());
  src.convertTo(f, CV_64F, 1.0 / 255.0);
  cv::resize(f, dst, cv::Size(width, height), 0, 0, cv::INTER_AREA);
}

Vec network_pixels(const GreyImage& picture, int height, int width) {
  Vec scratch, out(static_cast<Eigen::Index>(std::max(height, 0)) * std::max(width, 0));
  network_pixels(picture, height, width, scratch, out);
  return out;
}

void ImageVelocityField::set_image(const GreyImage& picture) {
  network_pixels(picture, image_height(), image_width(), picture_scratch_, pixel_buffer_);
  set_image_pixels(pixel_buffer_);
}

void ImageVelocityField::require_image() const {
  if (!has_image_) throw std::logic_error("image policy: evaluate() called before any set_image()");
}

const Cnn& cnn_of(const WeightNetwork& network, const char* what) {
  const auto* cnn = dynamic_cast<const Cnn*>(&network);
  if (!cnn)
    throw std::invalid_argument(std::string(what) + ": the network is '" + network.kind() +
                                "', an image policy needs a cnn");
  return *cnn;
}

void check_image_pixels(const ConstVecRef& pixels, int expected) {
  if (pixels.size() != expected)
    throw std::invalid_argument("image policy: expected " + std::to_string(expected) + " pixels, got " +
                                std::to_string(pixels.size()));
  if (!pixels.allFinite()) throw std::invalid_argument("image policy: the image contains NaN or Inf");
}

FixedImageField::FixedImageField(ImageVelocityField& policy, const Vec& pixels) : policy_(policy) {
  policy_.set_image_pixels(pixels);
}

}  // namespace andp
