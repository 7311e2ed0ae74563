#include "andp/methods/image_input.hpp"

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
