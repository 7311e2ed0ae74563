#pragma once
// What every image-conditioned policy shares: the network input of a sample, the one conversion from a
// camera picture to network pixels, and the camera-rate / control-rate split of the control loop.
//
// Network input per sample (training): [H*W grey pixels, row-major, row 0 = top; then x_c]
// (image_network_input). Pixels are 8-bit grey / 255, i.e. [0, 1], area-averaged to the network's size:
// network_pixels is that conversion, used alike by the training data (image_dataset.hpp) and by
// ImageVelocityField::set_image in the control loop, so the network sees the same numbers in both.
//
// Control loop: the image is not part of the state. state_dim() == controlled_dim() == d_c; set_image()
// is called at camera rate and runs the convolutional trunk once (the expensive part), evaluate(x_c) runs
// at control rate and costs only the fully connected head. Neither allocates after the first picture of a
// given size.
//
// Libraries: network_pixels and ImageVelocityField::set_image resize with OpenCV, so they are defined in
// network_pixels.cpp, part of the target andp_images (installed andp::images), not of the learner (andp);
// everything else here, set_image_pixels included, is the learner's.
#include "andp/core/cnn.hpp"
#include "andp/core/grey_image.hpp"
#include "andp/core/velocity_field.hpp"

namespace andp {

// [pixels; xc] stacked: (H*W + d_c) x M. Throws std::invalid_argument on mismatched sample counts.
Mat image_network_input(const ConstMatRef& pixels, const ConstMatRef& xc);

// The network's pixels from an 8-bit grey picture of any size: / 255, then area-averaged (OpenCV's
// INTER_AREA) to height x width when the sizes differ; row-major into `out` (height * width entries).
// `scratch` holds the full-size picture in [0, 1] when a resize is needed (resized on the first call).
// No allocation once `scratch` has the picture's size. Throws std::invalid_argument on an empty picture,
// a stride below its width, a non-positive size or an `out` of the wrong size.
void network_pixels(const GreyImage& picture, int height, int width, Vec& scratch, VecRef out);
Vec network_pixels(const GreyImage& picture, int height, int width);  // allocating, for data loading

// A velocity field that also needs the latest camera image.
class ImageVelocityField : public VelocityField {
 public:
  virtual int image_height() const = 0;
  virtual int image_width() const = 0;
  // pixels: H*W row-major, training units. Throws std::invalid_argument on a wrong size or NaN/Inf.
  virtual void set_image_pixels(const ConstVecRef& pixels) = 0;
  // A camera picture of any size, through network_pixels. Throws std::invalid_argument on a bad picture.
  void set_image(const GreyImage& picture);
  bool has_image() const { return has_image_; }

 protected:
  void require_image() const;  // evaluate() before any set_image*: std::logic_error
  bool has_image_ = false;
  Vec pixel_buffer_;  // H*W, sized by the subclass constructor
  Vec picture_scratch_;
};

// The Cnn of an image model; throws std::invalid_argument naming `what` when the network is not a Cnn.
const Cnn& cnn_of(const WeightNetwork& network, const char* what);
// Throws std::invalid_argument unless `pixels` has `expected` finite entries.
void check_image_pixels(const ConstVecRef& pixels, int expected);

// An image policy with a fixed image: a plain VelocityField on x_c for rollouts, certificates and plots.
class FixedImageField final : public VelocityField {
 public:
  FixedImageField(ImageVelocityField& policy, const Vec& pixels);  // calls set_image_pixels once
  int state_dim() const override { return policy_.state_dim(); }
  int controlled_dim() const override { return policy_.controlled_dim(); }
  void evaluate(const ConstVecRef& x, VecRef xdot_c) override { policy_.evaluate(x, xdot_c); }
  Vec attractor() const override { return policy_.attractor(); }

 private:
  ImageVelocityField& policy_;
};

}  // namespace andp
