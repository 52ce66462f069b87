#include "speleo/occupancy/gmm_update.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "speleo/occupancy/gmm_sampler.hpp"

namespace speleo::occupancy {

void GmmUpdateOptions::validate() const {
  InsertOptions insert;
  insert.max_range = max_range;
  try {
    insert.validate();
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument("occupancy: GmmUpdateOptions max_range must be > 0, or < 0 for no limit");
  }
}

GmmUpdateStats update_from_gmm(OccupancyGrid& grid, const gmm::GaussianMixture& mixture,
                               const Eigen::Vector3d& sensor_origin, std::mt19937_64& rng,
                               const GmmUpdateOptions& options) {
  options.validate();
  GmmUpdateStats stats;
  std::size_t count = mixture.support_size() > 0 ? mixture.support_size() : options.points_without_support;
  if (options.max_points > 0) count = std::min(count, options.max_points);
  if (mixture.empty() || count == 0) return stats;
  const std::vector<Eigen::Vector3f> points = GmmSampler(mixture).sample(count, rng);
  stats.points_sampled = points.size();
  InsertOptions insert;
  insert.max_range = options.max_range;
  stats.insert = grid.insert_points(sensor_origin.cast<float>(), points, insert);
  return stats;
}

GmmUpdateStats update_from_keyframe(OccupancyGrid& grid, const gmm::KeyframeGmm& keyframe,
                                    const geometry::Pose& to_grid_frame, std::mt19937_64& rng,
                                    const GmmUpdateOptions& options) {
  const gmm::GaussianMixture moved = keyframe.mixture.transformed(to_grid_frame);
  const Eigen::Vector3d origin = to_grid_frame.apply(keyframe.sensor_pose.translation());
  return update_from_gmm(grid, moved, origin, rng, options);
}

}  // namespace speleo::occupancy
