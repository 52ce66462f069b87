#include "speleo/geometry/pose.hpp"

#include <cmath>
#include <stdexcept>

namespace speleo::geometry {
namespace {

bool all_finite(const Eigen::MatrixXd& m) {
  return m.allFinite();
}

}  // namespace

Pose::Pose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation)
    : rotation_(rotation), translation_(translation) {
  if (!all_finite(rotation) || !all_finite(translation)) {
    throw std::invalid_argument("pose: rotation or translation is not finite");
  }
  const double orthogonality = (rotation * rotation.transpose() - Eigen::Matrix3d::Identity()).norm();
  if (orthogonality > 1e-6 || rotation.determinant() < 0.0) {
    throw std::invalid_argument("pose: rotation matrix is not a proper rotation");
  }
}

Pose Pose::from_wire(const PoseWire& wire) {
  for (float v : wire) {
    if (!std::isfinite(v)) throw std::invalid_argument("pose: wire form holds a non-finite number");
  }
  const Eigen::Vector3d t(wire[0], wire[1], wire[2]);
  const Eigen::Vector3d rv(wire[3], wire[4], wire[5]);
  const double angle = rv.norm();
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  if (angle > 1e-12) r = Eigen::AngleAxisd(angle, rv / angle).toRotationMatrix();
  // Re-orthonormalise: float rounding of the wire form must not fail the rotation check.
  const Eigen::Quaterniond q(r);
  return Pose(q.normalized().toRotationMatrix(), t);
}

Pose Pose::from_xyz_rpy(double x, double y, double z, double roll, double pitch, double yaw) {
  const Eigen::Matrix3d r =
      (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  return Pose(r, Eigen::Vector3d(x, y, z));
}

Pose Pose::from_translation_quaternion(const Eigen::Vector3d& t, const Eigen::Quaterniond& q) {
  if (!std::isfinite(q.norm()) || q.norm() < 1e-12)
    throw std::invalid_argument("pose: degenerate quaternion");
  return Pose(q.normalized().toRotationMatrix(), t);
}

Eigen::Vector3d Pose::rotation_vector() const {
  const Eigen::AngleAxisd aa(rotation_);
  return aa.axis() * aa.angle();
}

PoseWire Pose::to_wire() const {
  const Eigen::Vector3d rv = rotation_vector();
  return {static_cast<float>(translation_.x()), static_cast<float>(translation_.y()),
          static_cast<float>(translation_.z()), static_cast<float>(rv.x()),
          static_cast<float>(rv.y()),           static_cast<float>(rv.z())};
}

Pose Pose::compose(const Pose& other) const {
  Pose out;
  out.rotation_ = rotation_ * other.rotation_;
  out.translation_ = rotation_ * other.translation_ + translation_;
  return out;
}

Pose Pose::inverse() const {
  Pose out;
  out.rotation_ = rotation_.transpose();
  out.translation_ = -(out.rotation_ * translation_);
  return out;
}

Eigen::Matrix4d Pose::matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = rotation_;
  m.topRightCorner<3, 1>() = translation_;
  return m;
}

double Pose::angle_to(const Pose& other) const {
  return Eigen::AngleAxisd(rotation_.transpose() * other.rotation_).angle();
}

}  // namespace speleo::geometry
