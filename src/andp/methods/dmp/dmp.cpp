#include "andp/methods/dmp/dmp.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "common/eigen_json.hpp"

namespace andp {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("dmp: " + what);
}

void validate(const DmpConfig& c) {
  require(c.basis >= 2 && c.basis <= 10000, "config.basis must be in [2, 10000]");
  require(c.alpha_z > 0 && std::isfinite(c.alpha_z), "config.alpha_z must be finite and > 0");
  require(c.beta_z > 0 && std::isfinite(c.beta_z), "config.beta_z must be finite and > 0");
  require(c.alpha_s > 0 && c.alpha_s <= 700, "config.alpha_s must be in (0, 700]");
}

// Centres equally spaced in time over the phase's run; each basis has fallen to 1/2 at the next centre.
void make_basis(int n, double alpha_s, Vec& centers, Vec& widths) {
  centers.resize(n);
  widths.resize(n);
  for (int i = 0; i < n; ++i) centers(i) = std::exp(-alpha_s * i / (n - 1.0));
  for (int i = 0; i + 1 < n; ++i) widths(i) = std::log(2.0) / std::pow(centers(i + 1) - centers(i), 2);
  widths(n - 1) = widths(n - 2);
}

// The basis activations at phase s into psi; returns their sum.
double activations(const Vec& centers, const Vec& widths, double s, Vec& psi) {
  psi = (-(widths.array() * (s - centers.array()).square())).exp().matrix();
  return psi.sum();
}

// One demo's columns [begin, end) of the stacked arrays.
struct DemoRange {
  int begin, end;
};

std::vector<DemoRange> demo_ranges(const std::vector<int>& demo_of_sample) {
  std::vector<DemoRange> out;
  const int m = static_cast<int>(demo_of_sample.size());
  for (int k = 0; k < m; ++k) {
    if (k == 0 || demo_of_sample[k] != demo_of_sample[k - 1]) out.push_back({k, k});
    out.back().end = k + 1;
  }
  return out;
}

void validate_data(const Mat& x, const Mat& xdot, const Vec& t, const std::vector<int>& demo_of_sample,
                   const Vec& attractor) {
  const Eigen::Index m = x.cols();
  require(x.rows() >= 1 && m >= 3, "needs at least 3 samples of at least one dimension");
  require(xdot.rows() == x.rows() && xdot.cols() == m, "xdot must have the shape of x");
  require(t.size() == m, "needs one sample time per column (the demos' times)");
  require(static_cast<Eigen::Index>(demo_of_sample.size()) == m, "needs the demo of every column");
  require(attractor.size() == x.rows(), "attractor must have " + std::to_string(x.rows()) + " entries");
  require(x.allFinite() && xdot.allFinite() && t.allFinite() && attractor.allFinite(),
          "x, xdot, t and the attractor must be finite");
  for (const DemoRange& r : demo_ranges(demo_of_sample)) {
    require(r.end - r.begin >= 3,
            "demo " + std::to_string(demo_of_sample[r.begin]) + " has fewer than 3 samples");
    for (int k = r.begin + 1; k < r.end; ++k)
      require(t(k) > t(k - 1), "the times of demo " + std::to_string(demo_of_sample[r.begin]) +
                                   " must increase strictly (column " + std::to_string(k) + ")");
  }
}

// d/dt of v (d x n) at times t: central differences inside, one-sided at the ends.
Mat time_derivative(const Mat& v, const Vec& t) {
  const Eigen::Index n = v.cols();
  Mat a(v.rows(), n);
  a.col(0) = (v.col(1) - v.col(0)) / (t(1) - t(0));
  a.col(n - 1) = (v.col(n - 1) - v.col(n - 2)) / (t(n - 1) - t(n - 2));
  for (Eigen::Index k = 1; k + 1 < n; ++k) a.col(k) = (v.col(k + 1) - v.col(k - 1)) / (t(k + 1) - t(k - 1));
  return a;
}

// The regression's sums, accumulated demo by demo: num_ij = sum psi_i xi_j f_j, den_ij = sum psi_i xi_j^2.
struct ForcingSums {
  Mat num, den;        // d x basis
  double tau_sum = 0;  // of the demos' durations
};

// Adds one demo (y, yd: d x n, t: n) to the sums, and its targets f, scales xi and phases s to the columns
// from `column` on (for the fit's R^2).
void add_demo(const DmpModel::Params& p, const Mat& y, const Mat& yd, const Vec& t, ForcingSums& sums,
              Mat& targets, Mat& scales, Vec& phases, int column) {
  const int d = static_cast<int>(y.rows());
  const Eigen::Index n = y.cols();
  const double tau = t(n - 1) - t(0);
  sums.tau_sum += tau;
  const Mat ydd = time_derivative(yd, t);
  const Vec amplitude = p.scale_by_amplitude ? Vec(p.goal - y.col(0)) : Vec(Vec::Ones(d));
  Vec psi;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double s = std::exp(-p.alpha_s * (t(k) - t(0)) / tau);
    const Vec f = tau * tau * ydd.col(k) - p.alpha_z * (p.beta_z * (p.goal - y.col(k)) - tau * yd.col(k));
    const Vec xi = s * amplitude;
    activations(p.centers, p.widths, s, psi);
    sums.num += (xi.cwiseProduct(f)) * psi.transpose();
    sums.den += xi.cwiseAbs2() * psi.transpose();
    targets.col(column + k) = f;
    scales.col(column + k) = xi;
    phases(column + k) = s;
  }
}

