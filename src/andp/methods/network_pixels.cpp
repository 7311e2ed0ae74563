// The OpenCV half of image_input.hpp, in the target andp_images (andp::images): network_pixels and
// ImageVelocityField::set_image, so that the learner (andp) links no OpenCV.
#include <algorithm>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "andp/methods/image_input.hpp"

namespace andp {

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

}  // namespace andp
