#include "andp/data/image_augmentation.hpp"

#include <cmath>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace andp {

void validate(const ImageAugmentationConfig& c) {
  if (c.copies < 0) throw std::invalid_argument("image augmentation: copies must be >= 0");
  if (!std::isfinite(c.max_shift) || c.max_shift < 0)
    throw std::invalid_argument("image augmentation: max_shift must be finite and >= 0");
  if (!std::isfinite(c.max_rotation_deg) || c.max_rotation_deg < 0)
    throw std::invalid_argument("image augmentation: max_rotation_deg must be finite and >= 0");
}

void random_rigid_warp(const GreyImage& picture, const ImageAugmentationConfig& c, std::mt19937_64& rng,
                       GreyPicture& out) {
  validate(c);
  if (!picture.data || picture.height < 1 || picture.width < 1 || picture.stride < picture.width)
    throw std::invalid_argument("image augmentation: need a non-empty 8-bit grey picture");
  const cv::Mat src(picture.height, picture.width, CV_8UC1, const_cast<std::uint8_t*>(picture.data),
                    static_cast<size_t>(picture.stride));
  out.height = picture.height;
  out.width = picture.width;
  out.data.resize(static_cast<size_t>(out.height) * out.width);
  cv::Mat dst(out.height, out.width, CV_8UC1, out.data.data());
  std::uniform_real_distribution<double> shift(-c.max_shift, c.max_shift);
  std::uniform_real_distribution<double> angle(-c.max_rotation_deg, c.max_rotation_deg);
  const double a = angle(rng), dx = shift(rng), dy = shift(rng);
  const cv::Point2f centre(0.5f * static_cast<float>(src.cols - 1), 0.5f * static_cast<float>(src.rows - 1));
  cv::Mat m = cv::getRotationMatrix2D(centre, a, 1.0);
  m.at<double>(0, 2) += dx;
  m.at<double>(1, 2) += dy;
  cv::warpAffine(src, dst, m, src.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
}

}  // namespace andp
