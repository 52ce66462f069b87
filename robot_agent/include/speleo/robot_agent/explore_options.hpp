#pragma once
/// @file explore_options.hpp
/// @brief The `explore` input of speleo-robot: the robot flies by itself through a simulated world,
/// following its own plans (explorer_loop.hpp), and renders depth frames where it is.
///
/// ```yaml
/// input:
///   kind: explore
///   world: procedural:seed=7     # any speleo::sim::load_world spec
///   skip_missing: false
///   start: [x, y, z, yaw]        # where it starts hovering, mission frame (metres, radians)
///   rate_hz: 10                  # depth frames per second of simulated time
///   camera_pitch: 0.0            # rad, positive looks down
///   duration_s: 60               # simulated seconds of exploring; then it stops and its input is done
///   time_scale: 1.0              # simulated seconds per wall second (< 1: slow motion, for slow machines)
///   coverage_log:                # optional (speleo-bench explore --mode dds): which voxels of a
///   ground-truth
///     origin: [x, y, z]          #   lattice (mission frame) the robot's own rays observed, per frame, and
///     its size: [nx, ny, nz]         #   map bytes sent and received at 1 Hz (coverage_recorder.hpp)
///     resolution: 0.25
///     point_stride: 4            #   every 4th valid point of a frame is a ray (the fast mode's
///     pixel_stride^2)
/// planner: {...}                 # speleo/planning/planner_yaml.hpp (optional: the defaults)
/// ```
///
/// Clock. The team clock is simulated time: unix time in seconds times `time_scale` (one machine, one
/// clock). Every robot of a mission must use the same time_scale, or their shared trajectories disagree.

#include <array>
#include <filesystem>
#include <optional>
#include <string>

#include "speleo/explore/coverage_log_yaml.hpp"

namespace speleo::io::yaml {
class Fields;
}  // namespace speleo::io::yaml

namespace speleo::robot_agent {

struct ExploreInputOptions {
  std::string world = "procedural:seed=7";
  bool skip_missing = false;
  std::array<double, 4> start = {0.0, 0.0, 0.0, 0.0};  ///< x, y, z, yaw in the mission frame
  double rate_hz = 10.0;
  double camera_pitch = 0.0;
  double duration_s = 60.0;
  double time_scale = 1.0;
  std::optional<explore::CoverageLogOptions> coverage_log;
};

/// Reads an `input:` mapping of kind explore (relative world paths against @p base).
/// @throws io::ReadError naming the file and the field.
[[nodiscard]] ExploreInputOptions read_explore_input(const io::yaml::Fields& input,
                                                     const std::filesystem::path& base);

}  // namespace speleo::robot_agent
