#include "speleo/sim/ground_truth.hpp"

#include <gtest/gtest.h>

#include <random>

#include "speleo/sim/primitives.hpp"
#include "speleo/sim/procedural_cave.hpp"

namespace speleo::sim {
namespace {

/// Independent oracle: clip the triangle by the box's six planes (Sutherland–Hodgman); they overlap
/// when something is left.
bool clip_oracle(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, std::vector<Eigen::Vector3d> poly) {
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      auto inside = [&](const Eigen::Vector3d& p) {
        return side == 0 ? p[axis] >= lo[axis] : p[axis] <= hi[axis];
      };
      const double plane = side == 0 ? lo[axis] : hi[axis];
      std::vector<Eigen::Vector3d> out;
      for (std::size_t i = 0; i < poly.size(); ++i) {
        const Eigen::Vector3d& a = poly[i];
        const Eigen::Vector3d& b = poly[(i + 1) % poly.size()];
        if (inside(a)) out.push_back(a);
        if (inside(a) != inside(b)) out.push_back(a + (b - a) * ((plane - a[axis]) / (b[axis] - a[axis])));
      }
      poly = std::move(out);
      if (poly.empty()) return false;
    }
  }
  return true;
}

TEST(GroundTruth, TriangleBoxOverlapAgreesWithClipping) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  int overlaps = 0;
  for (int n = 0; n < 20000; ++n) {
    const Eigen::Vector3d lo(-0.5, -0.3, -0.7), hi(0.5, 0.3, 0.7);
    const Eigen::Vector3d a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng));
    const bool expected = clip_oracle(lo, hi, {a, b, c});
    ASSERT_EQ(triangle_box_overlap(lo, hi, a, b, c), expected) << "case " << n;
    overlaps += expected ? 1 : 0;
  }
  EXPECT_GT(overlaps, 2000);
  EXPECT_LT(overlaps, 18000);
}

TEST(GroundTruth, OccupiedVoxelKeysMatchABruteForceOracleOnTheZeroAnchoredLattice) {
  const TriangleMesh sphere =
      make_sphere(0.7, 10).transformed(geometry::Pose::from_xyz_rpy(-0.31, 0.2, 0.13, 0.3, 0.2, 0.1));
  const double res = 0.15;
  const auto keys = occupied_voxel_keys(sphere, res);
  std::vector<Eigen::Vector3i> expected;
  for (int k = -8; k <= 8; ++k)
    for (int j = -8; j <= 8; ++j)
      for (int i = -8; i <= 8; ++i) {
        const Eigen::Vector3d lo = Eigen::Vector3d(i, j, k) * res;
        const Eigen::Vector3d hi = lo + Eigen::Vector3d::Constant(res);
        bool hit = false;
        for (std::size_t t = 0; t < sphere.triangle_count() && !hit; ++t)
          hit = clip_oracle(lo, hi, {sphere.corner(t, 0), sphere.corner(t, 1), sphere.corner(t, 2)});
        if (hit) expected.emplace_back(i, j, k);  // loops run z, y, x: already in (z, y, x) order
      }
  ASSERT_GT(expected.size(), 50u);
  ASSERT_EQ(keys.size(), expected.size());
  for (std::size_t n = 0; n < keys.size(); ++n) EXPECT_EQ(keys[n], expected[n]) << n;
  EXPECT_THROW((void)occupied_voxel_keys(sphere, 0.0), std::invalid_argument);
}

TEST(GroundTruth, OccupiedVoxelsMatchABruteForceOracle) {
  const TriangleMesh sphere =
      make_sphere(1.0, 12).transformed(geometry::Pose::from_xyz_rpy(0.1, 0.2, 0.3, 0.3, 0.2, 0.1));
  const VoxelGrid g = occupied_voxels(sphere, 0.2);
  std::size_t occupied = 0;
  for (int k = 0; k < g.size.z(); ++k)
    for (int j = 0; j < g.size.y(); ++j)
      for (int i = 0; i < g.size.x(); ++i) {
        const Eigen::Vector3d lo = g.origin + Eigen::Vector3d(i, j, k) * g.resolution_m;
        const Eigen::Vector3d hi = lo + Eigen::Vector3d::Constant(g.resolution_m);
        bool expected = false;
        for (std::size_t t = 0; t < sphere.triangle_count() && !expected; ++t) {
          expected = clip_oracle(lo, hi, {sphere.corner(t, 0), sphere.corner(t, 1), sphere.corner(t, 2)});
        }
        ASSERT_EQ(g.at(i, j, k) == VoxelState::occupied, expected) << i << "," << j << "," << k;
        occupied += expected ? 1 : 0;
      }
  EXPECT_GT(occupied, 100u);
}

World box_world(const TriangleMesh& mesh) {
  World w;
  w.mesh = mesh;
  return w;
}

