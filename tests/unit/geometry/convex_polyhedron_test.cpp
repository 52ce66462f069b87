#include "speleo/geometry/convex_polyhedron.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace speleo::geometry {
namespace {

using Eigen::Vector3d;

Pose random_pose(std::mt19937_64& rng, double spread) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return Pose::from_xyz_rpy(spread * u(rng), spread * u(rng), spread * u(rng), 3.0 * u(rng), 1.5 * u(rng),
                            3.0 * u(rng));
}

/// Euler's formula V - E + F = 2 holds for every closed convex surface.
void expect_closed_surface(const ConvexPolyhedron& p) {
  ASSERT_FALSE(p.empty());
  const auto v = static_cast<long>(p.vertices().size());
  const auto e = static_cast<long>(p.edge_count());
  const auto f = static_cast<long>(p.faces().size());
  EXPECT_EQ(v - e + f, 2) << "V=" << v << " E=" << e << " F=" << f;
}

/// Volume of {x in [0,1]^3 : x + y + z <= t}: (1/6) sum_k (-1)^k C(3,k) max(t - k, 0)^3.
double cube_corner_volume(double t) {
  const double c[4] = {1.0, -3.0, 3.0, -1.0};
  double v = 0.0;
  for (int k = 0; k < 4; ++k) v += c[k] * std::pow(std::max(t - k, 0.0), 3);
  return v / 6.0;
}

TEST(ConvexPolyhedron, DefaultIsEmptyWithZeroVolume) {
  const ConvexPolyhedron p;
  EXPECT_TRUE(p.empty());
  EXPECT_EQ(p.volume(), 0.0);
  EXPECT_FALSE(p.contains(Vector3d::Zero()));
}

TEST(ConvexPolyhedron, PyramidVolumeIsBaseAreaTimesHeightOverThree) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> size(0.1, 5.0);
  std::uniform_real_distribution<double> shear(-3.0, 3.0);
  for (int i = 0; i < 200; ++i) {
    const double w = size(rng), h = size(rng), height = size(rng);
    // Rectangle in the plane z = 0, apex anywhere at height `height` (oblique pyramids too).
    const std::vector<Vector3d> base = {{0, 0, 0}, {w, 0, 0}, {w, h, 0}, {0, h, 0}};
    const Vector3d apex(shear(rng), shear(rng), (i % 2 ? 1.0 : -1.0) * height);
    const Pose pose = random_pose(rng, 10.0);
    std::vector<Vector3d> moved;
    for (const auto& b : base) moved.push_back(pose.apply(b));
    if (i % 3 == 0) std::reverse(moved.begin(), moved.end());  // either loop direction
    const ConvexPolyhedron p = ConvexPolyhedron::pyramid(pose.apply(apex), moved);
    expect_closed_surface(p);
    EXPECT_NEAR(p.volume(), w * h * height / 3.0, 1e-10 * w * h * height);
  }
}

TEST(ConvexPolyhedron, TrianglePyramidMatchesTheTripleProduct) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int i = 0; i < 200; ++i) {
    const Vector3d a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng)),
        d(u(rng), u(rng), u(rng));
    const double expected = std::abs((b - a).dot((c - a).cross(d - a))) / 6.0;
    if (expected < 1e-3) continue;
    EXPECT_NEAR(ConvexPolyhedron::pyramid(d, {a, b, c}).volume(), expected, 1e-12);
  }
}

TEST(ConvexPolyhedron, BoxIntersectionsMatchTheProductOfIntervalOverlaps) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> corner(-2.0, 2.0);
  std::uniform_real_distribution<double> side(0.05, 3.0);
  int disjoint = 0, nested = 0;
  for (int i = 0; i < 500; ++i) {
    const Vector3d lo_a(corner(rng), corner(rng), corner(rng));
    const Vector3d hi_a = lo_a + Vector3d(side(rng), side(rng), side(rng));
    Vector3d lo_b(corner(rng), corner(rng), corner(rng));
    Vector3d hi_b = lo_b + Vector3d(side(rng), side(rng), side(rng));
    if (i % 5 == 0) {  // every fifth pair nested: b strictly inside a
      lo_b = lo_a + 0.25 * (hi_a - lo_a).cwiseProduct(Vector3d(side(rng), side(rng), side(rng)) / 3.0);
      hi_b = hi_a - 0.25 * (hi_a - lo_a).cwiseProduct(Vector3d(side(rng), side(rng), side(rng)) / 3.0);
    }
    const Vector3d ext = (hi_a.cwiseMin(hi_b) - lo_a.cwiseMax(lo_b)).cwiseMax(0.0);
    const double expected = ext.prod();
    const ConvexPolyhedron both =
        intersect(ConvexPolyhedron::box(lo_a, hi_a), ConvexPolyhedron::box(lo_b, hi_b));
    EXPECT_NEAR(both.volume(), expected, 1e-12);
    if (expected == 0.0) {
      EXPECT_TRUE(both.empty());
      ++disjoint;
    } else {
      expect_closed_surface(both);
    }
    nested += (lo_a.array() <= lo_b.array()).all() && (hi_b.array() <= hi_a.array()).all();
  }
  EXPECT_GT(disjoint, 20);  // the sample covers disjoint and nested pairs too
  EXPECT_GE(nested, 100);
}

