#pragma once
/// @file pinhole_camera.hpp
/// @brief Pinhole depth camera: intrinsics, image size, range limits, back-projection.
///
/// Frames: the *optical* frame has z forward along the optical axis, x right, y down (image u to the
/// right, v down). Depth values are z in that frame, not Euclidean range; min/max range bound z.

#include <string>

#include "speleo/sensors/depth_image.hpp"

namespace speleo::sensors {

struct CameraIntrinsics {
  double fx = 525.0;  ///< focal length, pixels
  double fy = 525.0;
  double cx = 319.5;  ///< principal point, pixels
  double cy = 239.5;
  int width = 640;
  int height = 480;
  double min_range = 0.1;  ///< metres along the optical axis
  double max_range = 10.0;

  /// @throws std::invalid_argument naming the field that is out of range.
  void validate() const;
  /// The same camera at 1/step resolution (intrinsics scaled to match decimate()).
  [[nodiscard]] CameraIntrinsics decimated(int step) const;
  /// Kinect v1 / PCL test frames: fx = fy = 525, cx = 319.5, cy = 239.5 at 640x480.
  [[nodiscard]] static CameraIntrinsics kinect();
};

class PinholeCamera {
 public:
  /// @throws std::invalid_argument when the intrinsics are invalid.
  explicit PinholeCamera(const CameraIntrinsics& intrinsics);

  [[nodiscard]] const CameraIntrinsics& intrinsics() const { return k_; }
  /// Point in the optical frame for pixel (u, v) at depth z.
  [[nodiscard]] Eigen::Vector3f back_project(double u, double v, double z) const;
  /// Pixel of a point in the optical frame (no range or bounds check).
  [[nodiscard]] Eigen::Vector2d project(const Eigen::Vector3d& p) const;
  /// Ray direction for pixel centre (u, v), unit length.
  [[nodiscard]] Eigen::Vector3d ray_direction(double u, double v) const;
  /// Whether z lies in [min_range, max_range].
  [[nodiscard]] bool in_range(double z) const { return z >= k_.min_range && z <= k_.max_range; }

  /// Valid pixels (finite, in range) back-projected into the optical frame.
  /// @throws std::invalid_argument when the image size differs from the intrinsics.
  [[nodiscard]] PointCloud to_points(const DepthImage& image) const;
  /// Organised cloud (NaN for invalid pixels).
  [[nodiscard]] OrganisedCloud to_organised_cloud(const DepthImage& image) const;

 private:
  CameraIntrinsics k_;
};

}  // namespace speleo::sensors
