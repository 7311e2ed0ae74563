#include "andp/methods/bc/bc_model.hpp"

#include <algorithm>
#include <stdexcept>

#include "andp/core/limits.hpp"
#include "common/eigen_json.hpp"

namespace andp {
namespace {

struct BcWorkspace final : TrainWorkspace {
  std::unique_ptr<NetworkWorkspace> net;
  Mat out, grad_out;
};

}  // namespace

Vec bc_output_scale(const Mat& xdot) {
  Vec scale = xdot.array().square().rowwise().mean().sqrt().matrix();
  scale = scale.cwiseMax(1e-6 * std::max(1e-12, scale.maxCoeff()));
  return scale;
}

BcModel::BcModel(int state_dim, int controlled_dim, std::unique_ptr<WeightNetwork> network,
                 const Vec& output_scale, const Vec& attractor)
    : state_dim_(state_dim),
      controlled_dim_(controlled_dim),
      network_(std::move(network)),
      output_scale_(output_scale),
      attractor_(attractor) {
  if (!network_) throw std::invalid_argument("bc: no network");
  if (const auto* cnn = dynamic_cast<const Cnn*>(network_.get())) {
    if (state_dim != controlled_dim || cnn->config().controlled_dim != controlled_dim)
      throw std::invalid_argument(
          "bc: with a cnn, state_dim and controlled_dim must both equal the cnn's "
          "controlled_dim (" +
          std::to_string(cnn->config().controlled_dim) + ")");
  } else if (network_->input_dim() != state_dim) {
    throw std::invalid_argument("bc: the network must map the state (" + std::to_string(state_dim) +
                                ") to the controlled velocity (" + std::to_string(controlled_dim) + ")");
  }
  if (network_->output_dim() != controlled_dim)
    throw std::invalid_argument("bc: the network must output the controlled velocity (" +
                                std::to_string(controlled_dim) + " values), it outputs " +
                                std::to_string(network_->output_dim()));
  if (output_scale_.size() != controlled_dim || (output_scale_.array() <= 0).any() ||
      !output_scale_.allFinite())
    throw std::invalid_argument("bc: output_scale must have controlled_dim positive finite entries");
  if (attractor_.size() != controlled_dim || !attractor_.allFinite())
    throw std::invalid_argument("bc: attractor must have controlled_dim finite entries");
  params_ = Vec::Zero(num_params());
}

BcModel::BcModel(const BcModel& o)
    : Model(o),
      RegressionModel(o),
      state_dim_(o.state_dim_),
      controlled_dim_(o.controlled_dim_),
      network_(o.network_->clone()),
      output_scale_(o.output_scale_),
      attractor_(o.attractor_),
      params_(o.params_) {}

void BcModel::set_params(const Vec& params) {
  if (params.size() != num_params() || !params.allFinite())
    throw std::invalid_argument("bc: expected " + std::to_string(num_params()) + " finite parameters");
  params_ = params;
}

void BcModel::initialize(std::mt19937_64& rng) {
  Vec p(num_params());
  network_->init_params(p.data(), rng);
  set_params(p);
}

std::unique_ptr<VelocityField> BcModel::make_policy() const {
  require_state_model();
  return std::make_unique<BcPolicy>(self<BcModel>());
}

std::unique_ptr<ImageVelocityField> BcModel::make_image_policy() const {
  require_image_model();
  return std::make_unique<BcImagePolicy>(self<BcModel>());
}

void BcModel::write_fields(nlohmann::json& j) const {
  j["bc"] = {{"output_scale", nlohmann::json(output_scale_)}, {"attractor", nlohmann::json(attractor_)}};
  j["network"] = network_->to_json();
  j["num_params"] = num_params();
  j["params"] = nlohmann::json(params_);
}

std::shared_ptr<BcModel> BcModel::from_fields(const nlohmann::json& j, int d, int dc) {
  auto network = read_network_field(j);
  const int num_params = read_json_int(j, "num_params", 0, static_cast<int>(kMaxParams));
  const Vec params = read_json_vector(j, "params", num_params);
  // Image-baseline files written before BC took any network kept their fields under "cnn_bc".
  const char* field = j.contains("bc") || !j.contains("cnn_bc") ? "bc" : "cnn_bc";
  if (!j.contains(field)) throw std::runtime_error(std::string("missing field '") + field + "'");
  const auto& b = j.at(field);
  if (const auto* cnn = dynamic_cast<const Cnn*>(network.get()))
    if (d != dc || cnn->config().controlled_dim != dc)
      throw std::runtime_error(
          "fields 'state_dim'/'controlled_dim' must both equal the cnn's controlled_dim");
  std::shared_ptr<BcModel> model;
  try {
    model = std::make_shared<BcModel>(d, dc, std::move(network), read_json_vector(b, "output_scale", dc),
                                      read_json_vector(b, "attractor", dc));
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("field 'network': ") + e.what());
  }
  if (model->num_params() != num_params)
    throw std::runtime_error("field 'num_params' does not match the network");
  model->set_params(params);
  return model;
}

