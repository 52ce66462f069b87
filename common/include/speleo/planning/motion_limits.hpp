#pragma once
/// @file motion_limits.hpp
/// @brief The kinodynamic limits of the paper's robots (§3.2) and the ramp rates primitives use.

namespace speleo::planning {

/// @brief Speed limits from the paper (§3.2) plus the acceleration bounds of the velocity ramps.
///
/// The paper gives the four speed limits; the two acceleration bounds are this implementation's (they shape
/// the ramps between primitives and the stopping primitive; they are not limits the paper states).
struct MotionLimits {
  double max_speed_xy = 2.0;          ///< m/s in the xy plane
  double max_speed_unknown = 1.0;     ///< m/s in xy while moving toward unknown space (see speed_policy.hpp)
  double max_speed_z = 0.25;          ///< |vz|, m/s
  double max_yaw_rate = 0.5;          ///< |yaw rate|, rad/s
  double max_acceleration = 2.0;      ///< peak |d v_body / dt| of a ramp, m/s^2
  double max_yaw_acceleration = 1.0;  ///< peak |d yaw_rate / dt| of a ramp, rad/s^2

  /// @throws std::invalid_argument naming the first bad field (not finite and > 0, or
  /// max_speed_unknown > max_speed_xy).
  void validate() const;
};

}  // namespace speleo::planning
