#pragma once
/// @file frustum.hpp
/// @brief A sensor's field of view as a rectangular pyramid (paper §2.1, "Keyframe GMMs").
///
/// The pyramid has its apex at the optical centre and its base rectangle in the plane z = max_range of the
/// optical frame (z forward, x right, y down). The base is spanned by the outer *pixel edges*, not the
/// pixel centres: u in [-0.5, width - 0.5] and v in [-0.5, height - 0.5], so the base corners are
/// ((u - cx) / fx * max_range, (v - cy) / fy * max_range, max_range) for u, v at those edges. min_range is
/// ignored (the near cut-off removes a negligible (min_range / max_range)^3 share of the volume).
/// A principal point off the image centre gives an oblique pyramid; the volume does not change.

#include <array>

#include <Eigen/Core>

#include "speleo/geometry/convex_polyhedron.hpp"
#include "speleo/geometry/pose.hpp"
#include "speleo/sensors/pinhole_camera.hpp"

namespace speleo::sensors {

/// @brief A field-of-view pyramid in the map frame.
class Frustum {
 public:
  /// @param map_from_optical the sensor pose, optical frame -> map frame.
  /// @throws std::invalid_argument when the intrinsics are invalid.
  Frustum(const CameraIntrinsics& intrinsics, const geometry::Pose& map_from_optical);

  [[nodiscard]] const CameraIntrinsics& intrinsics() const { return k_; }
  [[nodiscard]] const geometry::Pose& pose() const { return pose_; }
  /// @brief The apex (optical centre) in the map frame.
  [[nodiscard]] const Eigen::Vector3d& apex() const { return pose_.translation(); }
  /// @brief Base corners in the map frame, pixel edges (u, v) = (lo, lo), (hi, lo), (hi, hi), (lo, hi).
  [[nodiscard]] const std::array<Eigen::Vector3d, 4>& base_corners() const { return corners_; }
  /// @brief Closed form: base area * height / 3 = width * height * max_range^3 / (3 fx fy).
  [[nodiscard]] double volume() const { return volume_; }
  /// @brief The pyramid as a polyhedron in the map frame (5 faces, 5 vertices).
  [[nodiscard]] const geometry::ConvexPolyhedron& polyhedron() const { return solid_; }
  /// @brief Whether @p x (map frame) lies inside or on the pyramid.
  [[nodiscard]] bool contains(const Eigen::Vector3d& x) const {
    return solid_.contains(x, 1e-12 * k_.max_range);
  }
  /// @brief The smallest sphere enclosing the pyramid (exact, from its five vertices), map frame.
  [[nodiscard]] const Eigen::Vector3d& bounding_centre() const { return sphere_centre_; }
  [[nodiscard]] double bounding_radius() const { return sphere_radius_; }
  /// @brief Maps s in [0, 1]^3 to a point of the pyramid, volume-preserving up to the factor volume():
  /// depth fraction cbrt(s.z), then s.x, s.y across the cross-section at that depth. Uniform s in the cube
  /// gives points uniform in the pyramid.
  [[nodiscard]] Eigen::Vector3d point_from_unit_cube(const Eigen::Vector3d& s) const;

 private:
  CameraIntrinsics k_;
  geometry::Pose pose_;
  double x_lo_ = 0.0, x_hi_ = 0.0, y_lo_ = 0.0, y_hi_ = 0.0;  ///< base extent at unit depth, optical frame
  std::array<Eigen::Vector3d, 4> corners_;
  double volume_ = 0.0;
  geometry::ConvexPolyhedron solid_;
  Eigen::Vector3d sphere_centre_ = Eigen::Vector3d::Zero();
  double sphere_radius_ = 0.0;
};

/// @brief Whether the two bounding spheres are apart (then the frusta cannot overlap).
[[nodiscard]] bool bounding_spheres_apart(const Frustum& a, const Frustum& b);
/// @brief Exact volume of a ∩ b (0 when the bounding spheres are apart or the frusta only touch).
[[nodiscard]] double overlap_volume(const Frustum& a, const Frustum& b);
/// @brief overlap_volume(a, b) / a.volume(), clamped to [0, 1]: the share of @p a that @p b sees.
[[nodiscard]] double overlap_fraction(const Frustum& a, const Frustum& b);

}  // namespace speleo::sensors
