#pragma once
/// @file flat_state.hpp
/// @brief The planner's state of a multirotor: position, world velocity, yaw and yaw rate (flat outputs).
///
/// Roll and pitch are not planned: the body frame of a flat state is x forward along the yaw, z up (world
/// z), as the simulator's camera body (speleo/sim/depth_camera.hpp).

#include <Eigen/Core>

#include "speleo/geometry/pose.hpp"

namespace speleo::planning {

struct FlatState {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< metres, world (grid) frame
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< m/s, world frame
  double yaw = 0.0;                                    ///< radians about world z
  double yaw_rate = 0.0;                               ///< rad/s
  double time = 0.0;                                   ///< seconds since the start of the plan

  /// Body pose: position and yaw, no roll or pitch.
  [[nodiscard]] geometry::Pose body_pose() const {
    return geometry::Pose::from_xyz_rpy(position.x(), position.y(), position.z(), 0.0, 0.0, yaw);
  }
  /// Speed in the xy plane.
  [[nodiscard]] double speed_xy() const { return velocity.head<2>().norm(); }
  /// Whether every field is finite.
  [[nodiscard]] bool finite() const {
    return position.allFinite() && velocity.allFinite() && std::isfinite(yaw) && std::isfinite(yaw_rate) &&
           std::isfinite(time);
  }
};

}  // namespace speleo::planning