TEST(GroundTruth, FreeSpaceFillsAClosedRoomAndNothingOutside) {
  const World room = box_world(make_box({10.0, 6.0, 4.0}));
  const RayScene scene(room.mesh);
  GroundTruthOptions o;
  o.resolution_m = 0.25;
  o.seeds = {Eigen::Vector3d(0.1, 0.1, 0.1)};
  const VoxelGrid g = ground_truth_voxels(room, scene, o);
  std::size_t expected_free = 0;
  for (int k = 0; k < g.size.z(); ++k)
    for (int j = 0; j < g.size.y(); ++j)
      for (int i = 0; i < g.size.x(); ++i) {
        const Eigen::Vector3d c = g.centre(i, j, k);
        const bool inside = std::abs(c.x()) < 5 && std::abs(c.y()) < 3 && std::abs(c.z()) < 2;
        if (inside && g.at(i, j, k) != VoxelState::occupied) ++expected_free;
        if (!inside) {
          EXPECT_NE(g.at(i, j, k), VoxelState::free) << c.transpose();
        }
      }
  EXPECT_EQ(g.count(VoxelState::free), expected_free);
  // Without seeds and interior points the coarse lattice of fully enclosed voxels finds the room.
  o.seeds.clear();
  EXPECT_EQ(ground_truth_voxels(room, scene, o).count(VoxelState::free), expected_free);
}

TEST(GroundTruth, AHoleInTheRoofDoesNotLetTheOutsideIn) {
  TriangleMesh open = make_box({10.0, 10.0, 4.0});
  // Replace the lid (normal +z, at z = 2) by a lid with a 2 m x 2 m hole in its middle.
  std::vector<Triangle> kept;
  for (std::size_t i = 0; i < open.triangle_count(); ++i) {
    if (open.triangle_normal(i).z() < 0.5) kept.push_back(open.triangles[i]);
  }
  open.triangles = kept;
  auto rect = [&](double x0, double x1, double y0, double y1) {
    open.add_triangle({x0, y0, 2}, {x1, y0, 2}, {x1, y1, 2});
    open.add_triangle({x0, y0, 2}, {x1, y1, 2}, {x0, y1, 2});
  };
  rect(-5, 5, 1, 5);
  rect(-5, 5, -5, -1);
  rect(-5, -1, -1, 1);
  rect(1, 5, -1, 1);
  // Give the world a box above the room so the grid reaches into the open air.
  open.append(make_box({0.2, 0.2, 0.2}).transformed(geometry::Pose::from_xyz_rpy(0, 0, 8, 0, 0, 0)));
  const World w = box_world(open);
  const RayScene scene(w.mesh);
  GroundTruthOptions o;
  o.resolution_m = 0.25;
  o.seeds = {Eigen::Vector3d(0.1, 0.1, -1.0)};
  const VoxelGrid g = ground_truth_voxels(w, scene, o);
  std::size_t free_inside = 0, free_above = 0;
  for (int k = 0; k < g.size.z(); ++k)
    for (int j = 0; j < g.size.y(); ++j)
      for (int i = 0; i < g.size.x(); ++i) {
        if (g.at(i, j, k) != VoxelState::free) continue;
        (g.centre(i, j, k).z() < 2.0 ? free_inside : free_above) += 1;
      }
  EXPECT_EQ(free_above, 0u);
  // Deep in the room most directions hit; near the open top fewer do.
  EXPECT_GT(static_cast<double>(free_inside), 0.5 * (10.0 * 10.0 * 4.0) / (0.25 * 0.25 * 0.25));
}

TEST(GroundTruth, ProceduralCaveInteriorIsFree) {
  ProceduralCaveOptions o;
  o.length_m = 40;
  o.branches = 0;
  o.chambers = 0;
  const World w = generate_cave(o);
  const RayScene scene(w.mesh);
  GroundTruthOptions go;
  go.resolution_m = 0.3;
  const VoxelGrid g = ground_truth_voxels(w, scene, go);
  for (const auto& p : w.interior_points) {
    const auto v = g.voxel_of(p);
    ASSERT_TRUE(v.has_value());
    EXPECT_EQ(g.at(v->x(), v->y(), v->z()), VoxelState::free) << p.transpose();
  }
  EXPECT_GT(g.count(VoxelState::occupied), 1000u);
  EXPECT_GT(g.volume(VoxelState::free), 40.0);  // at least 1 m^2 cross-section over 40 m
}

TEST(GroundTruth, InteriorSamplesKeepTheirClearance) {
  const World room = box_world(make_box({10.0, 6.0, 4.0}));
  const RayScene scene(room.mesh);
  const auto pts = sample_interior_points(room, scene, 20, 5, 1.0);
  ASSERT_EQ(pts.size(), 20u);
  for (const auto& p : pts) {
    EXPECT_LE(std::abs(p.x()), 4.0 + 1e-9);
    EXPECT_LE(std::abs(p.y()), 2.0 + 1e-9);
    EXPECT_LE(std::abs(p.z()), 1.0 + 1e-9);
  }
  EXPECT_EQ(pts, sample_interior_points(room, scene, 20, 5, 1.0));
  EXPECT_THROW((void)occupied_voxels(room.mesh, 0.0), std::invalid_argument);
  EXPECT_THROW((void)occupied_voxels(room.mesh, 0.001), std::invalid_argument);  // too many voxels
}

}  // namespace
}  // namespace speleo::sim