Vec BcModel::decay_mask() const {
  Vec mask(num_params());
  network_->decay_mask(mask.data());
  return mask;
}

std::unique_ptr<TrainWorkspace> BcModel::make_train_workspace(int max_batch, Precision precision) const {
  auto ws = std::make_unique<BcWorkspace>();
  ws->net = network_->make_workspace(max_batch, precision);
  ws->out.resize(controlled_dim_, max_batch);
  ws->grad_out.resize(controlled_dim_, max_batch);
  return ws;
}

void BcModel::forward_train(const Vec& params, const ConstMatRef&, const ConstMatRef& net_in,
                            TrainWorkspace& ws, MatRef pred) const {
  auto& w = dynamic_cast<BcWorkspace&>(ws);
  auto out = w.out.leftCols(net_in.cols());
  network_->forward(params.data(), net_in, *w.net, out);
  pred = (out.array().colwise() * output_scale_.array()).matrix();
}

void BcModel::backward_train(const Vec& params, const ConstMatRef& grad_pred, TrainWorkspace& ws,
                             double* grad) const {
  auto& w = dynamic_cast<BcWorkspace&>(ws);
  auto g = w.grad_out.leftCols(grad_pred.cols());
  g = (grad_pred.array().colwise() * output_scale_.array()).matrix();
  network_->backward(params.data(), g, *w.net, grad);
}

BcPolicy::BcPolicy(std::shared_ptr<const BcModel> model)
    : model_(std::move(model)), ws_(model_->network().make_workspace(1)), out_(model_->controlled_dim(), 1) {
  if (model_->network().input_dim() != model_->state_dim())
    throw std::invalid_argument("bc: a state policy needs a network whose input is the full state");
}

void BcPolicy::evaluate(const ConstVecRef& x, VecRef xdot_c) {
  if (x.size() != state_dim() || xdot_c.size() != controlled_dim())
    throw std::invalid_argument("bc: evaluate got a state of the wrong dimension");
  model_->network().forward(model_->params().data(), x, *ws_, out_);
  xdot_c = out_.col(0).cwiseProduct(model_->output_scale());
}

BcImagePolicy::BcImagePolicy(std::shared_ptr<const BcModel> model)
    : model_(std::move(model)),
      cnn_(cnn_of(model_->network(), "BcImagePolicy")),
      trunk_ws_(cnn_.make_workspace(1)),
      head_ws_(cnn_.head().make_workspace(1)),
      head_in_(Vec::Zero(cnn_.head().input_dim())),
      out_(model_->controlled_dim(), 1) {
  pixel_buffer_ = Vec::Zero(image_height() * image_width());
}

void BcImagePolicy::set_image_pixels(const ConstVecRef& pixels) {
  check_image_pixels(pixels, image_height() * image_width());
  MatRef features(head_in_.head(cnn_.num_features()));
  cnn_.features(model_->params().data(), pixels, *trunk_ws_, features);
  has_image_ = true;
}

void BcImagePolicy::evaluate(const ConstVecRef& x, VecRef xdot_c) {
  const int dc = controlled_dim();
  if (x.size() != dc || xdot_c.size() != dc)
    throw std::invalid_argument("BcImagePolicy: evaluate needs x_c and xdot_c of size " + std::to_string(dc));
  require_image();
  head_in_.tail(dc) = x;
  cnn_.head().forward(model_->params().data() + cnn_.head_offset(), head_in_, *head_ws_, out_);
  xdot_c = out_.col(0).cwiseProduct(model_->output_scale());
}

}  // namespace andp
