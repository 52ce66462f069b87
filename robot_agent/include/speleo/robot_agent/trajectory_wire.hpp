#pragma once
/// @file trajectory_wire.hpp
/// @brief A robot's committed motion to and from its wire form (speleo::PlannedTrajectory), without DDS
/// entities: what TrajectoryExchange (trajectory_exchange.hpp) publishes and what it keeps of a peer's.
///
/// Wire form: `stamp_ns` is the unix time of the first waypoint, each waypoint's `time_from_start_s` the
/// wall seconds after it (team seconds / time_scale), `pose` the body pose (position and yaw) in the
/// publisher's map frame, as floats. A receiver turns the times back into team time with its TeamClock and
/// moves the positions into its own map frame with T_ij.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "speleo/geometry/pose.hpp"
#include "speleo/idl/speleo.h"
#include "speleo/planning/flat_state.hpp"
#include "speleo/planning/inter_robot.hpp"
#include "speleo/robot_agent/team_clock.hpp"

namespace speleo::robot_agent {

/// True when every value of a wire pose (odometry's or a waypoint's: position and rotation vector) is finite.
[[nodiscard]] bool finite_wire_pose(const std::array<float, 6>& pose);

/// @p states (team-clock times ascending, own map frame) as robot @p robot_id's trajectory number
/// @p sequence. @throws std::invalid_argument unless 1..MAX_TRAJECTORY_WAYPOINTS states.
[[nodiscard]] speleo::PlannedTrajectory trajectory_to_wire(const std::vector<planning::FlatState>& states,
                                                           std::uint32_t robot_id, std::uint64_t sequence,
                                                           const TeamClock& clock);

/// A peer's trajectory as team-clock timed positions in the receiver's map frame (@p to_own_frame: T_ij);
/// nothing when it is empty, holds a non-finite pose or time, or its times go backwards.
[[nodiscard]] std::optional<std::vector<planning::TimedPosition>> trajectory_from_wire(
    const speleo::PlannedTrajectory& msg, const geometry::Pose& to_own_frame, const TeamClock& clock);

}  // namespace speleo::robot_agent
