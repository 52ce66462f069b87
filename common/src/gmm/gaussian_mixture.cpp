#include "speleo/gmm/gaussian_mixture.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace speleo::gmm {
namespace {

constexpr double kLog2Pi = 1.8378770664093454835606594728112;

double log_sum_exp(const std::vector<double>& terms) {
  const double m = *std::max_element(terms.begin(), terms.end());
  if (!std::isfinite(m)) return m;
  double s = 0.0;
  for (double t : terms) s += std::exp(t - m);
  return m + std::log(s);
}

}  // namespace

GaussianMixture::GaussianMixture(std::vector<Gaussian> components, std::uint32_t support_size)
    : components_(std::move(components)), support_size_(support_size) {}

std::string GaussianMixture::validate(double weight_tolerance) const {
  double sum = 0.0;
  for (std::size_t i = 0; i < components_.size(); ++i) {
    const Gaussian& g = components_[i];
    const std::string at = "component " + std::to_string(i) + ": ";
    if (!std::isfinite(g.weight) || !g.mean.allFinite() || !g.cov.allFinite())
      return at + "non-finite number";
    if (g.weight < 0.0f) return at + "negative weight";
    if ((g.cov - g.cov.transpose()).cwiseAbs().maxCoeff() >
        1e-5f * std::max(1.0f, g.cov.cwiseAbs().maxCoeff())) {
      return at + "covariance is not symmetric";
    }
    Eigen::LLT<Eigen::Matrix3d> llt(g.cov.cast<double>());
    if (llt.info() != Eigen::Success || llt.matrixL().toDenseMatrix().diagonal().minCoeff() <= 0.0) {
      return at + "covariance is not positive definite";
    }
    sum += g.weight;
  }
  if (!components_.empty() && std::abs(sum - 1.0) > weight_tolerance) {
    return "weights sum to " + std::to_string(sum) + ", not 1";
  }
  return {};
}

GaussianEvaluator::GaussianEvaluator(const Gaussian& g) : mean(g.mean.cast<double>()) {
  Eigen::LLT<Eigen::Matrix3d> llt(g.cov.cast<double>());
  if (llt.info() != Eigen::Success)
    throw std::invalid_argument("gaussian: covariance is not positive definite");
  const Eigen::Matrix3d l = llt.matrixL();
  inv_chol = l.triangularView<Eigen::Lower>().solve(Eigen::Matrix3d::Identity());
  const double log_det_l = std::log(l(0, 0)) + std::log(l(1, 1)) + std::log(l(2, 2));
  log_norm = std::log(static_cast<double>(g.weight)) - 1.5 * kLog2Pi - log_det_l;
}

double GaussianMixture::log_likelihood(const Eigen::Vector3f& x) const {
  if (components_.empty()) return -std::numeric_limits<double>::infinity();
  std::vector<double> terms;
  terms.reserve(components_.size());
  const Eigen::Vector3d xd = x.cast<double>();
  for (const Gaussian& g : components_) terms.push_back(GaussianEvaluator(g).log_weighted_density(xd));
  return log_sum_exp(terms);
}

double GaussianMixture::mean_log_likelihood(const std::vector<Eigen::Vector3f>& points) const {
  if (points.empty() || components_.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::vector<GaussianEvaluator> evals;
  evals.reserve(components_.size());
  for (const Gaussian& g : components_) evals.emplace_back(g);
  std::vector<double> terms(evals.size());
  double total = 0.0;
  for (const auto& p : points) {
    const Eigen::Vector3d x = p.cast<double>();
    for (std::size_t k = 0; k < evals.size(); ++k) terms[k] = evals[k].log_weighted_density(x);
    total += log_sum_exp(terms);
  }
  return total / static_cast<double>(points.size());
}

std::vector<Eigen::Vector3f> GaussianMixture::sample(std::size_t count, std::mt19937_64& rng) const {
  std::vector<Eigen::Vector3f> out;
  if (components_.empty() || count == 0) return out;
  std::vector<double> weights;
  std::vector<Eigen::Matrix3d> factors;
  for (const Gaussian& g : components_) {
    weights.push_back(g.weight);
    Eigen::LLT<Eigen::Matrix3d> llt(g.cov.cast<double>());
    if (llt.info() != Eigen::Success)
      throw std::invalid_argument("sample: covariance is not positive definite");
    factors.push_back(llt.matrixL());
  }
  std::discrete_distribution<std::size_t> pick(weights.begin(), weights.end());
  std::normal_distribution<double> normal(0.0, 1.0);
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t k = pick(rng);
    const Eigen::Vector3d z(normal(rng), normal(rng), normal(rng));
    out.push_back((components_[k].mean.cast<double>() + factors[k] * z).cast<float>());
  }
  return out;
}

GaussianMixture GaussianMixture::transformed(const geometry::Pose& transform) const {
  const Eigen::Matrix3d r = transform.rotation();
  const Eigen::Vector3d t = transform.translation();
  GaussianMixture out = *this;
  for (Gaussian& g : out.components_) {
    g.mean = (r * g.mean.cast<double>() + t).cast<float>();
    const Eigen::Matrix3d c = r * g.cov.cast<double>() * r.transpose();
    g.cov = (0.5 * (c + c.transpose())).cast<float>();  // keep exactly symmetric after float rounding
  }
  return out;
}

void GaussianMixture::normalise_weights() {
  double sum = 0.0;
  for (const Gaussian& g : components_) sum += g.weight;
  if (sum <= 0.0) return;
  for (Gaussian& g : components_) g.weight = static_cast<float>(g.weight / sum);
}

GaussianMixture merge(const std::vector<GaussianMixture>& mixtures) {
  std::uint64_t total = 0;
  for (const auto& m : mixtures) total += m.support_size();
  std::vector<Gaussian> components;
  for (const auto& m : mixtures) {
    // With no support at all, every mixture counts equally.
    const double share = total > 0 ? static_cast<double>(m.support_size()) / static_cast<double>(total)
                                   : 1.0 / static_cast<double>(mixtures.size());
    for (Gaussian g : m.components()) {
      g.weight = static_cast<float>(g.weight * share);
      components.push_back(g);
    }
  }
  if (total > std::numeric_limits<std::uint32_t>::max())
    throw std::overflow_error("merge: support size overflows uint32");
  GaussianMixture out(std::move(components), static_cast<std::uint32_t>(total));
  return out;
}

}  // namespace speleo::gmm
