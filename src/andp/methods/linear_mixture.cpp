#include "andp/methods/linear_mixture.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "andp/core/limits.hpp"
#include "common/eigen_json.hpp"
#include "common/json_file.hpp"

namespace andp {

namespace {

void validate_component(const MixtureComponent& c, int d, const std::string& name) {
  if (!(std::isfinite(c.prior) && c.prior > 0))
    throw std::invalid_argument(name + "prior " + number_excerpt(c.prior) + " must be finite and > 0");
  if (c.mean.size() != d)
    throw std::invalid_argument(name + "mean has size " + std::to_string(c.mean.size()) + ", expected " +
                                std::to_string(d));
  if (c.covariance.rows() != d || c.covariance.cols() != d || c.a.rows() != d || c.a.cols() != d)
    throw std::invalid_argument(name + "covariance and a must be " + std::to_string(d) + " x " +
                                std::to_string(d));
  if (!c.mean.allFinite() || !c.covariance.allFinite() || !c.a.allFinite())
    throw std::invalid_argument(name + "non-finite entry in mean, covariance or a");
  if ((c.covariance - c.covariance.transpose()).cwiseAbs().maxCoeff() >
      1e-9 * std::max(1.0, c.covariance.cwiseAbs().maxCoeff()))
    throw std::invalid_argument(name + "covariance is not symmetric");
}

double number(const nlohmann::json& j, const std::string& path, const std::string& kind) {
  if (!j.is_number()) throw std::runtime_error(kind + " json: " + path + " is not a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw std::runtime_error(kind + " json: " + path + " is not finite");
  return v;
}

// The project's one Eigen form (common/eigen_json.hpp); its errors carry the prefix of this file's others.
template <class Read>
auto with_kind(const std::string& kind, const Read& read) {
  try {
    return read();
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(kind + " json: " + e.what());
  }
}

Vec read_vec(const nlohmann::json& j, Eigen::Index size, const std::string& path, const std::string& kind) {
  return with_kind(kind, [&] { return json_vector(j, path, size); });
}

}  // namespace

LinearMixture::LinearMixture(const Vec& attractor, std::vector<MixtureComponent> components,
                             const std::string& context)
    : attractor_(attractor), components_(std::move(components)) {
  const int d = static_cast<int>(attractor_.size());
  if (d <= 0) throw std::invalid_argument(context + ": the attractor is empty");
  if (!attractor_.allFinite())
    throw std::invalid_argument(context + ": the attractor has a non-finite entry");
  if (components_.empty()) throw std::invalid_argument(context + ": a model needs at least one component");
  double prior_sum = 0;
  for (size_t k = 0; k < components_.size(); ++k) {
    validate_component(components_[k], d, context + ": component " + std::to_string(k) + ": ");
    prior_sum += components_[k].prior;
  }
  if (std::abs(prior_sum - 1.0) > 1e-9)
    throw std::invalid_argument(context + ": priors sum to " + number_excerpt(prior_sum) + ", expected 1");
  chol_.reserve(components_.size());
  log_const_.resize(static_cast<Eigen::Index>(components_.size()));
  for (size_t k = 0; k < components_.size(); ++k) {
    Eigen::LLT<Mat> llt(components_[k].covariance);
    if (llt.info() != Eigen::Success)
      throw std::invalid_argument(context + ": component " + std::to_string(k) +
                                  ": covariance is not positive definite");
    chol_.push_back(llt.matrixL());
    const double sld = chol_.back().diagonal().array().log().sum();
    if (!std::isfinite(sld))
      throw std::invalid_argument(context + ": component " + std::to_string(k) + ": covariance is singular");
    log_const_[static_cast<Eigen::Index>(k)] = std::log(components_[k].prior) - sld;
  }
}

void LinearMixture::evaluate(const double* x, double* out, double* r, double* z, double* s) const {
  const int d = dim();
  const int K = num_components();
  const double* xs = attractor_.data();
  for (int i = 0; i < d; ++i) r[i] = x[i] - xs[i];
  double smax = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < K; ++k) {
    const Mat& l = chol_[k];
    const double* mu = components_[k].mean.data();
    double q = 0;
    for (int i = 0; i < d; ++i) {  // forward substitution L z = r - mu
      double acc = r[i] - mu[i];
      for (int j = 0; j < i; ++j) acc -= l(i, j) * z[j];
      z[i] = acc / l(i, i);
      q += z[i] * z[i];
    }
    s[k] = log_const_[k] - 0.5 * q;
    smax = std::max(smax, s[k]);
  }
  double total = 0;
  for (int k = 0; k < K; ++k) {
    s[k] = std::exp(s[k] - smax);  // log-sum-exp: the largest weight is exp(0) = 1, never all zero
    total += s[k];
  }
  for (int i = 0; i < d; ++i) out[i] = 0;
  for (int k = 0; k < K; ++k) {
    const double h = s[k] / total;
    const Mat& a = components_[k].a;
    for (int j = 0; j < d; ++j) {
      const double hr = h * r[j];
      for (int i = 0; i < d; ++i) out[i] += a(i, j) * hr;
    }
  }
}

Mat LinearMixture::predict(const Mat& x) const {
  Mat out(dim(), x.cols());
  Vec r(dim()), z(dim()), s(num_components());
  for (Eigen::Index t = 0; t < x.cols(); ++t)
    evaluate(x.col(t).data(), out.col(t).data(), r.data(), z.data(), s.data());
  return out;
}

double LinearMixture::mean_squared_error(const Mat& x, const Mat& xdot) const {
  return (predict(x) - xdot).colwise().squaredNorm().mean();
}

namespace mixture_json {

const nlohmann::json& field(const nlohmann::json& j, const std::string& key, const std::string& path,
                            const std::string& kind) {
  if (!j.is_object()) throw std::runtime_error(kind + " json: " + path + " is not an object");
  const auto it = j.find(key);
  if (it == j.end()) throw std::runtime_error(kind + " json: missing field " + path + "." + key);
  return *it;
}

Mat read_square(const nlohmann::json& j, Eigen::Index d, const std::string& path, const std::string& kind) {
  return with_kind(kind, [&] { return json_matrix(j, path, d, d); });
}

}  // namespace mixture_json

nlohmann::json LinearMixture::to_json(const std::string& kind) const {
  nlohmann::json comps = nlohmann::json::array();
  for (const MixtureComponent& c : components_)
    comps.push_back({{"prior", c.prior},
                     {"mean", nlohmann::json(c.mean)},
                     {"covariance", nlohmann::json(c.covariance)},
                     {"a", nlohmann::json(c.a)}});
  return {{"kind", kind}, {"dim", dim()}, {"attractor", nlohmann::json(attractor_)}, {"components", comps}};
}

LinearMixture LinearMixture::from_json(const nlohmann::json& j, const std::string& kind) {
  using mixture_json::field;
  const auto& kj = field(j, "kind", "model", kind);
  if (!kj.is_string() || kj.get<std::string>() != kind)
    throw std::runtime_error(kind + " json: model.kind must be \"" + kind + "\", got " + json_excerpt(kj));
  const auto& dj = field(j, "dim", "model", kind);
  if (!dj.is_number_integer() || dj.get<long long>() < 1 || dj.get<long long>() > kMaxStateDim)
    throw std::runtime_error(kind + " json: model.dim must be an integer in [1, " +
                             std::to_string(kMaxStateDim) + "], got " + json_excerpt(dj));
  const Eigen::Index d = dj.get<Eigen::Index>();
  const Vec attractor = read_vec(field(j, "attractor", "model", kind), d, "model.attractor", kind);
  const auto& cj = field(j, "components", "model", kind);
  if (!cj.is_array() || cj.empty())
    throw std::runtime_error(kind + " json: model.components must be a non-empty array");
  std::vector<MixtureComponent> comps;
  for (size_t k = 0; k < cj.size(); ++k) {
    const std::string path = "components[" + std::to_string(k) + "]";
    MixtureComponent c;
    c.prior = number(field(cj[k], "prior", path, kind), path + ".prior", kind);
    c.mean = read_vec(field(cj[k], "mean", path, kind), d, path + ".mean", kind);
    c.covariance =
        mixture_json::read_square(field(cj[k], "covariance", path, kind), d, path + ".covariance", kind);
    c.a = mixture_json::read_square(field(cj[k], "a", path, kind), d, path + ".a", kind);
    comps.push_back(std::move(c));
  }
  try {
    return LinearMixture(attractor, std::move(comps), kind);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(kind + " json: " + e.what());
  }
}

}  // namespace andp
