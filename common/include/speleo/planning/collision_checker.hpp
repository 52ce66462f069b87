#pragma once
/// @file collision_checker.hpp
/// @brief Collision checks of sampled poses and primitives against the local occupancy grid.
///
/// The robot is a sphere of `radius` metres around its position. A pose collides when some voxel whose
/// centre lies within `radius` of the position (distance <= radius) is blocking, or when some such voxel
/// lies outside the local grid (the robot must stay where it has a map). Blocking: occupied voxels always;
/// unknown voxels (never observed, or between the free and occupied thresholds) per UnknownPolicy.
///
/// Unknown policy. `free` (the default) lets the robot fly into space it has not seen: the speed limit
/// toward unknown space (speed_policy.hpp) and the requirement that every plan's stopping primitive be
/// collision-free are then what keeps it safe, as in the paper, which checks only against the environment
/// it knows. `occupied` is the conservative choice: the robot moves only through voxels it has seen free.
///
/// A primitive is checked at its sampled states: at speed v and sample spacing dt every point of the path
/// lies within v dt / 2 of a sample, so choose radius = robot radius + v dt / 2 + half a voxel diagonal.

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "speleo/occupancy/occupancy_grid.hpp"
#include "speleo/planning/motion_primitive.hpp"

namespace speleo::planning {

enum class UnknownPolicy : std::uint8_t { free, occupied };

struct CollisionOptions {
  double radius = 0.5;  ///< metres (0.3 m robot + 0.1 m path sampling + 0.1 m voxel margin)
  UnknownPolicy unknown = UnknownPolicy::free;
  /// @throws std::invalid_argument naming the bad field.
  void validate() const;
};

class CollisionChecker {
 public:
  /// Keeps a reference to @p grid, which must outlive the checker and not move its window meanwhile.
  /// @throws std::invalid_argument when the options are invalid.
  CollisionChecker(const occupancy::OccupancyGrid& grid, const CollisionOptions& options = {});

  [[nodiscard]] const CollisionOptions& options() const { return options_; }
  /// Whether the sphere at @p position is clear (see the file comment).
  [[nodiscard]] bool position_free(const Eigen::Vector3d& position) const;
  /// Index of the first sampled state of @p primitive that collides, or nothing when all are clear.
  [[nodiscard]] std::optional<std::size_t> first_collision(const MotionPrimitive& primitive) const;
  [[nodiscard]] bool primitive_free(const MotionPrimitive& primitive) const {
    return !first_collision(primitive).has_value();
  }
  /// Voxel offsets examined per position (the stencil's size).
  [[nodiscard]] std::size_t stencil_size() const { return stencil_.size(); }

 private:
  [[nodiscard]] bool blocking(float log_odds) const;

  const occupancy::OccupancyGrid* grid_;
  CollisionOptions options_;
  std::vector<occupancy::VoxelKey> stencil_;  // offsets whose centre can lie within radius
};

}  // namespace speleo::planning
