#pragma once
/// @file em_common.hpp
/// @brief Pieces shared by the fast and the reference EM: seeding and the M-step's moment algebra.

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "speleo/gmm/gaussian_mixture.hpp"

namespace speleo::gmm::detail {

/// Greedy k-means++ (Arthur & Vassilvitskii 2007): first centre uniform; for each next one, @p trials
/// candidates are drawn with probability proportional to the squared distance to the nearest centre so
/// far, and the one that lowers the total squared distance most is kept (trials = 1: plain k-means++).
[[nodiscard]] std::vector<Eigen::Vector3d> kmeans_plus_plus(const std::vector<Eigen::Vector3d>& points, int k,
                                                            int trials, std::mt19937_64& rng);

/// Zeroth, first and second moments of the points a component is responsible for.
struct Moments {
  double n = 0.0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_sq = Eigen::Matrix3d::Zero();  ///< sum of r x x^T (upper triangle used)

  void add(double r, const Eigen::Vector3d& x) {
    n += r;
    sum += r * x;
    sum_sq.noalias() += r * x * x.transpose();
  }
  /// A cell of @p w points with mean @p x and within-cell covariance (diagonal, then xy xz yz).
  void add_cell(double w, const Eigen::Vector3d& x, const Eigen::Vector3d& diag, const Eigen::Vector3d& off) {
    add(w, x);
    Eigen::Matrix3d s;
    s << diag.x(), off.x(), off.y(), off.x(), diag.y(), off.z(), off.y(), off.z(), diag.z();
    sum_sq.noalias() += w * s;
  }
};

/// Gaussian from moments: weight n / total, mean sum / n, covariance sum_sq / n - mu mu^T + reg I.
/// Returns false when n is too small or the covariance is not positive definite.
[[nodiscard]] bool gaussian_from_moments(const Moments& m, double total, double regularisation,
                                         Gaussian& out);

}  // namespace speleo::gmm::detail
