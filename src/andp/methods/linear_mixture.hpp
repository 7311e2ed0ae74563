#pragma once
// The dynamical system of the GMM-based baselines (SEDS, LPV-DS): linear systems mixed by the
// responsibilities of a Gaussian mixture over the state, all in the attractor frame,
//   xdot = sum_k h_k(x) A_k (x - x*),   h_k(x) = pi_k N(x - x* | mu_k, Sigma_k) / sum_j pi_j N(... | j).
// Each method adds its own stability condition on the A_k (SEDS: A_k + A_k^T negative definite; LPV-DS:
// A_k^T P + P A_k negative definite) and its fitting. This class holds the parameters, validates them
// (everything but stability), evaluates the field without allocating and reads and writes its JSON.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "andp/core/velocity_field.hpp"

namespace andp {

struct MixtureComponent {
  double prior = 0;  // pi_k > 0, sum to 1
  Vec mean;          // mu_k, d, attractor frame (relative to x*)
  Mat covariance;    // Sigma_k, d x d, symmetric positive definite
  Mat a;             // A_k, d x d
};

class LinearMixture {
 public:
  // Validates sizes, finite entries, priors > 0 summing to 1 within 1e-9 (kept as given, so a JSON round trip
  // is exact) and SPD covariances; throws std::invalid_argument "<context>: component k: ...".
  LinearMixture(const Vec& attractor, std::vector<MixtureComponent> components, const std::string& context);

  int dim() const { return static_cast<int>(attractor_.size()); }
  int num_components() const { return static_cast<int>(components_.size()); }
  const Vec& attractor() const { return attractor_; }
  const std::vector<MixtureComponent>& components() const { return components_; }

  // xdot at x (both d); r, z (d) and s (K) are caller-owned scratch. Does not allocate.
  void evaluate(const double* x, double* out, double* r, double* z, double* s) const;
  // xdot at every column of x (d x N); allocates, for data sets.
  Mat predict(const Mat& x) const;
  // mean_t |f(x_t) - xdot_t|^2.
  double mean_squared_error(const Mat& x, const Mat& xdot) const;

  // {"kind": kind, "dim", "attractor", "components": [{"prior", "mean", "covariance", "a"}]}; doubles in
  // shortest round-trip form, so from_json(to_json()) reproduces the outputs bit for bit.
  nlohmann::json to_json(const std::string& kind) const;
  // Reads to_json(kind)'s fields; throws std::runtime_error "<kind> json: <field>: ..." on bad input.
  static LinearMixture from_json(const nlohmann::json& j, const std::string& kind);

 private:
  Vec attractor_;
  std::vector<MixtureComponent> components_;
  std::vector<Mat> chol_;  // lower Cholesky factors of the covariances
  Vec log_const_;          // log pi_k - sum_i log L_k,ii (the shared -d/2 log 2 pi cancels in h_k)
};

// The JSON readers of the mixture's file fields, for the methods' own extra fields; errors name the path.
namespace mixture_json {
const nlohmann::json& field(const nlohmann::json& j, const std::string& key, const std::string& path,
                            const std::string& kind);
Mat read_square(const nlohmann::json& j, Eigen::Index d, const std::string& path, const std::string& kind);
}  // namespace mixture_json

}  // namespace andp
