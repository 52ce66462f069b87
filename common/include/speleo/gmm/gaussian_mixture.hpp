#pragma once
/// @file gaussian_mixture.hpp
/// @brief Gaussian mixture model with full covariances: the map primitive Speleo sends on the wire.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "speleo/geometry/pose.hpp"

namespace speleo::gmm {

/// One component: weight pi, mean mu, full symmetric covariance Sigma (metres, metres squared).
struct Gaussian {
  float weight = 0.0f;
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  Eigen::Matrix3f cov = Eigen::Matrix3f::Identity();
};

/// @brief A mixture and the number of points it was learned from (its support size).
class GaussianMixture {
 public:
  GaussianMixture() = default;
  GaussianMixture(std::vector<Gaussian> components, std::uint32_t support_size);

  [[nodiscard]] const std::vector<Gaussian>& components() const { return components_; }
  [[nodiscard]] std::vector<Gaussian>& components() { return components_; }
  [[nodiscard]] std::size_t size() const { return components_.size(); }
  [[nodiscard]] bool empty() const { return components_.empty(); }
  [[nodiscard]] std::uint32_t support_size() const { return support_size_; }
  void set_support_size(std::uint32_t n) { support_size_ = n; }

  /// Empty string when the mixture is well formed; otherwise what is wrong (first problem found):
  /// non-finite numbers, a covariance that is not symmetric positive definite, weights that are
  /// negative or do not sum to 1 within @p weight_tolerance.
  [[nodiscard]] std::string validate(double weight_tolerance = 1e-3) const;

  /// log p(x), natural log, evaluated in double precision.
  [[nodiscard]] double log_likelihood(const Eigen::Vector3f& x) const;
  /// Mean of log p(x) over the points (natural log, per point). Empty input gives NaN.
  [[nodiscard]] double mean_log_likelihood(const std::vector<Eigen::Vector3f>& points) const;

  /// @p count points drawn from the mixture (component by weight, then x = mu + L z).
  [[nodiscard]] std::vector<Eigen::Vector3f> sample(std::size_t count, std::mt19937_64& rng) const;

  /// The paper's eq. (1): mu' = R mu + t, Sigma' = R Sigma R^T. Weights and support are unchanged.
  [[nodiscard]] GaussianMixture transformed(const geometry::Pose& transform) const;

  /// Renormalises weights to sum to 1 (no-op on an empty mixture).
  void normalise_weights();

 private:
  std::vector<Gaussian> components_;
  std::uint32_t support_size_ = 0;
};

/// Merge of mixtures weighted by support size: component weights become pi * N_i / sum N, the support
/// is sum N. Inputs must be in one frame (transform them first).
[[nodiscard]] GaussianMixture merge(const std::vector<GaussianMixture>& mixtures);

/// Precomputed evaluation form of a Gaussian: log(pi) - 0.5 log|2 pi Sigma| and the inverse Cholesky factor.
struct GaussianEvaluator {
  Eigen::Vector3d mean;
  Eigen::Matrix3d inv_chol;  ///< L^-1 with Sigma = L L^T, lower triangular
  double log_norm = 0.0;     ///< log(weight) - 1.5 log(2 pi) - log|L|

  explicit GaussianEvaluator(const Gaussian& g);
  /// log(pi N(x; mu, Sigma)).
  [[nodiscard]] double log_weighted_density(const Eigen::Vector3d& x) const {
    const Eigen::Vector3d z = inv_chol.triangularView<Eigen::Lower>() * (x - mean);
    return log_norm - 0.5 * z.squaredNorm();
  }
};

}  // namespace speleo::gmm