// 1 - |f_target - f_fit|^2 / |f_target - mean(f_target)|^2 over every sample and dimension.
double forcing_r2(const DmpModel::Params& p, const Mat& targets, const Mat& scales, const Vec& phases) {
  Vec psi;
  double residual = 0;
  for (Eigen::Index k = 0; k < targets.cols(); ++k) {
    const double sum = activations(p.centers, p.widths, phases(k), psi);
    const Vec fit =
        sum > 0 ? Vec(scales.col(k).cwiseProduct(p.weights * psi) / sum) : Vec(Vec::Zero(p.goal.size()));
    residual += (targets.col(k) - fit).squaredNorm();
  }
  const Vec mean = targets.rowwise().mean();
  const double total = (targets.colwise() - mean).squaredNorm();
  return total > 0 ? 1.0 - residual / total : 1.0;
}

double number(const nlohmann::json& j, const std::string& field) {
  if (!j.contains(field) || !j.at(field).is_number())
    throw std::runtime_error("dmp json: missing or non-numeric field '" + field + "'");
  const double v = j.at(field).get<double>();
  if (!std::isfinite(v)) throw std::runtime_error("dmp json: field '" + field + "' is not finite");
  return v;
}

}  // namespace

DmpModel::DmpModel(Params p) : p_(std::move(p)) {
  const Eigen::Index d = p_.goal.size(), n = p_.centers.size();
  require(d >= 1 && p_.goal.allFinite(), "goal must have at least one finite entry");
  require(p_.tau > 0 && std::isfinite(p_.tau), "tau must be finite and > 0");
  require(p_.alpha_z > 0 && std::isfinite(p_.alpha_z) && p_.beta_z > 0 && std::isfinite(p_.beta_z) &&
              p_.alpha_s > 0 && p_.alpha_s <= 700,
          "alpha_z and beta_z must be finite and > 0, alpha_s in (0, 700]");
  require(n >= 2 && p_.widths.size() == n, "needs at least 2 centres and one width per centre");
  require(p_.weights.rows() == d && p_.weights.cols() == n, "weights must be dim x basis");
  require(p_.weights.allFinite(), "weights must be finite");
  for (Eigen::Index i = 0; i < n; ++i) {
    require(p_.centers(i) > 0 && p_.centers(i) <= 1, "centres must lie in (0, 1]");
    require(p_.widths(i) > 0 && std::isfinite(p_.widths(i)), "widths must be finite and > 0");
  }
}

