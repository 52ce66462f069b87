#include "speleo/gmm/detail/em_common.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

#include "speleo/gmm/em_fit.hpp"

namespace speleo::gmm {

void EmOptions::validate() const {
  auto require = [](bool ok, const char* field, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("em options: ") + field + " " + what);
  };
  require(components >= 1 && components <= 65535, "components", "must be in 1..65535");
  require(max_iterations >= 1, "max_iterations", "must be >= 1");
  require(std::isfinite(tolerance) && tolerance >= 0.0, "tolerance", "must be >= 0");
  require(std::isfinite(covariance_regularisation) && covariance_regularisation > 0.0,
          "covariance_regularisation", "must be > 0");
  require(kmeans_iterations >= 0, "kmeans_iterations", "must be >= 0");
  require(block_cells >= 1 && block_cells <= 256, "block_cells", "must be in 1..256");
  require(coarse_iterations >= 0, "coarse_iterations", "must be >= 0");
  require(std::isfinite(truncation_nats) && truncation_nats > 0.0, "truncation_nats", "must be > 0");
  require(std::isfinite(min_component_points) && min_component_points >= 0.0, "min_component_points",
          "must be >= 0");
  require(max_reseeds >= 0, "max_reseeds", "must be >= 0");
  require(std::isfinite(reach_sigmas) && reach_sigmas >= 1.0, "reach_sigmas", "must be >= 1");
  require(std::isfinite(overrelaxation_growth) && overrelaxation_growth >= 1.0, "overrelaxation_growth",
          "must be >= 1");
  require(std::isfinite(overrelaxation_max) && overrelaxation_max >= 1.0 && overrelaxation_max < 10.0,
          "overrelaxation_max", "must be in [1, 10)");
  require(split_merge_moves >= 0, "split_merge_moves", "must be >= 0");
  require(split_merge_first >= 1, "split_merge_first", "must be >= 1");
  require(split_merge_every >= 1, "split_merge_every", "must be >= 1");
  require(split_merge_last >= 0, "split_merge_last", "must be >= 0");
  require(std::isfinite(split_merge_min_gain) && split_merge_min_gain >= 0.0, "split_merge_min_gain",
          "must be >= 0");
  require(seeding_trials >= 1 && seeding_trials <= 64, "seeding_trials", "must be in 1..64");
}

namespace detail {

void check_fit_input(const sensors::PointCloud& points, const EmOptions& options) {
  options.validate();
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      throw std::invalid_argument("fit: point " + std::to_string(i) +
                                  " is not finite (filter invalid points first)");
    }
  }
  if (points.size() < static_cast<std::size_t>(options.components)) {
    throw std::invalid_argument("fit: K = " + std::to_string(options.components) +
                                " exceeds the number of points (" + std::to_string(points.size()) + ")");
  }
}

std::vector<Eigen::Vector3d> kmeans_plus_plus(const std::vector<Eigen::Vector3d>& points, int k, int trials,
                                              std::mt19937_64& rng) {
  std::vector<Eigen::Vector3d> centres;
  centres.reserve(static_cast<std::size_t>(k));
  std::uniform_int_distribution<std::size_t> uniform(0, points.size() - 1);
  centres.push_back(points[uniform(rng)]);
  std::vector<double> d2(points.size());
  double potential = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    potential += d2[i] = (points[i] - centres[0]).squaredNorm();
  }
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> trial_d2(points.size()), best_d2(points.size());
  while (static_cast<int>(centres.size()) < k) {
    double best_potential = std::numeric_limits<double>::infinity();
    std::size_t best_pick = 0;
    for (int t = 0; t < std::max(trials, 1); ++t) {
      std::size_t pick = uniform(rng);  // when every point sits on a centre, duplicates are unavoidable
      if (potential > 0.0) {
        double target = unit(rng) * potential;
        for (pick = 0; pick + 1 < points.size(); ++pick) {
          target -= d2[pick];
          if (target <= 0.0) break;
        }
      }
      double trial_potential = 0.0;
      for (std::size_t i = 0; i < points.size(); ++i) {
        trial_potential += trial_d2[i] = std::min(d2[i], (points[i] - points[pick]).squaredNorm());
      }
      if (trial_potential < best_potential) {
        best_potential = trial_potential, best_pick = pick;
        best_d2.swap(trial_d2);
      }
    }
    centres.push_back(points[best_pick]);
    d2.swap(best_d2);
    potential = best_potential;
  }
  return centres;
}

bool gaussian_from_moments(const Moments& m, double total, double regularisation, Gaussian& out) {
  if (!(m.n > 0.0) || !(total > 0.0)) return false;
  const Eigen::Vector3d mu = m.sum / m.n;
  Eigen::Matrix3d cov = m.sum_sq / m.n - mu * mu.transpose();
  cov = 0.5 * (cov + cov.transpose());
  cov.diagonal().array() += regularisation;
  Eigen::LLT<Eigen::Matrix3d> llt(cov);
  if (llt.info() != Eigen::Success) return false;
  out.weight = static_cast<float>(m.n / total);
  out.mean = mu.cast<float>();
  out.cov = cov.cast<float>();
  return true;
}

}  // namespace detail
}  // namespace speleo::gmm
