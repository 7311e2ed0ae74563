#include "andp/core/gmm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace andp {

namespace {

constexpr double kLog2Pi = 1.8378770664093453;

// k-means++ seeding then Lloyd iterations; returns the labels of the final assignment.
std::vector<int> kmeans(const Mat& z, int K, std::mt19937_64& rng, Mat* centres, const std::string& context) {
  const Eigen::Index n = z.cols();
  centres->resize(z.rows(), K);
  std::uniform_int_distribution<Eigen::Index> pick(0, n - 1);
  centres->col(0) = z.col(pick(rng));
  Vec d2 = (z.colwise() - centres->col(0)).colwise().squaredNorm().transpose();
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  for (int k = 1; k < K; ++k) {
    const double sum = d2.sum();
    if (!(sum > 0))
      throw std::invalid_argument(context + ": the data have fewer distinct samples than the " +
                                  std::to_string(K) + " components");
    double u = unif(rng) * sum;
    Eigen::Index chosen = n - 1;
    for (Eigen::Index t = 0; t < n; ++t) {
      u -= d2[t];
      if (u <= 0 && d2[t] > 0) {
        chosen = t;
        break;
      }
    }
    if (!(d2[chosen] > 0)) {  // round-off at the end of the scan: take the last sample with positive weight
      for (Eigen::Index t = n - 1; t >= 0; --t)
        if (d2[t] > 0) {
          chosen = t;
          break;
        }
    }
    centres->col(k) = z.col(chosen);
    d2 = d2.cwiseMin((z.colwise() - centres->col(k)).colwise().squaredNorm().transpose());
  }
  std::vector<int> label(n, -1);
  for (int iter = 0; iter < 50; ++iter) {
    bool changed = false;
    for (Eigen::Index t = 0; t < n; ++t) {
      Eigen::Index best;
      (centres->colwise() - z.col(t)).colwise().squaredNorm().minCoeff(&best);
      if (label[t] != best) {
        label[t] = static_cast<int>(best);
        changed = true;
      }
    }
    if (!changed) break;
    Mat sum = Mat::Zero(z.rows(), K);
    Vec cnt = Vec::Zero(K);
    for (Eigen::Index t = 0; t < n; ++t) {
      sum.col(label[t]) += z.col(t);
      cnt[label[t]] += 1;
    }
    for (int k = 0; k < K; ++k)
      if (cnt[k] > 0) centres->col(k) = sum.col(k) / cnt[k];  // an empty cluster keeps its centre
  }
  return label;
}

// The k-means partition as a starting GMM.
Gmm gmm_from_kmeans(const Mat& z, int K, const Mat& cov_all, const Mat& reg_eye, std::mt19937_64& rng,
                    const std::string& context) {
  const Eigen::Index D = z.rows(), n = z.cols();
  Mat centres;
  const std::vector<int> label = kmeans(z, K, rng, &centres, context);
  Gmm g;
  g.priors = Vec::Zero(K);
  g.means = centres;
  g.covs.assign(K, Mat::Zero(D, D));
  for (Eigen::Index t = 0; t < n; ++t) {
    const Vec r = z.col(t) - centres.col(label[t]);
    g.covs[label[t]] += r * r.transpose();
    g.priors[label[t]] += 1;
  }
  for (int k = 0; k < K; ++k) {
    if (g.priors[k] >= 2)
      g.covs[k] = g.covs[k] / g.priors[k] + reg_eye;
    else
      g.covs[k] = cov_all / K + reg_eye;  // a (near-)empty cluster starts broad, EM moves it
    g.priors[k] = std::max(g.priors[k], 1.0) / static_cast<double>(n);
  }
  g.priors /= g.priors.sum();
  return g;
}

}  // namespace

void gmm_log_densities(const Gmm& g, const Mat& z, Mat* logp, const std::string& context) {
  const int K = g.num_components();
  const Eigen::Index D = z.rows();
  logp->resize(z.cols(), K);
  for (int k = 0; k < K; ++k) {
    Eigen::LLT<Mat> llt(g.covs[k]);
    if (llt.info() != Eigen::Success)
      throw std::runtime_error(context + ": EM covariance of component " + std::to_string(k) +
                               " is not positive definite");
    const Mat lo = llt.matrixL();
    const double logdet = 2.0 * lo.diagonal().array().log().sum();
    Mat r = z.colwise() - g.means.col(k);
    llt.matrixL().solveInPlace(r);
    logp->col(k) = (-0.5 * (r.colwise().squaredNorm().array() + logdet + D * kLog2Pi)).matrix().transpose();
  }
}

double gmm_responsibilities(const Mat& logp, const Vec& priors, Mat* resp) {
  *resp = logp;
  for (Eigen::Index k = 0; k < resp->cols(); ++k) resp->col(k).array() += std::log(priors[k]);
  double ll = 0;
  for (Eigen::Index t = 0; t < resp->rows(); ++t) {
    const double m = resp->row(t).maxCoeff();
    resp->row(t) = (resp->row(t).array() - m).exp();
    const double s = resp->row(t).sum();
    resp->row(t) /= s;
    ll += m + std::log(s);
  }
  return ll / static_cast<double>(resp->rows());
}

