#pragma once
/// @file gmm_update.hpp
/// @brief The paper's occupancy reconstruction (§2.1): sample support-size points from a GMM and raytrace
/// each to the sensor origin through a local occupancy grid.

#include <cstddef>
#include <random>

#include <Eigen/Core>

#include "speleo/geometry/pose.hpp"
#include "speleo/gmm/gaussian_mixture.hpp"
#include "speleo/gmm/keyframe.hpp"
#include "speleo/occupancy/occupancy_grid.hpp"

namespace speleo::occupancy {

struct GmmUpdateOptions {
  /// At most this many points are sampled (0: no cap); otherwise the mixture's support size.
  std::size_t max_points = 0;
  /// Points sampled when the mixture's support size is 0 (0: such a mixture updates nothing).
  std::size_t points_without_support = 0;
  /// Passed to OccupancyGrid::insert_points (< 0: no limit).
  double max_range = -1.0;
  /// @throws std::invalid_argument naming the bad field.
  void validate() const;
};

struct GmmUpdateStats {
  std::size_t points_sampled = 0;
  InsertStats insert;
};

/// Samples the mixture's support size of points (capped by options; GmmSampler) and inserts them as one batch
/// of rays from @p sensor_origin (OccupancyGrid::insert_points). The mixture and origin are in the grid's
/// frame.
/// @throws std::invalid_argument on bad options or a mixture GmmSampler rejects (a covariance that is not
/// positive definite, a negative weight, weights summing to 0).
[[nodiscard]] GmmUpdateStats update_from_gmm(OccupancyGrid& grid, const gmm::GaussianMixture& mixture,
                                             const Eigen::Vector3d& sensor_origin, std::mt19937_64& rng,
                                             const GmmUpdateOptions& options = {});

/// A (peer's) keyframe: the mixture and its sensor position are first moved by @p to_grid_frame (the
/// keyframe's map frame -> the grid's frame, the paper's eq. 1), then update_from_gmm.
[[nodiscard]] GmmUpdateStats update_from_keyframe(OccupancyGrid& grid, const gmm::KeyframeGmm& keyframe,
                                                  const geometry::Pose& to_grid_frame, std::mt19937_64& rng,
                                                  const GmmUpdateOptions& options = {});

}  // namespace speleo::occupancy
