#include "speleo/sim/triangle_mesh.hpp"

#include <gtest/gtest.h>

#include <numbers>

#include "speleo/sim/primitives.hpp"

namespace speleo::sim {
namespace {

TEST(TriangleMesh, EmptyMeshHasEmptyBounds) {
  TriangleMesh m;
  EXPECT_TRUE(m.empty());
  EXPECT_TRUE(m.bounds().empty());
  EXPECT_EQ(m.bounds().size(), Eigen::Vector3d::Zero());
}

TEST(TriangleMesh, BoundsIgnoreUnusedVertices) {
  TriangleMesh m;
  m.add_triangle({0, 0, 0}, {1, 0, 0}, {0, 2, 3});
  m.add_vertex({100, 100, 100});  // used by no triangle
  const Aabb b = m.bounds();
  EXPECT_EQ(b.min, Eigen::Vector3d(0, 0, 0));
  EXPECT_EQ(b.max, Eigen::Vector3d(1, 2, 3));
  EXPECT_DOUBLE_EQ(m.triangle_area(0), 0.5 * Eigen::Vector3d(1, 0, 0).cross(Eigen::Vector3d(0, 2, 3)).norm());
}

TEST(TriangleMesh, TransformScalesThenRotatesThenTranslates) {
  TriangleMesh m;
  m.add_triangle({1, 0, 0}, {0, 1, 0}, {0, 0, 1});
  const auto pose = geometry::Pose::from_xyz_rpy(10, 20, 30, 0, 0, std::numbers::pi / 2);
  const TriangleMesh t = m.transformed(pose, Eigen::Vector3d(2, 3, 4));
  // (1,0,0) -> scale (2,0,0) -> yaw 90° (0,2,0) -> + (10,20,30)
  EXPECT_NEAR((t.corner(0, 0) - Eigen::Vector3d(10, 22, 30)).norm(), 0.0, 1e-5);
  EXPECT_NEAR((t.corner(0, 1) - Eigen::Vector3d(7, 20, 30)).norm(), 0.0, 1e-5);
  EXPECT_NEAR((t.corner(0, 2) - Eigen::Vector3d(10, 20, 34)).norm(), 0.0, 1e-5);
}

TEST(TriangleMesh, MirroringScaleKeepsNormalsOutward) {
  const TriangleMesh box = make_box({1, 1, 1});
  const TriangleMesh mirrored = box.transformed(geometry::Pose(), Eigen::Vector3d(-1, 1, 1));
  for (std::size_t i = 0; i < mirrored.triangle_count(); ++i) {
    const Eigen::Vector3d c = (mirrored.corner(i, 0) + mirrored.corner(i, 1) + mirrored.corner(i, 2)) / 3.0;
    EXPECT_GT(mirrored.triangle_normal(i).dot(c), 0.0) << "triangle " << i;
  }
}

TEST(TriangleMesh, AppendShiftsIndices) {
  TriangleMesh a = make_box({1, 1, 1});
  const TriangleMesh b = make_box({2, 2, 2}).transformed(geometry::Pose::from_xyz_rpy(5, 0, 0, 0, 0, 0));
  a.append(b);
  EXPECT_EQ(a.triangle_count(), 24u);
  EXPECT_EQ(a.vertex_count(), 16u);
  EXPECT_NO_THROW(a.validate());
  EXPECT_NEAR(a.bounds().max.x(), 6.0, 1e-6);
  EXPECT_NEAR(a.surface_area(), 6.0 + 24.0, 1e-5);
}

TEST(TriangleMesh, ValidateRejectsBadIndexAndNaN) {
  TriangleMesh m;
  m.add_triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  m.triangles.push_back({0, 1, 7});
  EXPECT_THROW(m.validate(), std::invalid_argument);
  m.triangles.pop_back();
  m.vertices[0].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(m.validate(), std::invalid_argument);
}

TEST(Primitives, BoxIsClosedWithOutwardNormals) {
  const TriangleMesh box = make_box({2, 4, 6});
  EXPECT_EQ(box.triangle_count(), 12u);
  EXPECT_NEAR(box.surface_area(), 2 * (8 + 12 + 24), 1e-9);
  for (std::size_t i = 0; i < box.triangle_count(); ++i) {
    const Eigen::Vector3d c = (box.corner(i, 0) + box.corner(i, 1) + box.corner(i, 2)) / 3.0;
    EXPECT_GT(box.triangle_normal(i).dot(c), 0.0) << "triangle " << i;
  }
}

TEST(Primitives, PlaneFacesItsNormal) {
  const TriangleMesh plane = make_plane(Eigen::Vector3d(0, 1, 0), Eigen::Vector2d(4, 2));
  EXPECT_EQ(plane.triangle_count(), 2u);
  EXPECT_NEAR(plane.surface_area(), 8.0, 1e-6);
  for (std::size_t i = 0; i < 2; ++i) EXPECT_NEAR(plane.triangle_normal(i).y(), 1.0, 1e-9);
  EXPECT_NEAR(plane.bounds().size().y(), 0.0, 1e-6);
}

}  // namespace
}  // namespace speleo::sim