DmpModel DmpModel::fit(const Mat& x, const Mat& xdot, const Vec& t, const std::vector<int>& demo_of_sample,
                       const Vec& attractor, const DmpConfig& cfg, DmpResult* result) {
  const auto t0 = std::chrono::steady_clock::now();
  validate(cfg);
  validate_data(x, xdot, t, demo_of_sample, attractor);
  const int d = static_cast<int>(x.rows());
  Params p;
  p.goal = attractor;
  p.alpha_z = cfg.alpha_z;
  p.beta_z = cfg.beta_z;
  p.alpha_s = cfg.alpha_s;
  p.scale_by_amplitude = cfg.scale_by_amplitude;
  make_basis(cfg.basis, cfg.alpha_s, p.centers, p.widths);
  ForcingSums sums;
  sums.num.setZero(d, cfg.basis);
  sums.den.setZero(d, cfg.basis);
  Mat targets(d, x.cols()), scales(d, x.cols());
  Vec phases(x.cols());
  const std::vector<DemoRange> ranges = demo_ranges(demo_of_sample);
  for (const DemoRange& r : ranges) {
    const int n = r.end - r.begin;
    add_demo(p, x.middleCols(r.begin, n), xdot.middleCols(r.begin, n), t.segment(r.begin, n), sums, targets,
             scales, phases, r.begin);
  }
  p.tau = sums.tau_sum / static_cast<double>(ranges.size());
  // A basis no demo excites along a dimension (zero amplitude) keeps weight 0.
  p.weights = Mat::Zero(d, cfg.basis);
  for (int j = 0; j < d; ++j) {
    const double floor = 1e-12 * sums.den.row(j).maxCoeff();
    for (int i = 0; i < cfg.basis; ++i)
      if (sums.den(j, i) > floor && sums.den(j, i) > 0) p.weights(j, i) = sums.num(j, i) / sums.den(j, i);
  }
  DmpModel model(std::move(p));
  if (result) {
    result->demos = static_cast<int>(ranges.size());
    result->tau = model.p_.tau;
    result->forcing_r2 = forcing_r2(model.p_, targets, scales, phases);
    result->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return model;
}

std::unique_ptr<VelocityField> DmpModel::make_policy() const {
  return std::make_unique<DmpSystem>(self<DmpModel>());
}

std::unique_ptr<ImageVelocityField> DmpModel::make_image_policy() const {
  require_image_model();  // throws: a DMP reads no image
  return nullptr;
}

nlohmann::json DmpModel::to_json() const {
  return {{"goal", nlohmann::json(p_.goal)},
          {"tau", p_.tau},
          {"alpha_z", p_.alpha_z},
          {"beta_z", p_.beta_z},
          {"alpha_s", p_.alpha_s},
          {"scale_by_amplitude", p_.scale_by_amplitude},
          {"centers", nlohmann::json(p_.centers)},
          {"widths", nlohmann::json(p_.widths)},
          {"weights", nlohmann::json(p_.weights)}};
}

DmpModel DmpModel::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw std::runtime_error("dmp json: expected an object");
  Params p;
  p.goal = json_vector(j.value("goal", nlohmann::json()), "dmp json: goal");
  p.tau = number(j, "tau");
  p.alpha_z = number(j, "alpha_z");
  p.beta_z = number(j, "beta_z");
  p.alpha_s = number(j, "alpha_s");
  if (!j.contains("scale_by_amplitude") || !j.at("scale_by_amplitude").is_boolean())
    throw std::runtime_error("dmp json: missing or non-boolean field 'scale_by_amplitude'");
  p.scale_by_amplitude = j.at("scale_by_amplitude").get<bool>();
  p.centers = json_vector(j.value("centers", nlohmann::json()), "dmp json: centers");
  p.widths = json_vector(j.value("widths", nlohmann::json()), "dmp json: widths", p.centers.size());
  p.weights =
      json_matrix(j.value("weights", nlohmann::json()), "dmp json: weights", p.goal.size(), p.centers.size());
  try {
    return DmpModel(std::move(p));
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("dmp json: ") + e.what());
  }
}

void DmpModel::write_fields(nlohmann::json& file) const { file["dmp"] = to_json(); }

std::shared_ptr<DmpModel> DmpModel::from_fields(const nlohmann::json& j, int d, int dc) {
  if (d != dc)
    throw std::runtime_error("a dmp model controls its whole state: state_dim must equal controlled_dim");
  if (!j.contains("dmp")) throw std::runtime_error("missing field 'dmp'");
  auto model = std::make_shared<DmpModel>(from_json(j.at("dmp")));
  if (model->dim() != d)
    throw std::runtime_error("field 'dmp.goal' has " + std::to_string(model->dim()) +
                             " entries but state_dim is " + std::to_string(d));
  return model;
}

DmpSystem::DmpSystem(std::shared_ptr<const DmpModel> model) : model_(std::move(model)) {
  if (!model_) throw std::invalid_argument("dmp policy: null model");
  d_ = model_->dim();
  psi_.resize(model_->params().centers.size());
}

void DmpSystem::lift(const ConstVecRef& x0, VecRef state) const {
  if (x0.size() != d_ || state.size() != state_dim())
    throw std::invalid_argument("dmp lift: x0 must have " + std::to_string(d_) + " entries and the state " +
                                std::to_string(state_dim()));
  state.head(d_) = x0;
  state.segment(d_, d_).setZero();
  state(2 * d_) = 1.0;
  state.tail(d_) = x0;
}

void DmpSystem::forcing(double s, const ConstVecRef& y0, VecRef f) {
  const DmpModel::Params& p = model_->params();
  const double sum = activations(p.centers, p.widths, s, psi_);
  if (!(sum > 0)) {  // far past the last centre: the forcing term has faded
    f.setZero();
    return;
  }
  f.noalias() = p.weights * psi_;
  f *= s / sum;
  if (p.scale_by_amplitude) f.array() *= (p.goal - y0).array();
}

void DmpSystem::evaluate(const ConstVecRef& x, VecRef xdot_c) {
  const DmpModel::Params& p = model_->params();
  const double s = x(2 * d_);
  auto zdot = xdot_c.segment(d_, d_);
  forcing(s, x.tail(d_), zdot);
  zdot += p.alpha_z * (p.beta_z * (p.goal - x.head(d_)) - x.segment(d_, d_));
  zdot /= p.tau;
  xdot_c.head(d_) = x.segment(d_, d_) / p.tau;
  xdot_c(2 * d_) = -p.alpha_s * s / p.tau;
}

}  // namespace andp
