/// @file explore_source.cpp
/// @brief Frames rendered where the exploring robot is.

#include "speleo/robot_agent/explore_source.hpp"

#include <cmath>

namespace speleo::robot_agent {

ExploreSource::ExploreSource(const ExploreInputOptions& explore, const CameraSettings& camera,
                             const geometry::Pose& map_in_mission,
                             std::shared_ptr<const MotionTimeline> motion, TeamClock clock)
    : options_(explore), map_in_mission_(map_in_mission), motion_(std::move(motion)), clock_(clock) {
  sim::WorldLoadOptions wo;
  wo.skip_missing = explore.skip_missing;
  world_ = std::make_unique<sim::World>(sim::load_world(explore.world, wo));
  scene_ = std::make_unique<sim::RayScene>(world_->mesh);
  sim::DepthCameraOptions co;
  co.intrinsics = camera_intrinsics(camera);
  co.noise.enabled = camera.noise;
  co.noise.seed = camera.seed;
  camera_ = std::make_unique<sim::DepthCamera>(*scene_, co);
  count_ = static_cast<std::size_t>(std::floor(explore.duration_s * explore.rate_hz)) + 1;
}

bool ExploreSource::next(Frame& frame) {
  if (next_ >= count_) return false;
  if (next_ == 0) {
    t0_ = clock_.now();
  } else {
    // Behind (the frame loop took longer than a period): skip to the frame due now, so that the grid the
    // robot plans on is built from where it is rather than from a backlog of where it was.
    const auto due = static_cast<std::size_t>(std::floor((clock_.now() - t0_) * options_.rate_hz));
    if (due > next_) {
      skipped_ += std::min(due, count_) - next_;
      next_ = due;
      if (next_ >= count_) return false;
    }
  }
  const double dt = static_cast<double>(next_) / options_.rate_hz;  // team seconds since frame 0
  const planning::FlatState s = motion_->state_at(t0_ + dt);
  const geometry::Pose body_map = geometry::Pose::from_xyz_rpy(s.position.x(), s.position.y(), s.position.z(),
                                                               0.0, options_.camera_pitch, s.yaw);
  const geometry::Pose body_world = map_in_mission_ * body_map;
  frame.index = next_;
  frame.time_s = dt / clock_.scale;
  frame.team_s = t0_ + dt;  // wall seconds after the first frame: the robot paces itself by it
  frame.optical_in_world = sim::DepthCamera::optical_pose(body_world);
  camera_->render(body_world, next_, frame.depth);
  ++next_;
  return true;
}

}  // namespace speleo::robot_agent
