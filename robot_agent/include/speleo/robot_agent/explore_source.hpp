#pragma once
/// @file explore_source.hpp
/// @brief Depth frames of an exploring robot: rendered by the simulator's depth camera at the robot's own
/// pose (its MotionTimeline) every 1 / rate_hz seconds of the team clock, for duration_s seconds from the
/// first frame.

#include <memory>

#include "speleo/robot_agent/frame_source.hpp"
#include "speleo/robot_agent/motion_timeline.hpp"
#include "speleo/robot_agent/team_clock.hpp"
#include "speleo/sim/depth_camera.hpp"
#include "speleo/sim/ray_scene.hpp"
#include "speleo/sim/world.hpp"

namespace speleo::robot_agent {

class ExploreSource final : public FrameSource {
 public:
  /// @p map_in_mission: the robot's start transform (its map frame, where @p motion lives, in the world).
  /// @throws io::ReadError / std::invalid_argument when the world cannot be loaded.
  ExploreSource(const ExploreInputOptions& explore, const CameraSettings& camera,
                const geometry::Pose& map_in_mission, std::shared_ptr<const MotionTimeline> motion,
                TeamClock clock);

  [[nodiscard]] const sensors::CameraIntrinsics& intrinsics() const override { return camera_->intrinsics(); }
  [[nodiscard]] std::size_t frame_count() const override { return count_; }
  /// The frame due next, rendered at the pose the committed motion gives for its due time. Frames whose
  /// time has already passed when it is called are skipped (counted by skipped()).
  [[nodiscard]] bool next(Frame& frame) override;
  [[nodiscard]] std::size_t skipped() const { return skipped_; }

 private:
  ExploreInputOptions options_;
  geometry::Pose map_in_mission_;
  std::shared_ptr<const MotionTimeline> motion_;
  TeamClock clock_;
  std::unique_ptr<sim::World> world_;
  std::unique_ptr<sim::RayScene> scene_;
  std::unique_ptr<sim::DepthCamera> camera_;
  std::size_t count_ = 0;
  std::size_t next_ = 0;
  std::size_t skipped_ = 0;
  double t0_ = 0.0;  ///< team time of frame 0 (set at the first next())
};

}  // namespace speleo::robot_agent
