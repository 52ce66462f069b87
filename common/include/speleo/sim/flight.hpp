#pragma once
/// @file flight.hpp
/// @brief Scripted flights through waypoints within the paper's limits, and dataset recording.
///
/// Waypoint files (YAML):
/// ```yaml
/// limits:                 # optional; each at most the paper's value (shown)
///   max_speed_xy: 2.0     # m/s
///   max_speed_unknown: 1.0  # m/s, xy, on legs marked `unknown: true` (flying toward unknown space)
///   max_speed_z: 0.25     # m/s
///   max_yaw_rate: 0.5     # rad/s
/// camera_pitch: 0.0       # rad, optional, positive looks down
/// waypoints:
///   - [0, 0, 1]           # x y z (yaw: along the next leg)
///   - [10, 0, 1, 0.5]     # x y z yaw
///   - {x: 10, y: 8, z: 2, yaw: 1.57, unknown: true}
/// ```
/// Each leg is straight with constant velocity and yaw turning at a constant rate (the short way round);
/// its duration is the smallest that keeps xy speed, z speed and yaw rate within the limits.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "speleo/sim/depth_camera.hpp"
#include "speleo/sim/tum_dataset.hpp"

namespace speleo::sim {

struct FlightLimits {
  double max_speed_xy = 2.0;
  double max_speed_unknown = 1.0;
  double max_speed_z = 0.25;
  double max_yaw_rate = 0.5;

  /// @throws std::invalid_argument when a limit is not positive or exceeds the paper's.
  void validate() const;
};

struct Waypoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  std::optional<double> yaw;    ///< nullopt = along the next leg (the last: along the previous one)
  bool toward_unknown = false;  ///< the leg *to* this waypoint is capped at max_speed_unknown
};

struct FlightPlan {
  std::vector<Waypoint> waypoints;
  FlightLimits limits;
  double camera_pitch = 0.0;
};

/// @throws io::ReadError naming the file and the field (e.g. "waypoints[2]: expected 3 or 4 numbers").
[[nodiscard]] FlightPlan read_flight_plan(const std::filesystem::path& path);

/// Camera body poses sampled at @p rate_hz from @p start_time (and one at the final waypoint).
/// @throws std::invalid_argument for fewer than one waypoint, a bad rate or bad limits.
[[nodiscard]] std::vector<StampedPose> plan_trajectory(const FlightPlan& plan, double rate_hz,
                                                       double start_time = 0.0);

struct RecordOptions {
  double depth_scale = 5000.0;  ///< TUM's
  std::string world_spec;       ///< written into camera.yaml
  bool overwrite = false;       ///< replace an existing folder
};

/// Renders each body pose and writes a TUM-layout dataset folder. The folder is built beside @p folder
/// under a temporary name and renamed into place at the end, so a failure leaves nothing behind.
/// @throws std::runtime_error naming the folder (exists and not overwrite, cannot write, ...).
void record_dataset(const std::filesystem::path& folder, const DepthCamera& camera,
                    const std::vector<StampedPose>& body_poses, const RecordOptions& options = {});

}  // namespace speleo::sim
