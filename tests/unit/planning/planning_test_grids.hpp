#pragma once
/// @file planning_test_grids.hpp
/// @brief Small synthetic grids for the planning tests, and brute-force classifiers of them.

#include <cmath>
#include <cstdint>
#include <random>

#include <Eigen/Core>

#include "speleo/occupancy/occupancy_grid.hpp"
#include "speleo/planning/collision_checker.hpp"

namespace speleo::planning::test {

inline constexpr float kFree = -1.5f;
inline constexpr float kOccupied = 2.5f;

/// A grid of @p dims voxels of @p resolution centred on @p centre, every voxel unknown.
inline occupancy::OccupancyGrid make_grid(occupancy::GridDims dims, double resolution = 0.1,
                                          const Eigen::Vector3d& centre = Eigen::Vector3d::Zero()) {
  occupancy::OccupancyGridOptions o;
  o.resolution = resolution;
  o.dims = dims;
  o.centre = centre;
  return occupancy::OccupancyGrid(o);
}

/// Sets every voxel whose centre satisfies @p pred to @p value.
template <class Pred>
void fill(occupancy::OccupancyGrid& grid, float value, Pred&& pred) {
  for (std::uint32_t i = 0; i < grid.size(); ++i) {
    if (pred(grid.voxel_centre(i))) grid.set_log_odds(i, value);
  }
}

/// Every voxel random: free with probability p_free, occupied with p_occupied, else unknown.
inline void randomise(occupancy::OccupancyGrid& grid, double p_free, double p_occupied, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::uint32_t i = 0; i < grid.size(); ++i) {
    const double x = u(rng);
    grid.set_log_odds(i, x < p_free ? kFree : (x < p_free + p_occupied ? kOccupied : 0.0f));
  }
}

/// Brute force: every lattice voxel in a generous box around @p p whose centre lies within the radius.
inline bool brute_free(const occupancy::OccupancyGrid& grid, const Eigen::Vector3d& p,
                       const CollisionOptions& o) {
  const occupancy::Lattice& lattice = grid.lattice();
  const int reach = static_cast<int>(std::ceil(o.radius / lattice.resolution())) + 2;
  const occupancy::VoxelKey k0 = lattice.key(p);
  for (int z = -reach; z <= reach; ++z) {
    for (int y = -reach; y <= reach; ++y) {
      for (int x = -reach; x <= reach; ++x) {
        const occupancy::VoxelKey k = k0 + occupancy::VoxelKey(x, y, z);
        if ((lattice.centre(k) - p).norm() > o.radius) continue;
        const auto index = grid.index_of_key(k);
        if (!index) return false;
        const occupancy::Occupancy occ = grid.occupancy(*index);
        if (occ == occupancy::Occupancy::occupied) return false;
        if (occ == occupancy::Occupancy::unknown && o.unknown == UnknownPolicy::occupied) return false;
      }
    }
  }
  return true;
}

}  // namespace speleo::planning::test
