#include "speleo/planning/speed_policy.hpp"

#include <cmath>

namespace speleo::planning {
namespace {

constexpr double kEps = 1e-9;

/// 1: unknown or outside (stop, heading into unknown); 2: occupied (stop, not); 0: free (go on).
int classify_key(const occupancy::OccupancyGrid& grid, const occupancy::VoxelKey& key) {
  const auto index = grid.index_of_key(key);
  if (!index) return 1;
  switch (grid.occupancy(*index)) {
    case occupancy::Occupancy::unknown:
      return 1;
    case occupancy::Occupancy::occupied:
      return 2;
    case occupancy::Occupancy::free:
      return 0;
  }
  return 1;
}

}  // namespace

bool heads_into_unknown(const occupancy::OccupancyGrid& grid, const Eigen::Vector3d& position,
                        const Eigen::Vector3d& direction, double lookahead) {
  const double norm = direction.norm();
  if (!(norm > 0.0) || !position.allFinite()) return false;
  const occupancy::Lattice& lattice = grid.lattice();
  const Eigen::Vector3d end_d = position + direction * (lookahead / norm);
  const int first = classify_key(grid, lattice.key(position));
  if (first != 0) return first == 1;
  int verdict = 0;
  const Eigen::Vector3f origin = position.cast<float>();
  const Eigen::Vector3f end = end_d.cast<float>();
  occupancy::traverse_ray(lattice, origin, end, [&](const std::int32_t* k) {
    verdict = classify_key(grid, occupancy::VoxelKey(k[0], k[1], k[2]));
    return verdict == 0;
  });
  if (verdict != 0) return verdict == 1;
  return classify_key(grid, lattice.key(end)) == 1;
}

bool state_respects_unknown_limit(const occupancy::OccupancyGrid& grid, const FlatState& s,
                                  const MotionLimits& limits, double lookahead) {
  if (s.speed_xy() <= limits.max_speed_unknown + kEps) return true;
  return !heads_into_unknown(grid, s.position, s.velocity, lookahead);
}

bool respects_unknown_limit(const occupancy::OccupancyGrid& grid, const MotionPrimitive& primitive,
                            const MotionLimits& limits, double lookahead) {
  if (primitive.is_stopping()) return true;
  for (const FlatState& s : primitive.samples()) {
    if (!state_respects_unknown_limit(grid, s, limits, lookahead)) return false;
  }
  return true;
}

}  // namespace speleo::planning
