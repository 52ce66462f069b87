#pragma once
/// @file speed_policy.hpp
/// @brief The paper's "at most 1 m/s toward unknown space": where a state is heading, and whether a
/// primitive keeps to the slower limit whenever it heads into unknown space.
///
/// A state heads into unknown space when the segment from its position along its velocity direction, of
/// length `lookahead`, meets a voxel that is unknown (never observed, or between the free and occupied
/// thresholds) or lies outside the local grid before it meets an occupied voxel. The start voxel counts.
/// A state at rest heads nowhere. The look-ahead should cover the stopping distance at full speed plus the
/// robot's radius (at the default limits a stop from 2 m/s takes 1.5 m).
///
/// Stopping primitives only slow down and are exempt: they are the safety fallback.

#include <Eigen/Core>

#include "speleo/occupancy/occupancy_grid.hpp"
#include "speleo/planning/motion_limits.hpp"
#include "speleo/planning/motion_primitive.hpp"

namespace speleo::planning {

/// Whether the segment from @p position along @p direction (any non-zero length) for @p lookahead metres
/// meets an unknown or outside voxel before an occupied one (see the file comment).
[[nodiscard]] bool heads_into_unknown(const occupancy::OccupancyGrid& grid, const Eigen::Vector3d& position,
                                      const Eigen::Vector3d& direction, double lookahead);

/// Whether the state at @p s may move at its speed: its xy speed is within max_speed_unknown, or it does
/// not head into unknown space.
[[nodiscard]] bool state_respects_unknown_limit(const occupancy::OccupancyGrid& grid, const FlatState& s,
                                                const MotionLimits& limits, double lookahead);

/// Whether every sampled state of @p primitive respects the limit (stopping primitives always do).
[[nodiscard]] bool respects_unknown_limit(const occupancy::OccupancyGrid& grid,
                                          const MotionPrimitive& primitive, const MotionLimits& limits,
                                          double lookahead);

}  // namespace speleo::planning
