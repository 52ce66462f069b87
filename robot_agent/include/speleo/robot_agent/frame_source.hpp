#pragma once
/// @file frame_source.hpp
/// @brief Depth frames for a robot: rendered along a scripted flight through a simulated world, or read
/// from a TUM RGB-D layout folder. Poses are ground truth in the mission frame (the robot agent moves them
/// into its own map frame).

#include <cstddef>
#include <memory>
#include <optional>

#include "speleo/geometry/pose.hpp"
#include "speleo/robot_agent/robot_options.hpp"
#include "speleo/sensors/depth_image.hpp"
#include "speleo/sensors/pinhole_camera.hpp"

namespace speleo::robot_agent {

/// @brief One depth frame and where it was taken.
struct Frame {
  std::size_t index = 0;
  double time_s = 0.0;              ///< from the first frame (the robot paces itself by it)
  double team_s = 0.0;              ///< explore input: the team time the frame shows (team_clock.hpp)
  geometry::Pose optical_in_world;  ///< optical frame -> mission frame
  sensors::DepthImage depth;
};

/// @brief A sequence of frames, read in order.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// Intrinsics (and range limits) of every frame.
  [[nodiscard]] virtual const sensors::CameraIntrinsics& intrinsics() const = 0;
  [[nodiscard]] virtual std::size_t frame_count() const = 0;
  /// Fills @p frame with the next frame; false once every frame was read.
  [[nodiscard]] virtual bool next(Frame& frame) = 0;
};

/// Kinect's field of view at the configured size (as speleo-sim's default camera).
[[nodiscard]] sensors::CameraIntrinsics camera_intrinsics(const CameraSettings& camera);

/// @brief The source the options describe: loads the world (flights) or the folder (TUM).
/// Not for explore inputs, whose frames follow the robot's motion (explore_source.hpp).
/// @throws io::ReadError / std::invalid_argument naming what is wrong.
[[nodiscard]] std::unique_ptr<FrameSource> make_frame_source(const InputOptions& input,
                                                             const CameraSettings& camera);

}  // namespace speleo::robot_agent
