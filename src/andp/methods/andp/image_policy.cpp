#include "andp/methods/andp/image_policy.hpp"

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

void network_pixels(const cv::Mat& grey8, int height, int width, cv::Mat& scratch_f, cv::Mat& scratch_small,
                    Vec& out) {
  if (grey8.empty() || grey8.type() != CV_8UC1)
    throw std::invalid_argument("network_pixels: need a non-empty CV_8UC1 picture");
  if (height < 1 || width < 1) throw std::invalid_argument("network_pixels: the size must be positive");
  grey8.convertTo(scratch_f, CV_64F, 1.0 / 255.0);
  const cv::Mat* src = &scratch_f;
  if (grey8.rows != height || grey8.cols != width) {
    cv::resize(scratch_f, scratch_small, cv::Size(width, height), 0, 0, cv::INTER_AREA);
    src = &scratch_small;
  }
  if (out.size() != static_cast<Eigen::Index>(height) * width) out.resize(height * width);
  for (int r = 0; r < height; ++r) {
    const double* row = src->ptr<double>(r);
    for (int c = 0; c < width; ++c) out[r * width + c] = row[c];
  }
}

void ImageVelocityField::set_image(const cv::Mat& grey) {
  const int h = image_height(), w = image_width();
  if (grey.type() != CV_8UC1 || grey.rows != h || grey.cols != w)
    throw std::invalid_argument("image policy: set_image needs a " + std::to_string(h) + "x" +
                                std::to_string(w) + " CV_8UC1 image, got " + std::to_string(grey.rows) + "x" +
                                std::to_string(grey.cols) + " of type " + std::to_string(grey.type()));
  for (int r = 0; r < h; ++r) {
    const unsigned char* row = grey.ptr<unsigned char>(r);
    for (int c = 0; c < w; ++c) pixel_buffer_[r * w + c] = row[c] * (1.0 / 255.0);
  }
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

namespace {

void check_pixels(const ConstVecRef& pixels, int expected) {
  if (pixels.size() != expected)
    throw std::invalid_argument("image policy: expected " + std::to_string(expected) + " pixels, got " +
                                std::to_string(pixels.size()));
  if (!pixels.allFinite()) throw std::invalid_argument("image policy: the image contains NaN or Inf");
}

// The ANDP with the Cnn's head as its network: the same matrices, the head's parameters.
AndpModel make_head_model(const AndpModel& model, const Cnn& cnn) {
  AndpConfig cfg = model.config();
  cfg.state_dim = cnn.head().input_dim();
  AndpModel head(cfg, std::make_unique<Mlp>(cnn.head()), model.attractor());
  Vec p(head.num_params());
  const int m = model.network_offset();
  p.head(m) = model.params().head(m);
  p.tail(cnn.head().num_params()) = model.params().segment(m + cnn.head_offset(), cnn.head().num_params());
  head.set_params(p);
  return head;
}

}  // namespace

AndpImagePolicy::AndpImagePolicy(std::shared_ptr<const AndpModel> model)
    : model_(std::move(model)),
      cnn_(cnn_of(model_->network(), "AndpImagePolicy")),
      head_model_(make_head_model(*model_, cnn_)),
      trunk_ws_(cnn_.make_workspace(1)),
      ws_(head_model_, 1),
      head_in_(Vec::Zero(cnn_.head().input_dim())) {
  const int dc = model_->config().controlled_dim;
  if (cnn_.config().controlled_dim != dc || model_->config().state_dim != dc)
    throw std::invalid_argument("AndpImagePolicy: the cnn's controlled_dim (" +
                                std::to_string(cnn_.config().controlled_dim) +
                                ") and the model's state_dim (" + std::to_string(model_->config().state_dim) +
                                ") must equal d_c (" + std::to_string(dc) + ")");
  pixel_buffer_ = Vec::Zero(cnn_.config().height * cnn_.config().width);
}

void AndpImagePolicy::set_image_pixels(const ConstVecRef& pixels) {
  check_pixels(pixels, image_height() * image_width());
  MatRef features(head_in_.head(cnn_.num_features()));
  cnn_.features(model_->params().data() + model_->network_offset(), pixels, *trunk_ws_, features);
  has_image_ = true;
}

void AndpImagePolicy::evaluate(const ConstVecRef& x, VecRef xdot_c) {
  const int dc = controlled_dim();
  if (x.size() != dc || xdot_c.size() != dc)
    throw std::invalid_argument("AndpImagePolicy: evaluate needs x_c and xdot_c of size " +
                                std::to_string(dc));
  require_image();
  head_in_.tail(dc) = x;
  head_model_.forward(x, head_in_, ws_);
  xdot_c = ws_.velocity.col(0);
}

CnnBcModel::CnnBcModel(const Cnn& network, const Vec& output_scale, const Vec& attractor)
    : network_(network), output_scale_(output_scale), attractor_(attractor) {
  const int dc = network_.config().controlled_dim;
  if (dc < 1 || network_.output_dim() != dc)
    throw std::invalid_argument("cnn_bc: the network must output the controlled velocity (" +
                                std::to_string(dc) + " values), it outputs " +
                                std::to_string(network_.output_dim()));
  if (output_scale_.size() != dc || (output_scale_.array() <= 0).any() || !output_scale_.allFinite())
    throw std::invalid_argument("cnn_bc: output_scale must have controlled_dim positive finite entries");
  if (attractor_.size() != dc || !attractor_.allFinite())
    throw std::invalid_argument("cnn_bc: attractor must have controlled_dim finite entries");
  params_ = Vec::Zero(num_params());
}

void CnnBcModel::set_params(const Vec& params) {
  if (params.size() != num_params() || !params.allFinite())
    throw std::invalid_argument("cnn_bc: expected " + std::to_string(num_params()) + " finite parameters");
  params_ = params;
}

void CnnBcModel::initialize(std::mt19937_64& rng) {
  Vec p(num_params());
  network_.init_params(p.data(), rng);
  set_params(p);
}

CnnBcPolicy::CnnBcPolicy(std::shared_ptr<const CnnBcModel> model)
    : model_(std::move(model)),
      trunk_ws_(model_->network().make_workspace(1)),
      head_ws_(model_->network().head().make_workspace(1)),
      head_in_(Vec::Zero(model_->network().head().input_dim())),
      out_(model_->controlled_dim(), 1) {
  pixel_buffer_ = Vec::Zero(image_height() * image_width());
}

void CnnBcPolicy::set_image_pixels(const ConstVecRef& pixels) {
  const Cnn& cnn = model_->network();
  check_pixels(pixels, image_height() * image_width());
  MatRef features(head_in_.head(cnn.num_features()));
  cnn.features(model_->params().data(), pixels, *trunk_ws_, features);
  has_image_ = true;
}

void CnnBcPolicy::evaluate(const ConstVecRef& x, VecRef xdot_c) {
  const int dc = controlled_dim();
  if (x.size() != dc || xdot_c.size() != dc)
    throw std::invalid_argument("CnnBcPolicy: evaluate needs x_c and xdot_c of size " + std::to_string(dc));
  require_image();
  const Cnn& cnn = model_->network();
  head_in_.tail(dc) = x;
  cnn.head().forward(model_->params().data() + cnn.head_offset(), head_in_, *head_ws_, out_);
  xdot_c = out_.col(0).cwiseProduct(model_->output_scale());
}

CnnBcObjective::CnnBcObjective(const CnnBcModel& model, const Mat& net_in, const Mat& target,
                               const Vec& dim_weights, int chunk)
    : RegressionObjective(target, net_in, target, dim_weights, chunk), model_(model) {
  if (net_in.rows() != model.network().input_dim())
    throw std::invalid_argument("cnn_bc objective: the network input has " + std::to_string(net_in.rows()) +
                                " rows, the cnn expects " + std::to_string(model.network().input_dim()));
  ws_ = model_.network().make_workspace(chunk_size());
  out_.resize(model_.controlled_dim(), chunk_size());
  grad_out_.resize(model_.controlled_dim(), chunk_size());
}

Vec CnnBcObjective::decay_mask() const {
  Vec mask(num_params());
  model_.network().decay_mask(mask.data());
  return mask;
}

void CnnBcObjective::forward_chunk(const Vec& params, const ConstMatRef&, const ConstMatRef& net_in,
                                   MatRef pred) {
  auto out = out_.leftCols(net_in.cols());
  model_.network().forward(params.data(), net_in, *ws_, out);
  pred = (out.array().colwise() * model_.output_scale().array()).matrix();
}

void CnnBcObjective::backward_chunk(const Vec& params, const ConstMatRef& grad_pred, double* grad) {
  auto g = grad_out_.leftCols(grad_pred.cols());
  g = (grad_pred.array().colwise() * model_.output_scale().array()).matrix();
  model_.network().backward(params.data(), g, *ws_, grad);
}

FixedImageField::FixedImageField(ImageVelocityField& policy, const Vec& pixels) : policy_(policy) {
  policy_.set_image_pixels(pixels);
}

}  // namespace andp