TEST(ConvexPolyhedron, IdenticalNestedAndTouchingBoxes) {
  const ConvexPolyhedron a = ConvexPolyhedron::box({0, 0, 0}, {2, 3, 4});
  EXPECT_NEAR(intersect(a, a).volume(), 24.0, 1e-12);
  EXPECT_NEAR(intersect(a, ConvexPolyhedron::box({0.5, 0.5, 0.5}, {1, 1, 1})).volume(), 0.125, 1e-14);
  // Sharing exactly one face, one edge, one vertex: no volume, empty result.
  EXPECT_TRUE(intersect(a, ConvexPolyhedron::box({2, 0, 0}, {3, 3, 4})).empty());
  EXPECT_TRUE(intersect(a, ConvexPolyhedron::box({2, 3, 0}, {3, 4, 4})).empty());
  EXPECT_TRUE(intersect(a, ConvexPolyhedron::box({2, 3, 4}, {3, 4, 5})).empty());
  // Sharing a face from the inside: the smaller box.
  EXPECT_NEAR(intersect(a, ConvexPolyhedron::box({0, 0, 0}, {2, 3, 1})).volume(), 6.0, 1e-12);
}

TEST(ConvexPolyhedron, CubeAndItsFortyFiveDegreeTurnMeetInARegularOctagonalPrism) {
  const ConvexPolyhedron cube = ConvexPolyhedron::box({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5});
  const ConvexPolyhedron turned = cube.transformed(Pose::from_xyz_rpy(0, 0, 0, 0, 0, std::numbers::pi / 4.0));
  const ConvexPolyhedron both = intersect(cube, turned);
  expect_closed_surface(both);
  EXPECT_EQ(both.faces().size(), 10u);                              // 8 sides + top + bottom
  EXPECT_NEAR(both.volume(), 2.0 * (std::sqrt(2.0) - 1.0), 1e-12);  // octagon of inradius 1/2, height 1
}

TEST(ConvexPolyhedron, CubeCutByTheDiagonalPlaneFamilyMatchesTheClosedForm) {
  const ConvexPolyhedron cube = ConvexPolyhedron::box({0, 0, 0}, {1, 1, 1});
  for (double t = 0.05; t < 3.0; t += 0.05) {
    const Plane plane{Vector3d(1, 1, 1), t};  // not unit length on purpose
    const ConvexPolyhedron cut = cube.clipped(plane);
    EXPECT_NEAR(cut.volume(), cube_corner_volume(t), 1e-12) << "t=" << t;
    expect_closed_surface(cut);
  }
  EXPECT_TRUE(cube.clipped(Plane{Vector3d(1, 1, 1), 0.0}).empty());               // through one vertex only
  EXPECT_NEAR(cube.clipped(Plane{Vector3d(1, 1, 1), 3.0}).volume(), 1.0, 1e-15);  // through the far vertex
}

TEST(ConvexPolyhedron, TheTwoSidesOfAnyCutAddUpToTheWhole) {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const ConvexPolyhedron shapes[] = {
      ConvexPolyhedron::box({-1, -2, -0.5}, {1.5, 1, 0.5}),
      ConvexPolyhedron::pyramid({0.2, 0.1, 2.0}, {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}})};
  for (const auto& shape : shapes) {
    for (int i = 0; i < 300; ++i) {
      const Plane plane =
          Plane::from_point_normal(Vector3d(u(rng), u(rng), u(rng)), Vector3d(u(rng), u(rng), u(rng)));
      const ConvexPolyhedron in = shape.clipped(plane);
      const ConvexPolyhedron out = shape.clipped(plane.flipped());
      EXPECT_NEAR(in.volume() + out.volume(), shape.volume(), 1e-12);
      if (!in.empty()) expect_closed_surface(in);
      for (const auto& x : in.vertices()) EXPECT_LE(plane.signed_distance(x), 1e-12);
    }
  }
}

TEST(ConvexPolyhedron, ClipVolumeAgreesWithMonteCarloForRandomPlanePairs) {
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const ConvexPolyhedron cube = ConvexPolyhedron::box({-1, -1, -1}, {1, 1, 1});
  for (int i = 0; i < 5; ++i) {
    const Plane p1 =
        Plane::from_point_normal(0.5 * Vector3d(u(rng), u(rng), u(rng)), Vector3d(u(rng), u(rng), u(rng)));
    const Plane p2 =
        Plane::from_point_normal(0.5 * Vector3d(u(rng), u(rng), u(rng)), Vector3d(u(rng), u(rng), u(rng)));
    const double exact = cube.clipped(p1).clipped(p2).volume();
    const int n = 400000;
    int hits = 0;
    for (int k = 0; k < n; ++k) {
      const Vector3d x(u(rng), u(rng), u(rng));
      hits += p1.signed_distance(x) <= 0.0 && p2.signed_distance(x) <= 0.0;
    }
    const double q = static_cast<double>(hits) / n;
    EXPECT_NEAR(exact, 8.0 * q, 8.0 * 5.0 * std::sqrt(q * (1 - q) / n) + 1e-9);
  }
}

