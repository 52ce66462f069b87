/// @file trajectory_wire.cpp
/// @brief Committed motions to and from speleo::PlannedTrajectory.

#include "speleo/robot_agent/trajectory_wire.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace speleo::robot_agent {

bool finite_wire_pose(const std::array<float, 6>& pose) {
  for (float v : pose) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

speleo::PlannedTrajectory trajectory_to_wire(const std::vector<planning::FlatState>& states,
                                             std::uint32_t robot_id, std::uint64_t sequence,
                                             const TeamClock& clock) {
  if (states.empty() || states.size() > speleo::MAX_TRAJECTORY_WAYPOINTS)
    throw std::invalid_argument("trajectory: 1.." + std::to_string(speleo::MAX_TRAJECTORY_WAYPOINTS) +
                                " waypoints, got " + std::to_string(states.size()));
  speleo::PlannedTrajectory msg;
  msg.robot_id(robot_id);
  msg.sequence_number(sequence);
  msg.stamp_ns(clock.to_unix_ns(states.front().time));
  for (const planning::FlatState& s : states) {
    speleo::Waypoint w;
    w.pose(s.body_pose().to_wire());
    w.time_from_start_s(static_cast<float>((s.time - states.front().time) / clock.scale));
    msg.waypoints().push_back(w);
  }
  return msg;
}

std::optional<std::vector<planning::TimedPosition>> trajectory_from_wire(const speleo::PlannedTrajectory& msg,
                                                                         const geometry::Pose& to_own_frame,
                                                                         const TeamClock& clock) {
  if (msg.waypoints().empty()) return std::nullopt;
  std::vector<planning::TimedPosition> out;
  out.reserve(msg.waypoints().size());
  const double t0 = clock.from_unix_ns(msg.stamp_ns());
  for (const speleo::Waypoint& w : msg.waypoints()) {
    if (!finite_wire_pose(w.pose()) || !std::isfinite(w.time_from_start_s())) return std::nullopt;
    const double t = t0 + static_cast<double>(w.time_from_start_s()) * clock.scale;
    if (!out.empty() && t < out.back().time) return std::nullopt;
    const geometry::Pose own = to_own_frame * geometry::Pose::from_wire(w.pose());
    out.push_back({t, own.translation()});
  }
  return out;
}

}  // namespace speleo::robot_agent
