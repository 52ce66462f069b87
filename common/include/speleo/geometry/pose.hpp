#pragma once
/// @file pose.hpp
/// @brief Rigid transform in SE(3) with the paper's 6-float wire form.

#include <array>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace speleo::geometry {

/// The paper's wire form of a pose: translation (x, y, z) then rotation vector (axis * angle, radians).
using PoseWire = std::array<float, 6>;

/// @brief A rigid transform x_parent = R * x_child + t.
class Pose {
 public:
  Pose() = default;  ///< identity
  /// @throws std::invalid_argument when @p rotation is not a rotation matrix (within 1e-6) or has NaNs.
  Pose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation);

  /// From translation + rotation vector (the wire form). @throws std::invalid_argument on NaN/inf.
  [[nodiscard]] static Pose from_wire(const PoseWire& wire);
  /// From position and roll-pitch-yaw (radians, R = Rz(yaw) * Ry(pitch) * Rx(roll)).
  [[nodiscard]] static Pose from_xyz_rpy(double x, double y, double z, double roll, double pitch, double yaw);
  /// From position and a (not necessarily normalised) quaternion.
  [[nodiscard]] static Pose from_translation_quaternion(const Eigen::Vector3d& t,
                                                        const Eigen::Quaterniond& q);

  [[nodiscard]] PoseWire to_wire() const;
  /// Rotation vector (axis * angle, angle in [0, pi]).
  [[nodiscard]] Eigen::Vector3d rotation_vector() const;
  [[nodiscard]] Eigen::Quaterniond quaternion() const { return Eigen::Quaterniond(rotation_); }

  /// this ∘ other: first @p other, then this.
  [[nodiscard]] Pose compose(const Pose& other) const;
  [[nodiscard]] Pose inverse() const;
  [[nodiscard]] Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return rotation_ * p + translation_; }
  [[nodiscard]] Eigen::Matrix4d matrix() const;

  [[nodiscard]] const Eigen::Matrix3d& rotation() const { return rotation_; }
  [[nodiscard]] const Eigen::Vector3d& translation() const { return translation_; }

  /// Rotation angle between the two poses' rotations (radians) and translation distance.
  [[nodiscard]] double angle_to(const Pose& other) const;
  [[nodiscard]] double distance_to(const Pose& other) const {
    return (translation_ - other.translation_).norm();
  }

 private:
  Eigen::Matrix3d rotation_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation_ = Eigen::Vector3d::Zero();
};

[[nodiscard]] inline Pose operator*(const Pose& a, const Pose& b) {
  return a.compose(b);
}

}  // namespace speleo::geometry
