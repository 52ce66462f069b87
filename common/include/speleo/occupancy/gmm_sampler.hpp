#pragma once
/// @file gmm_sampler.hpp
/// @brief Fast draws from a GaussianMixture for the occupancy reconstruction: the component by Walker's
/// alias table (one 64-bit draw), the standard normals by Marsaglia and Tsang's 128-layer ziggurat, then
/// x = mu + L z with L the covariance's Cholesky factor (in double, as GaussianMixture::sample).
///
/// The same distribution as GaussianMixture::sample (a different, about five times cheaper, stream of
/// numbers from the same engine); tested against closed-form moments and the normal CDF.

#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "speleo/gmm/gaussian_mixture.hpp"

namespace speleo::occupancy {

/// One standard normal variate (ziggurat; the tail beyond 3.44262 by Marsaglia's exact method).
[[nodiscard]] double standard_normal(std::mt19937_64& rng);

/// @brief Prepared tables of one mixture (see the file comment).
class GmmSampler {
 public:
  /// @throws std::invalid_argument when the mixture is empty, a weight is negative or not finite, the
  /// weights sum to 0, or a covariance is not positive definite.
  explicit GmmSampler(const gmm::GaussianMixture& mixture);

  [[nodiscard]] Eigen::Vector3f draw(std::mt19937_64& rng) const;
  /// @p count draws appended to @p out: the same points, and @p rng left in the same state, as @p count
  /// calls of draw (the numbers come through a detail::Mt64Stream).
  void sample(std::size_t count, std::mt19937_64& rng, std::vector<Eigen::Vector3f>& out) const;
  [[nodiscard]] std::vector<Eigen::Vector3f> sample(std::size_t count, std::mt19937_64& rng) const;

 private:
  template <class Engine>
  [[nodiscard]] Eigen::Vector3f draw_from(Engine& rng) const;

  struct Component {
    Eigen::Vector3d mean;
    Eigen::Matrix3d factor;  // lower Cholesky factor
  };
  std::vector<Component> components_;
  std::vector<std::uint64_t> threshold_;  // keep bin i when the low 32 bits < threshold_[i]
  std::vector<std::uint32_t> alias_;
};

}  // namespace speleo::occupancy
