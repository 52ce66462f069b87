#pragma once
/// @file depth_camera.hpp
/// @brief A simulated depth camera: Embree ray casting, range limits, range-dependent noise, dropouts.
///
/// Frames. The pose given to render() is the camera *body* in the world, x forward, y left, z up
/// (ROS REP-103; roll-pitch-yaw as geometry::Pose::from_xyz_rpy). The image is taken in the *optical*
/// frame of sensors/pinhole_camera.hpp (z forward, x right, y down), fixed to the body by
///   R_body_optical = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]
/// (columns: optical x = body -y, optical y = body -z, optical z = body x), no offset. So with the
/// identity body pose the camera looks along world +x with image right = world -y, image down = world -z.
/// Pixel (u, v) is sampled at its centre (u, v) (integers), matching PinholeCamera::back_project().
///
/// Depth is z in the optical frame (not range along the ray). A pixel has no return (0) when the ray hits
/// nothing with z <= max_range, or the hit is nearer than min_range. With noise on, also: the hit is
/// more oblique than max_incidence (angle between ray and surface normal), a random dropout, and
/// Gaussian noise of sigma = sigma_coefficient · z^2 (+ sigma_floor) is added, drawn from a counter-based
/// generator seeded by (seed, frame, pixel), so a frame is reproducible.

#include <cstdint>

#include <Eigen/Core>

#include "speleo/geometry/pose.hpp"
#include "speleo/sensors/depth_image.hpp"
#include "speleo/sensors/pinhole_camera.hpp"
#include "speleo/sim/ray_scene.hpp"

namespace speleo::sim {

struct DepthNoiseOptions {
  bool enabled = false;
  double sigma_coefficient = 0.0015;   ///< sigma(z) = k z^2 (m): Kinect-like, 2.4 cm at 4 m
  double sigma_floor = 0.001;          ///< metres added to sigma
  double max_incidence_deg = 78.0;     ///< more grazing hits return nothing
  double dropout_probability = 0.005;  ///< random pixels with no return
  std::uint64_t seed = 1;

  /// @throws std::invalid_argument naming the field.
  void validate() const;
};

struct DepthCameraOptions {
  sensors::CameraIntrinsics intrinsics = sensors::CameraIntrinsics::kinect().decimated(2);  ///< 320x240
  DepthNoiseOptions noise;
};

class DepthCamera {
 public:
  /// @throws std::invalid_argument when intrinsics or noise options are invalid.
  DepthCamera(const RayScene& scene, const DepthCameraOptions& options);

  /// Renders one frame from the camera body pose @p body_in_world; @p frame selects the noise draw.
  [[nodiscard]] sensors::DepthImage render(const geometry::Pose& body_in_world,
                                           std::uint64_t frame = 0) const;
  /// Renders into @p out (reusing its storage).
  void render(const geometry::Pose& body_in_world, std::uint64_t frame, sensors::DepthImage& out) const;

  [[nodiscard]] const DepthCameraOptions& options() const { return options_; }
  [[nodiscard]] const sensors::CameraIntrinsics& intrinsics() const { return options_.intrinsics; }

  /// R_body_optical (see the file comment).
  [[nodiscard]] static Eigen::Matrix3d body_from_optical();
  /// Pose of the optical frame in the world for a body pose.
  [[nodiscard]] static geometry::Pose optical_pose(const geometry::Pose& body_in_world);
  /// Inverse of optical_pose().
  [[nodiscard]] static geometry::Pose body_pose(const geometry::Pose& optical_in_world);

 private:
  const RayScene* scene_;
  DepthCameraOptions options_;
  double cos_max_incidence_ = 0.0;
};

}  // namespace speleo::sim
