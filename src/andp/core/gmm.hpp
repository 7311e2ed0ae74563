#pragma once
// Gaussian mixture models fitted by EM, and the choice of their number of components: the one GMM of the
// learner, used by the SEDS baseline (over [x; xdot]) and the LPV-DS baseline (over x).
//
// fit_gmm: k-means++ seeding and Lloyd iterations, then EM for full covariances, each regularised on the
// diagonal; a component that loses all its mass restarts at the worst-explained sample.
// select_gmm: the model-order selection of the LPV-DS code (nbfigueroa/phys-gmm, fit_gmm_bic): for K = 1..
// max_components the best of `replicates` EM fits by likelihood, its BIC, and K at the elbow of the BIC
// curve: the larger of (a) the K farthest from the chord between the curve's first and last points and (b)
// the K of the largest peak of the curve's second difference.
// Samples are columns (D x N); everything is deterministic given the generator.
#include <random>
#include <string>
#include <vector>

#include "andp/core/types.hpp"

namespace andp {

struct Gmm {
  Vec priors;             // K, sum to 1
  Mat means;              // D x K
  std::vector<Mat> covs;  // K of D x D, symmetric positive definite
  int num_components() const { return static_cast<int>(priors.size()); }
};

struct EmOptions {
  int iterations = 100;  // at most; stops earlier when the mean log-likelihood gains < 1e-9 (relative)
  // Diagonal regularisation of every covariance: relative x trace(data covariance) / D + absolute.
  double reg_relative = 1e-6;
  double reg_absolute = 1e-12;
  std::string context = "gmm";  // prefix of error messages ("seds fit", "lpvds fit")
};

struct GmmFit {
  Gmm gmm;
  double mean_log_likelihood = 0;  // per sample, of the returned parameters
  int iterations = 0;              // EM iterations run
};

// One EM fit with K components. Throws std::invalid_argument when the data have fewer distinct samples than
// K, std::runtime_error when a covariance stops being positive definite.
GmmFit fit_gmm(const Mat& z, int K, const EmOptions& options, std::mt19937_64& rng);

// The best of `replicates` fit_gmm runs by likelihood (the first on ties).
GmmFit fit_gmm_best(const Mat& z, int K, int replicates, const EmOptions& options, std::mt19937_64& rng);

// log N(z_t | mu_k, Sigma_k) into logp (N x K).
void gmm_log_densities(const Gmm& g, const Mat& z, Mat* logp, const std::string& context = "gmm");
// Responsibilities (N x K, rows sum to 1) from log-densities and priors; returns the mean log-likelihood.
double gmm_responsibilities(const Mat& logp, const Vec& priors, Mat* resp);

// BIC = -2 log L + p ln N with p = (K - 1) + K D + K D (D + 1) / 2 free parameters (full covariances).
double gmm_bic(double mean_log_likelihood, int K, int D, Eigen::Index n);

struct GmmSelection {
  GmmFit best;              // the best-likelihood fit at the chosen K
  int components = 0;       // the chosen K
  std::vector<double> bic;  // BIC for K = 1..max_components tried (fewer if the data ran out of samples)
};

// Model-order selection (see the header comment). K stops below max_components where the data have too few
// distinct samples for more. Throws std::invalid_argument for max_components < 1 or replicates < 1.
GmmSelection select_gmm(const Mat& z, int max_components, int replicates, const EmOptions& options,
                        std::mt19937_64& rng);
// The elbow rule alone on a BIC curve (bic[0] is K = 1); returns K.
int bic_elbow(const std::vector<double>& bic);

}  // namespace andp
