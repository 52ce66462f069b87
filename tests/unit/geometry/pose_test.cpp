#include "speleo/geometry/pose.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace speleo::geometry {
namespace {

Pose random_pose(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  return Pose::from_xyz_rpy(u(rng), u(rng), u(rng), u(rng), u(rng) / 2.0, u(rng));
}

TEST(Pose, WireFormRoundTripsThroughSixFloats) {
  std::mt19937_64 rng(1);
  for (int i = 0; i < 200; ++i) {
    const Pose p = random_pose(rng);
    const Pose q = Pose::from_wire(p.to_wire());
    EXPECT_LT(p.distance_to(q), 1e-5);
    EXPECT_LT(p.angle_to(q), 1e-5);
  }
}

TEST(Pose, ComposeMatchesMatrixProduct) {
  std::mt19937_64 rng(2);
  for (int i = 0; i < 100; ++i) {
    const Pose a = random_pose(rng);
    const Pose b = random_pose(rng);
    const Eigen::Matrix4d expected = a.matrix() * b.matrix();
    EXPECT_LT((a.compose(b).matrix() - expected).norm(), 1e-12);
  }
}

TEST(Pose, InverseUndoesThePose) {
  std::mt19937_64 rng(3);
  for (int i = 0; i < 100; ++i) {
    const Pose a = random_pose(rng);
    const Eigen::Vector3d x(1.0, -2.0, 0.5);
    EXPECT_LT((a.inverse().apply(a.apply(x)) - x).norm(), 1e-12);
    EXPECT_LT(((a * a.inverse()).matrix() - Eigen::Matrix4d::Identity()).norm(), 1e-12);
  }
}

TEST(Pose, RotationVectorOfAQuarterTurnAboutZ) {
  const Pose p = Pose::from_xyz_rpy(0, 0, 0, 0, 0, M_PI / 2);
  const auto w = p.to_wire();
  EXPECT_NEAR(w[3], 0.0, 1e-7);
  EXPECT_NEAR(w[4], 0.0, 1e-7);
  EXPECT_NEAR(w[5], M_PI / 2, 1e-6);
  EXPECT_LT((p.apply({1, 0, 0}) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
}

TEST(Pose, RejectsNonRotationsAndNaNs) {
  Eigen::Matrix3d scaled = 2.0 * Eigen::Matrix3d::Identity();
  EXPECT_THROW(Pose(scaled, Eigen::Vector3d::Zero()), std::invalid_argument);
  Eigen::Matrix3d reflection = Eigen::Matrix3d::Identity();
  reflection(2, 2) = -1.0;
  EXPECT_THROW(Pose(reflection, Eigen::Vector3d::Zero()), std::invalid_argument);
  EXPECT_THROW((void)Pose::from_wire({0, 0, NAN, 0, 0, 0}), std::invalid_argument);
}

}  // namespace
}  // namespace speleo::geometry
