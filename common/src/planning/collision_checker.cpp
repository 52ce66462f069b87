#include "speleo/planning/collision_checker.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace speleo::planning {

void CollisionOptions::validate() const {
  if (!(std::isfinite(radius) && radius > 0.0)) {
    throw std::invalid_argument("planning: radius must be finite and > 0, got " + std::to_string(radius));
  }
}

CollisionChecker::CollisionChecker(const occupancy::OccupancyGrid& grid, const CollisionOptions& options)
    : grid_(&grid), options_(options) {
  options_.validate();
  // A position lies somewhere in its voxel: offset d can hold a centre within radius when the nearest
  // point of the voxel-sized box around d's centre is within radius of the position's voxel centre.
  const double res = grid.resolution();
  const int reach = static_cast<int>(std::ceil(options_.radius / res + 0.5));
  const double r2 = options_.radius * options_.radius;
  for (int z = -reach; z <= reach; ++z) {
    for (int y = -reach; y <= reach; ++y) {
      for (int x = -reach; x <= reach; ++x) {
        double d2 = 0.0;
        for (int c : {x, y, z}) {
          const double gap = std::max(0.0, (std::abs(c) - 0.5) * res);
          d2 += gap * gap;
        }
        if (d2 <= r2) stencil_.emplace_back(x, y, z);
      }
    }
  }
}

bool CollisionChecker::blocking(float l) const {
  switch (grid_->classify(l)) {
    case occupancy::Occupancy::occupied:
      return true;
    case occupancy::Occupancy::unknown:
      return options_.unknown == UnknownPolicy::occupied;
    case occupancy::Occupancy::free:
      return false;
  }
  return true;
}

bool CollisionChecker::position_free(const Eigen::Vector3d& p) const {
  if (!p.allFinite()) return false;
  const occupancy::Lattice& lattice = grid_->lattice();
  const occupancy::VoxelKey centre_key = lattice.key(p);
  const occupancy::VoxelKey& offset = grid_->offset();
  const occupancy::GridDims& dims = grid_->dims();
  const std::span<const float> values = grid_->values();
  const double r2 = options_.radius * options_.radius;
  for (const occupancy::VoxelKey& d : stencil_) {
    const occupancy::VoxelKey k = centre_key + d;
    if ((lattice.centre(k) - p).squaredNorm() > r2) continue;
    const occupancy::VoxelKey c = k - offset;
    if (c.x() < 0 || c.y() < 0 || c.z() < 0 || c.x() >= static_cast<std::int32_t>(dims[0]) ||
        c.y() >= static_cast<std::int32_t>(dims[1]) || c.z() >= static_cast<std::int32_t>(dims[2])) {
      return false;
    }
    if (blocking(values[grid_->index(c.x(), c.y(), c.z())])) return false;
  }
  return true;
}

std::optional<std::size_t> CollisionChecker::first_collision(const MotionPrimitive& primitive) const {
  const std::vector<FlatState>& samples = primitive.samples();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!position_free(samples[i].position)) return i;
  }
  return std::nullopt;
}

}  // namespace speleo::planning