TEST(ConvexPolyhedron, HalfSpacesBuildTheCubeAndATetrahedron) {
  const std::vector<Plane> cube = {{Vector3d::UnitX(), 1},  {-Vector3d::UnitX(), 0}, {Vector3d::UnitY(), 1},
                                   {-Vector3d::UnitY(), 0}, {Vector3d::UnitZ(), 1},  {-Vector3d::UnitZ(), 0}};
  const ConvexPolyhedron c = ConvexPolyhedron::from_half_spaces(cube);
  EXPECT_NEAR(c.volume(), 1.0, 1e-9);
  EXPECT_EQ(c.vertices().size(), 8u);
  EXPECT_EQ(c.faces().size(), 6u);
  const std::vector<Plane> tetra = {
      {-Vector3d::UnitX(), 0}, {-Vector3d::UnitY(), 0}, {-Vector3d::UnitZ(), 0}, {Vector3d(2, 2, 2), 2}};
  EXPECT_NEAR(ConvexPolyhedron::from_half_spaces(tetra).volume(), 1.0 / 6.0, 1e-9);
  std::vector<Plane> contradictory = cube;
  contradictory.push_back({Vector3d::UnitX(), -0.5});
  EXPECT_TRUE(ConvexPolyhedron::from_half_spaces(contradictory).empty());
}

TEST(ConvexPolyhedron, BadArgumentsAreRejected) {
  EXPECT_THROW((void)ConvexPolyhedron::from_half_spaces({{Vector3d::UnitX(), 1}}), std::invalid_argument);
  EXPECT_THROW((void)ConvexPolyhedron::from_half_spaces({{Vector3d::Zero(), 1}}), std::invalid_argument);
  EXPECT_THROW((void)ConvexPolyhedron::box({0, 0, 0}, {1, 0, 1}), std::invalid_argument);
  const std::vector<Vector3d> square = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  EXPECT_THROW((void)ConvexPolyhedron::pyramid({0.5, 0.5, 0}, square), std::invalid_argument);  // flat
  EXPECT_THROW((void)ConvexPolyhedron::pyramid({0, 0, 1}, {{0, 0, 0}, {1, 0, 0}}), std::invalid_argument);
  EXPECT_THROW((void)ConvexPolyhedron::pyramid({0, 0, 1}, {{0, 0, 0}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}}),
               std::invalid_argument);  // self-crossing loop
  EXPECT_THROW((void)ConvexPolyhedron::pyramid({0, 0, 1}, {{0, 0, 0}, {1, 0, 0.5}, {1, 1, 0}, {0, 1, 0}}),
               std::invalid_argument);  // non-planar base
  const ConvexPolyhedron cube = ConvexPolyhedron::box({0, 0, 0}, {1, 1, 1});
  EXPECT_THROW((void)cube.clipped(Plane{Vector3d::Zero(), 0.0}), std::invalid_argument);
  EXPECT_THROW((void)cube.clipped(Plane{Vector3d(NAN, 0, 0), 0.0}), std::invalid_argument);
}

TEST(ConvexPolyhedron, ClippingByAFacePlaneKeepsOrEmptiesTheCube) {
  const ConvexPolyhedron cube = ConvexPolyhedron::box({0, 0, 0}, {1, 1, 1});
  EXPECT_NEAR(cube.clipped(Plane{Vector3d::UnitX(), 1.0}).volume(), 1.0, 1e-15);
  EXPECT_TRUE(cube.clipped(Plane{-Vector3d::UnitX(), -1.0}).empty());
  EXPECT_TRUE(cube.clipped(Plane{Vector3d::UnitX(), -1e-13}).empty());  // thinner than the tolerance
  EXPECT_NEAR(cube.clipped(Plane{Vector3d::UnitX(), 1e-6}).volume(), 1e-6, 1e-15);
}

TEST(ConvexPolyhedron, RigidMotionKeepsVolumeAndMovesContainment) {
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const ConvexPolyhedron p =
      ConvexPolyhedron::pyramid({0, 0, 3}, {{-1, -1, 0}, {2, -1, 0}, {2, 1, 0}, {-1, 1, 0}});
  for (int i = 0; i < 50; ++i) {
    const Pose pose = random_pose(rng, 5.0);
    const ConvexPolyhedron q = p.transformed(pose);
    EXPECT_NEAR(q.volume(), p.volume(), 1e-12);
    for (int k = 0; k < 50; ++k) {
      const Vector3d x(2 * u(rng), 2 * u(rng), 1.5 + 2 * u(rng));
      EXPECT_EQ(p.contains(x), q.contains(pose.apply(x)));
    }
  }
}

}  // namespace
}  // namespace speleo::geometry