GmmFit fit_gmm(const Mat& z, int K, const EmOptions& options, std::mt19937_64& rng) {
  const Eigen::Index D = z.rows(), n = z.cols();
  if (K < 1 || n < 1) throw std::invalid_argument(options.context + ": a GMM needs K >= 1 and samples");
  const Vec mean_all = z.rowwise().mean();
  const Mat centred_all = z.colwise() - mean_all;
  const Mat cov_all = centred_all * centred_all.transpose() / static_cast<double>(n);
  // Diagonal regularisation: keeps every covariance SPD (collapsed components, samples on a line) without
  // changing well-posed ones.
  const double reg = options.reg_relative * cov_all.trace() / static_cast<double>(D) + options.reg_absolute;
  const Mat reg_eye = reg * Mat::Identity(D, D);

  GmmFit out;
  Gmm& g = out.gmm;
  g = gmm_from_kmeans(z, K, cov_all, reg_eye, rng, options.context);
  Mat logp, resp;
  double prev = -std::numeric_limits<double>::infinity();
  int it = 0;
  bool converged = false;
  for (; it < options.iterations; ++it) {
    gmm_log_densities(g, z, &logp, options.context);
    const double ll = gmm_responsibilities(logp, g.priors, &resp);
    if (ll - prev < 1e-9 * std::max(1.0, std::abs(ll))) {
      out.mean_log_likelihood = ll;
      converged = true;
      break;
    }
    prev = ll;
    const Vec nk = resp.colwise().sum().transpose();
    for (int k = 0; k < K; ++k) {
      if (nk[k] < 1e-8 * static_cast<double>(n)) {
        // A dead component: restart it at the worst-explained sample rather than divide by ~0.
        Eigen::Index worst;
        const Vec best_ll = logp.rowwise().maxCoeff();
        best_ll.minCoeff(&worst);
        g.means.col(k) = z.col(worst);
        g.covs[k] = cov_all / K + reg_eye;
        g.priors[k] = 1.0 / static_cast<double>(n);
        continue;
      }
      g.means.col(k) = z * resp.col(k) / nk[k];
      const Mat r = z.colwise() - g.means.col(k);
      g.covs[k] = (r * resp.col(k).asDiagonal() * r.transpose()) / nk[k] + reg_eye;
      g.priors[k] = nk[k] / static_cast<double>(n);
    }
    g.priors /= g.priors.sum();
  }
  out.iterations = it;
  if (!converged) {  // the last M-step moved the parameters: their own likelihood
    gmm_log_densities(g, z, &logp, options.context);
    out.mean_log_likelihood = gmm_responsibilities(logp, g.priors, &resp);
  }
  return out;
}

GmmFit fit_gmm_best(const Mat& z, int K, int replicates, const EmOptions& options, std::mt19937_64& rng) {
  GmmFit best;
  best.mean_log_likelihood = -std::numeric_limits<double>::infinity();
  for (int r = 0; r < replicates; ++r) {
    GmmFit f = fit_gmm(z, K, options, rng);
    if (f.mean_log_likelihood > best.mean_log_likelihood) best = std::move(f);
  }
  return best;
}

double gmm_bic(double mean_log_likelihood, int K, int D, Eigen::Index n) {
  const double p = (K - 1) + K * D + K * D * (D + 1) / 2.0;
  return -2.0 * mean_log_likelihood * static_cast<double>(n) + p * std::log(static_cast<double>(n));
}

int bic_elbow(const std::vector<double>& bic) {
  const int n = static_cast<int>(bic.size());
  if (n == 0) throw std::invalid_argument("bic_elbow: empty BIC curve");
  if (n <= 2) return n == 1 ? 1 : (bic[1] < bic[0] ? 2 : 1);
  // (a) The point farthest from the chord between the first and last points, in (K, BIC) coordinates.
  const double lx = n - 1, ly = bic[n - 1] - bic[0], ln = std::hypot(lx, ly);
  int line = 1;
  double far = -1;
  for (int i = 0; i < n; ++i) {
    const double vx = i, vy = bic[i] - bic[0];
    const double dist = std::abs(vx * ly - vy * lx) / ln;
    if (dist > far) far = dist, line = i + 1;
  }
  // (b) The largest strict interior peak of the second difference dd (dd[0] = 0, dd[1] = bic[1] - bic[0]).
  std::vector<double> d1(n, 0.0), dd(n, 0.0);
  for (int i = 1; i < n; ++i) d1[i] = bic[i] - bic[i - 1];
  for (int i = 1; i < n; ++i) dd[i] = d1[i] - d1[i - 1];
  int peak = 0;
  for (int i = 1; i + 1 < n; ++i)
    if (dd[i] > dd[i - 1] && dd[i] > dd[i + 1] && (peak == 0 || dd[i] > dd[peak - 1])) peak = i + 1;
  return std::max(line, peak);
}

GmmSelection select_gmm(const Mat& z, int max_components, int replicates, const EmOptions& options,
                        std::mt19937_64& rng) {
  if (max_components < 1 || replicates < 1)
    throw std::invalid_argument(options.context +
                                ": GMM selection needs max_components >= 1 and replicates >= 1");
  std::vector<GmmFit> best_at;
  GmmSelection out;
  for (int K = 1; K <= max_components; ++K) {
    GmmFit best;
    try {
      best = fit_gmm_best(z, K, replicates, options, rng);
    } catch (const std::invalid_argument&) {
      if (K == 1) throw;
      break;  // fewer distinct samples than K: the curve ends here
    }
    out.bic.push_back(gmm_bic(best.mean_log_likelihood, K, static_cast<int>(z.rows()), z.cols()));
    best_at.push_back(std::move(best));
  }
  out.components = bic_elbow(out.bic);
  out.best = std::move(best_at[out.components - 1]);
  return out;
}

}  // namespace andp
