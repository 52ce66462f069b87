/// @file frame_source.cpp
/// @brief Flight frames (speleo::sim world, trajectory, depth camera) and TUM folder frames.

#include "speleo/robot_agent/frame_source.hpp"

#include <stdexcept>

#include "speleo/sim/depth_camera.hpp"
#include "speleo/sim/flight.hpp"
#include "speleo/sim/ray_scene.hpp"
#include "speleo/sim/tum_dataset.hpp"
#include "speleo/sim/world.hpp"

namespace speleo::robot_agent {

sensors::CameraIntrinsics camera_intrinsics(const CameraSettings& c) {
  sensors::CameraIntrinsics k;
  k.width = c.width;
  k.height = c.height;
  k.fx = 525.0 * c.width / 640.0;
  k.fy = 525.0 * c.height / 480.0;
  k.cx = 319.5 * c.width / 640.0;
  k.cy = 239.5 * c.height / 480.0;
  k.min_range = c.min_range;
  k.max_range = c.max_range;
  k.validate();
  return k;
}

namespace {

class FlightSource final : public FrameSource {
 public:
  FlightSource(const FlightInputOptions& flight, const CameraSettings& camera) {
    sim::WorldLoadOptions wo;
    wo.skip_missing = flight.skip_missing;
    world_ = std::make_unique<sim::World>(sim::load_world(flight.world, wo));
    scene_ = std::make_unique<sim::RayScene>(world_->mesh);
    sim::DepthCameraOptions co;
    co.intrinsics = camera_intrinsics(camera);
    co.noise.enabled = camera.noise;
    co.noise.seed = camera.seed;
    camera_ = std::make_unique<sim::DepthCamera>(*scene_, co);
    poses_ = sim::plan_trajectory(flight.plan, flight.rate_hz);
  }
  [[nodiscard]] const sensors::CameraIntrinsics& intrinsics() const override { return camera_->intrinsics(); }
  [[nodiscard]] std::size_t frame_count() const override { return poses_.size(); }
  [[nodiscard]] bool next(Frame& frame) override {
    if (next_ >= poses_.size()) return false;
    const sim::StampedPose& p = poses_[next_];
    frame.index = next_;
    frame.time_s = p.timestamp - poses_.front().timestamp;
    frame.optical_in_world = sim::DepthCamera::optical_pose(p.pose);
    camera_->render(p.pose, next_, frame.depth);
    ++next_;
    return true;
  }

 private:
  std::unique_ptr<sim::World> world_;
  std::unique_ptr<sim::RayScene> scene_;
  std::unique_ptr<sim::DepthCamera> camera_;
  std::vector<sim::StampedPose> poses_;
  std::size_t next_ = 0;
};

class TumSource final : public FrameSource {
 public:
  explicit TumSource(const TumInputOptions& tum) : rate_hz_(tum.rate_hz) {
    dataset_ = sim::read_tum_dataset(tum.folder);
    for (std::size_t i = 0; i < dataset_.frames.size(); ++i) {
      if (dataset_.frames[i].pose) usable_.push_back(i);
    }
    if (usable_.empty())
      throw std::invalid_argument(tum.folder.string() + ": no depth frame has a ground-truth pose");
  }
  [[nodiscard]] const sensors::CameraIntrinsics& intrinsics() const override { return dataset_.intrinsics; }
  [[nodiscard]] std::size_t frame_count() const override { return usable_.size(); }
  [[nodiscard]] bool next(Frame& frame) override {
    if (next_ >= usable_.size()) return false;
    const sim::TumFrame& f = dataset_.frames[usable_[next_]];
    frame.index = next_;
    frame.time_s = rate_hz_ > 0.0 ? static_cast<double>(next_) / rate_hz_
                                  : f.timestamp - dataset_.frames[usable_.front()].timestamp;
    frame.optical_in_world = *f.pose;
    frame.depth = dataset_.load_depth(usable_[next_]);
    ++next_;
    return true;
  }

 private:
  sim::TumDataset dataset_;
  double rate_hz_ = 0.0;
  std::vector<std::size_t> usable_;
  std::size_t next_ = 0;
};

}  // namespace

std::unique_ptr<FrameSource> make_frame_source(const InputOptions& input, const CameraSettings& camera) {
  if (input.kind == InputKind::kFlight) return std::make_unique<FlightSource>(input.flight, camera);
  if (input.kind == InputKind::kExplore)
    throw std::invalid_argument("an explore input's frames follow the robot's motion (ExploreSource)");
  return std::make_unique<TumSource>(input.tum);
}

}  // namespace speleo::robot_agent
