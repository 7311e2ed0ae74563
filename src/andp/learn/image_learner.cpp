#include "andp/learn/image_learner.hpp"

#include "andp/methods/image_input.hpp"

#include <cmath>
#include <ostream>
#include <random>
#include <stdexcept>

namespace andp {
namespace {

void check_image_data(const Mat& xc, const Mat& pixels, const Mat& xdot, const Vec& attractor,
                      const CnnConfig& cnn) {
  const auto m = xc.cols();
  if (m < 2 || pixels.cols() != m || xdot.cols() != m)
    throw std::invalid_argument(
        "image learner: xc, pixels and xdot need the same number (>= 2) of samples (" +
        std::to_string(xc.cols()) + ", " + std::to_string(pixels.cols()) + ", " +
        std::to_string(xdot.cols()) + ")");
  if (xc.rows() < 1 || xdot.rows() != xc.rows() || attractor.size() != xc.rows())
    throw std::invalid_argument("image learner: xc, xdot and the attractor must all have d_c rows");
  if (pixels.rows() != static_cast<Eigen::Index>(cnn.height) * cnn.width)
    throw std::invalid_argument("image learner: images have " + std::to_string(pixels.rows()) +
                                " pixels, the cnn expects " + std::to_string(cnn.height) + "x" +
                                std::to_string(cnn.width));
  if (!xc.allFinite() || !pixels.allFinite() || !xdot.allFinite() || !attractor.allFinite())
    throw std::invalid_argument("image learner: the data contain NaN or Inf");
}

Cnn::XcScaling xc_scaling_of(const std::string& name) {
  if (name == "isotropic") return Cnn::XcScaling::kIsotropic;
  if (name == "per_dimension") return Cnn::XcScaling::kPerDimension;
  throw std::invalid_argument("image learner: xc_scaling must be \"isotropic\" or \"per_dimension\", not \"" +
                              name + "\"");
}

// [pixels; x_c + noise] (see ImageLearnerConfig::network_xc_noise).
Mat network_input(const Mat& pixels, const Mat& xc, const ImageLearnerConfig& lc) {
  if (!std::isfinite(lc.network_xc_noise) || lc.network_xc_noise < 0)
    throw std::invalid_argument("image learner: network_xc_noise must be finite and >= 0");
  Mat net_in = image_network_input(pixels, xc);
  if (lc.network_xc_noise > 0) {
    std::mt19937_64 rng(lc.seed ^ 0x9e3779b97f4a7c15ULL);
    std::normal_distribution<double> n(0.0, lc.network_xc_noise);
    auto x = net_in.bottomRows(xc.rows());
    for (Eigen::Index j = 0; j < x.cols(); ++j)
      for (Eigen::Index i = 0; i < x.rows(); ++i) x(i, j) += n(rng);
  }
  return net_in;
}

}  // namespace

Learned<AndpModel> train_image_andp(const Mat& xc, const Mat& pixels, const Mat& xdot, const Vec& attractor,
                                    const ImageLearnerConfig& lc, const TrainerConfig& tc,
                                    std::ostream* log) {
  check_image_data(xc, pixels, xdot, attractor, lc.cnn);
  const int dc = static_cast<int>(xc.rows());
  CnnConfig cc = lc.cnn;
  cc.controlled_dim = dc;
  cc.outputs = lc.num_systems;
  const CorrectiveSamples data = add_corrective_samples(xc, xdot, attractor, lc.corrective_copies,
                                                        lc.corrective_noise, lc.corrective_gain, lc.seed);
  const Mat all_pixels = pixels.replicate(1, lc.corrective_copies + 1);  // copy c keeps sample s's picture
  const Mat net_in = network_input(all_pixels, data.x, lc);
  auto cnn = std::make_unique<Cnn>(cc);
  cnn->fit_normalization(net_in, xc_scaling_of(lc.xc_scaling));
  AndpConfig ac;
  ac.state_dim = dc;  // the image is an input of the network, not part of the state
  ac.controlled_dim = dc;
  ac.num_systems = lc.num_systems;
  ac.learned_metric = lc.learned_metric;
  auto model = std::make_shared<AndpModel>(ac, std::move(cnn), attractor);
  if (log) *log << "[image-andp] " << describe(lc) << "\n";
  return fit_andp(model, data.x, net_in, data.xdot, lc.eps_fraction, lc.loss_weighting, lc.seed, tc, log,
                  "image-andp", {lc.direction_weight, 0.0});
}

Learned<BcModel> train_image_bc(const Mat& xc, const Mat& pixels, const Mat& xdot, const Vec& attractor,
                                const ImageLearnerConfig& lc, const TrainerConfig& tc, std::ostream* log) {
  check_image_data(xc, pixels, xdot, attractor, lc.cnn);
  const int dc = static_cast<int>(xc.rows());
  CnnConfig cc = lc.cnn;
  cc.controlled_dim = dc;
  cc.outputs = dc;
  const Mat net_in = network_input(pixels, xc, lc);
  auto cnn = std::make_unique<Cnn>(cc);
  cnn->fit_normalization(net_in, xc_scaling_of(lc.xc_scaling));
  auto model = std::make_shared<BcModel>(dc, dc, std::move(cnn), bc_output_scale(xdot), attractor);
  std::mt19937_64 rng(lc.seed);
  model->initialize(rng);
  if (log)
    *log << "[image-bc] " << describe(lc) << " params=" << model->num_params() << "\n[image-bc] "
         << describe(tc) << "\n";
  // Chunks of 256 images: the CNN's activations are large.
  RegressionObjective objective(*model, xc, net_in, xdot, velocity_dimension_weights(xdot, lc.loss_weighting),
                                kImageObjectiveChunk, tc.batch_parts, tc.precision);
  return train_model(model, objective, tc, log);
}

}  // namespace andp
