#pragma once
// Image-conditioned policies of the multi-task experiment: the ANDP whose weight network is a Cnn, and the
// paper's baseline, the same CNN regressing the velocity directly (no dynamical-system structure).
//
// Network input per sample (training): [H*W grey pixels, row-major, row 0 = top; then x_c]
// (image_network_input). Pixels are in the units of the training images: the multi-task data set stores
// 8-bit grey / 255, i.e. [0, 1], and set_image(cv::Mat) applies the same / 255.
//
// Control loop: the image is not part of the state. state_dim() == controlled_dim() == d_c; set_image()
// is called at camera rate and runs the convolutional trunk once (the expensive part), evaluate(x_c) runs
// at control rate and costs only the fully connected head plus the linear systems. Neither allocates
// after construction (set_image(cv::Mat) needs a CV_8UC1 image of the network's size).
#include <memory>

#include <opencv2/core.hpp>

#include "andp/methods/andp/andp_model.hpp"
#include "andp/core/cnn.hpp"
#include "andp/learn/objective.hpp"

namespace andp {

// [pixels; xc] stacked: (H*W + d_c) x M. Throws std::invalid_argument on mismatched sample counts.
Mat image_network_input(const ConstMatRef& pixels, const ConstMatRef& xc);

// The network's pixels from an 8-bit grey camera picture of any size: / 255 (the data set's units), then
// area-averaged (cv::INTER_AREA) to height x width when the sizes differ; row-major into `out` (resized to
// height * width). The multi-task driver trains and runs its 16x16 network on the camera's 64x64 pictures
// through this one function. No allocation once the scratch images and `out` have their sizes.
// Throws std::invalid_argument on an empty or non-CV_8UC1 picture or a non-positive size.
void network_pixels(const cv::Mat& grey8, int height, int width, cv::Mat& scratch_f, cv::Mat& scratch_small,
                    Vec& out);

// A velocity field that also needs the latest camera image.
class ImageVelocityField : public VelocityField {
 public:
  virtual int image_height() const = 0;
  virtual int image_width() const = 0;
  // pixels: H*W row-major, training units. Throws std::invalid_argument on a wrong size or NaN/Inf.
  virtual void set_image_pixels(const ConstVecRef& pixels) = 0;
  // CV_8UC1, image_height() x image_width(): pixel / 255. Throws std::invalid_argument otherwise.
  void set_image(const cv::Mat& grey);
  bool has_image() const { return has_image_; }

 protected:
  void require_image() const;  // evaluate() before any set_image*: std::logic_error
  bool has_image_ = false;
  Vec pixel_buffer_;  // H*W, sized by the subclass constructor
};

// The Cnn of an ANDP or CNN-BC model; throws std::invalid_argument when the network is not a Cnn.
const Cnn& cnn_of(const WeightNetwork& network, const char* what);

class AndpImagePolicy final : public ImageVelocityField {
 public:
  // The model's network must be a Cnn whose controlled_dim equals the model's d_c, and state_dim == d_c.
  explicit AndpImagePolicy(std::shared_ptr<const AndpModel> model);
  int state_dim() const override { return model_->config().controlled_dim; }
  int controlled_dim() const override { return model_->config().controlled_dim; }
  int image_height() const override { return cnn_.config().height; }
  int image_width() const override { return cnn_.config().width; }
  void set_image_pixels(const ConstVecRef& pixels) override;
  void evaluate(const ConstVecRef& x, VecRef xdot_c) override;
  Vec attractor() const override { return model_->attractor(); }
  Vec last_weights() const { return ws_.weights.col(0); }  // mixing weights of the last evaluate()
  const AndpModel& model() const { return *model_; }

 private:
  std::shared_ptr<const AndpModel> model_;
  const Cnn& cnn_;
  AndpModel head_model_;  // same A_i, the Cnn's head as the weight network: input [features; x_c]
  std::unique_ptr<NetworkWorkspace> trunk_ws_;
  AndpWorkspace ws_;
  Vec head_in_;
};

// The plain-CNN baseline: xdot_c = s .* CNN([image; x_c]), s the per-dimension RMS of the training
// velocities.
class CnnBcModel {
 public:
  CnnBcModel(const Cnn& network, const Vec& output_scale, const Vec& attractor);
  int state_dim() const { return controlled_dim(); }
  int controlled_dim() const { return network_.config().controlled_dim; }
  const Cnn& network() const { return network_; }
  Cnn& mutable_network() { return network_; }
  const Vec& output_scale() const { return output_scale_; }
  const Vec& attractor() const { return attractor_; }  // for reporting only: nothing makes it converge there
  int num_params() const { return network_.num_params(); }
  const Vec& params() const { return params_; }
  void set_params(const Vec& params);
  void initialize(std::mt19937_64& rng);

 private:
  Cnn network_;
  Vec output_scale_, attractor_, params_;
};

class CnnBcPolicy final : public ImageVelocityField {
 public:
  explicit CnnBcPolicy(std::shared_ptr<const CnnBcModel> model);
  int state_dim() const override { return model_->controlled_dim(); }
  int controlled_dim() const override { return model_->controlled_dim(); }
  int image_height() const override { return model_->network().config().height; }
  int image_width() const override { return model_->network().config().width; }
  void set_image_pixels(const ConstVecRef& pixels) override;
  void evaluate(const ConstVecRef& x, VecRef xdot_c) override;
  Vec attractor() const override { return model_->attractor(); }

 private:
  std::shared_ptr<const CnnBcModel> model_;
  std::unique_ptr<NetworkWorkspace> trunk_ws_, head_ws_;
  Vec head_in_;
  Mat out_;
};

class CnnBcObjective final : public RegressionObjective {
 public:
  // net_in: image_network_input(pixels, xc); the matrices must outlive the objective.
  CnnBcObjective(const CnnBcModel& model, const Mat& net_in, const Mat& target, const Vec& dim_weights,
                 int chunk = 256);
  int num_params() const override { return model_.num_params(); }
  Vec decay_mask() const override;

 private:
  void forward_chunk(const Vec& params, const ConstMatRef& xc, const ConstMatRef& net_in,
                     MatRef pred) override;
  void backward_chunk(const Vec& params, const ConstMatRef& grad_pred, double* grad) override;
  const CnnBcModel& model_;
  std::unique_ptr<NetworkWorkspace> ws_;
  Mat out_, grad_out_;
};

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
