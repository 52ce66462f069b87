#include "speleo/sensors/frustum.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

namespace speleo::sensors {
namespace {

using Eigen::Vector3d;
using geometry::Pose;

/// Independent containment oracle: transform into the optical frame and project, as a camera would.
struct ProjectionOracle {
  CameraIntrinsics k;
  Pose map_from_optical;

  [[nodiscard]] bool sees(const Vector3d& x) const {
    const Vector3d q = map_from_optical.rotation().transpose() * (x - map_from_optical.translation());
    if (!(q.z() > 0.0 && q.z() <= k.max_range)) return false;
    const double u = k.fx * q.x() / q.z() + k.cx;
    const double v = k.fy * q.y() / q.z() + k.cy;
    return u >= -0.5 && u <= k.width - 0.5 && v >= -0.5 && v <= k.height - 0.5;
  }
};

CameraIntrinsics small_camera() {
  CameraIntrinsics k;
  k.max_range = 4.0;
  return k;
}

/// Corner points (apex + base) in the map frame, straight from the camera model.
std::array<Vector3d, 5> model_points(const CameraIntrinsics& k, const Pose& pose) {
  const double r = k.max_range;
  auto at = [&](double u, double v) {
    return pose.apply(Vector3d((u - k.cx) / k.fx * r, (v - k.cy) / k.fy * r, r));
  };
  return {pose.translation(), at(-0.5, -0.5), at(k.width - 0.5, -0.5), at(k.width - 0.5, k.height - 0.5),
          at(-0.5, k.height - 0.5)};
}

struct MonteCarloOverlap {
  double volume = 0.0;
  double sigma = 0.0;  ///< one standard deviation of the estimate
};

/// Overlap volume by uniform sampling of the intersection of the two frusta's bounding boxes.
MonteCarloOverlap monte_carlo_overlap(const ProjectionOracle& a, const ProjectionOracle& b, std::int64_t n,
                                      std::uint64_t seed) {
  Vector3d lo = Vector3d::Constant(1e300), hi = Vector3d::Constant(-1e300), lo_b = lo, hi_b = hi;
  for (const auto& p : model_points(a.k, a.map_from_optical)) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  for (const auto& p : model_points(b.k, b.map_from_optical))
    lo_b = lo_b.cwiseMin(p), hi_b = hi_b.cwiseMax(p);
  lo = lo.cwiseMax(lo_b);
  hi = hi.cwiseMin(hi_b);
  if (!(lo.array() < hi.array()).all()) return {};
  const double box = (hi - lo).prod();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y()), uz(lo.z(), hi.z());
  std::int64_t hits = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    const Vector3d x(ux(rng), uy(rng), uz(rng));
    hits += a.sees(x) && b.sees(x);
  }
  const double q = static_cast<double>(hits) / static_cast<double>(n);
  return {box * q, box * std::sqrt(q * (1.0 - q) / static_cast<double>(n))};
}

Pose random_rotation_pose(std::mt19937_64& rng, const Vector3d& t) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return Pose::from_xyz_rpy(t.x(), t.y(), t.z(), 3.1 * u(rng), 1.5 * u(rng), 3.1 * u(rng));
}

TEST(Frustum, VolumeMatchesTheClosedFormAndThePolyhedron) {
  const CameraIntrinsics k = CameraIntrinsics::kinect();
  const Frustum f(k, Pose());
  const double expected = 640.0 * 480.0 * 1000.0 / (3.0 * 525.0 * 525.0);
  EXPECT_NEAR(f.volume(), expected, 1e-12 * expected);
  EXPECT_NEAR(f.polyhedron().volume(), expected, 1e-10 * expected);
  CameraIntrinsics oblique = k;  // principal point far off centre: same volume, sheared pyramid
  oblique.cx = 50.0;
  oblique.cy = 400.0;
  oblique.fy = 300.0;
  const Frustum g(oblique, Pose::from_xyz_rpy(1, 2, 3, 0.3, -0.2, 1.0));
  EXPECT_NEAR(g.volume(), 640.0 * 480.0 * 1000.0 / (3.0 * 525.0 * 300.0), 1e-9);
  EXPECT_NEAR(g.polyhedron().volume(), g.volume(), 1e-9 * g.volume());
}

TEST(Frustum, BaseCornersProjectOntoTheOuterPixelEdgesAtMaxRange) {
  const CameraIntrinsics k = CameraIntrinsics::kinect();
  const Pose pose = Pose::from_xyz_rpy(-1, 0.5, 2, 0.1, 0.2, -0.7);
  const Frustum f(k, pose);
  const double us[4] = {-0.5, 639.5, 639.5, -0.5}, vs[4] = {-0.5, -0.5, 479.5, 479.5};
  for (int i = 0; i < 4; ++i) {
    const Vector3d q = pose.inverse().apply(f.base_corners()[static_cast<std::size_t>(i)]);
    EXPECT_NEAR(q.z(), k.max_range, 1e-12);
    EXPECT_NEAR(k.fx * q.x() / q.z() + k.cx, us[i], 1e-9);
    EXPECT_NEAR(k.fy * q.y() / q.z() + k.cy, vs[i], 1e-9);
  }
  EXPECT_LT((f.apex() - pose.translation()).norm(), 1e-15);
}

TEST(Frustum, ContainmentAgreesWithProjectingIntoTheCamera) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-6.0, 6.0);
  const CameraIntrinsics k = small_camera();
  const Pose pose = random_rotation_pose(rng, Vector3d(0.5, -0.3, 0.2));
  const Frustum f(k, pose);
  const ProjectionOracle oracle{k, pose};
  int inside = 0;
  for (int i = 0; i < 200000; ++i) {
    const Vector3d x(u(rng), u(rng), u(rng));
    const bool expected = oracle.sees(x);
    ASSERT_EQ(f.contains(x), expected) << x.transpose();
    inside += expected;
  }
  EXPECT_GT(inside, 1000);
}

TEST(Frustum, BoundingSphereEnclosesThePyramid) {
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> pp(-400.0, 1000.0), f(100.0, 1500.0), r(0.5, 20.0), s(0.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    CameraIntrinsics k;
    k.fx = f(rng), k.fy = f(rng), k.cx = pp(rng), k.cy = pp(rng), k.max_range = r(rng);
    const Pose pose = random_rotation_pose(rng, Vector3d(s(rng), s(rng), s(rng)) * 10.0);
    const Frustum fr(k, pose);
    for (const auto& p : model_points(k, pose)) {
      EXPECT_LE((p - fr.bounding_centre()).norm(), fr.bounding_radius()) << i;
    }
    // Tight: no larger than the ball around the apex, nor than the ball on the base's centre through its
    // corners (when that one holds the apex), and at least half the largest vertex distance.
    const auto pts = model_points(k, pose);
    double far = 0.0, diameter = 0.0;
    for (const auto& p : pts) {
      far = std::max(far, (p - pts[0]).norm());
      for (const auto& q : pts) diameter = std::max(diameter, (p - q).norm());
    }
    const Vector3d base_centre = (pts[1] + pts[3]) / 2.0;
    const double half_diagonal = (pts[1] - pts[3]).norm() / 2.0;
    EXPECT_LE(fr.bounding_radius(), far * (1.0 + 1e-8));
    if ((pts[0] - base_centre).norm() <= half_diagonal) {
      EXPECT_LE(fr.bounding_radius(), half_diagonal * (1.0 + 1e-8));
    }
    EXPECT_GE(fr.bounding_radius(), diameter / 2.0);
  }
}

TEST(Frustum, UnitCubeSamplesAreUniformInsideThePyramid) {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  CameraIntrinsics k = small_camera();
  k.cx = 100.0;
  const Pose pose = Pose::from_xyz_rpy(1, 2, 3, 0.4, 0.1, -0.3);
  const Frustum f(k, pose);
  const ProjectionOracle oracle{k, pose};
  // Centroid of a pyramid: 3/4 of the way from the apex to the base centroid.
  Vector3d base = Vector3d::Zero();
  for (const auto& c : f.base_corners()) base += c / 4.0;
  const Vector3d centroid = f.apex() + 0.75 * (base - f.apex());
  const int n = 400000;
  Vector3d mean = Vector3d::Zero();
  int nearer_half = 0;  // share of volume within half the range: (1/2)^3
  for (int i = 0; i < n; ++i) {
    const Vector3d s(u(rng), u(rng), u(rng));
    const Vector3d x = f.point_from_unit_cube(s);
    ASSERT_TRUE(oracle.sees(x));
    mean += x / n;
    nearer_half += pose.inverse().apply(x).z() < k.max_range / 2.0;
  }
  EXPECT_LT((mean - centroid).norm(), 0.01);
  EXPECT_NEAR(static_cast<double>(nearer_half) / n, 0.125, 0.003);
}

TEST(Frustum, OverlapOfIdenticalNestedAndOpposedFrustaHasClosedForms) {
  const CameraIntrinsics k = small_camera();
  const Pose pose = Pose::from_xyz_rpy(0.3, -1, 2, 0.2, 0.5, 1.1);
  const Frustum a(k, pose);
  EXPECT_NEAR(overlap_fraction(a, a), 1.0, 1e-12);
  EXPECT_NEAR(overlap_volume(a, a), a.volume(), 1e-12 * a.volume());
  CameraIntrinsics shorter = k;
  shorter.max_range = 2.5;
  const Frustum b(shorter, pose);  // b inside a
  EXPECT_NEAR(overlap_volume(a, b), b.volume(), 1e-12 * a.volume());
  EXPECT_NEAR(overlap_fraction(a, b), std::pow(2.5 / 4.0, 3), 1e-12);
  EXPECT_NEAR(overlap_fraction(b, a), 1.0, 1e-12);
  // Forward along the optical axis by s: the overlap is the new pyramid cut at the old base, (1 - s/R)^3.
  for (double s = 0.0; s < 4.0; s += 0.37) {
    const Frustum c(k, pose.compose(Pose::from_xyz_rpy(0, 0, s, 0, 0, 0)));
    EXPECT_NEAR(overlap_fraction(c, a), std::pow(1.0 - s / 4.0, 3), 1e-12) << s;
  }
  // Back to back from one apex: they touch in a point only.
  const Frustum back(k, pose.compose(Pose::from_xyz_rpy(0, 0, 0, 0, std::numbers::pi, 0)));
  EXPECT_EQ(overlap_volume(a, back), 0.0);
  // Far apart: rejected by the bounding spheres.
  const Frustum far(k, Pose::from_xyz_rpy(100, 0, 0, 0, 0, 0));
  EXPECT_TRUE(bounding_spheres_apart(a, far));
  EXPECT_EQ(overlap_volume(a, far), 0.0);
}

TEST(Frustum, OverlapMatchesMonteCarloWithinOnePercentForRandomPosePairs) {
  std::mt19937_64 rng(24);
  std::uniform_real_distribution<double> u(-1.0, 1.0), unit(0.0, 1.0);
  CameraIntrinsics ka = small_camera();
  CameraIntrinsics kb = small_camera();
  kb.fx = 400.0, kb.fy = 450.0, kb.cx = 250.0, kb.cy = 260.0, kb.max_range = 3.0;
  int partial = 0, contained = 0, disjoint = 0, identical = 0;
  for (int i = 0; i < 24; ++i) {
    const Pose pa = random_rotation_pose(rng, Vector3d(u(rng), u(rng), u(rng)));
    Pose pb;
    CameraIntrinsics kbi = kb;
    switch (i % 6) {
      case 0:  // identical
        pb = pa, kbi = ka;
        break;
      case 1: {  // b nested in a: same apex and axis, narrower and shorter
        pb = pa;
        kbi = ka;
        kbi.fx *= 1.0 + unit(rng), kbi.fy *= 1.0 + unit(rng), kbi.max_range *= 0.3 + 0.6 * unit(rng);
        break;
      }
      case 2:  // disjoint: b behind a's apex, looking away
        pb = pa.compose(
            Pose::from_xyz_rpy(0.2 * u(rng), 0.2 * u(rng), -0.5, 0.3 * u(rng), std::numbers::pi, 0));
        break;
      default:  // partial: a nearby pose turned by up to ~40 degrees
        pb = pa.compose(
            Pose::from_xyz_rpy(u(rng), u(rng), 2.0 * unit(rng), 0.7 * u(rng), 0.7 * u(rng), 0.7 * u(rng)));
    }
    const Frustum a(ka, pa), b(kbi, pb);
    const double exact = overlap_volume(a, b);
    // At least 10^6 points, more when the overlap fills little of the sampled box, so that 1% stays
    // above four standard deviations.
    const auto seed = 1000 + static_cast<std::uint64_t>(i);
    std::int64_t n = 1'000'000;
    auto mc = monte_carlo_overlap({ka, pa}, {kbi, pb}, n, seed);
    if (exact > 0.0 && mc.sigma > 0.0025 * exact) {
      n = static_cast<std::int64_t>(static_cast<double>(n) * std::pow(mc.sigma / (0.002 * exact), 2));
      mc = monte_carlo_overlap({ka, pa}, {kbi, pb}, std::min<std::int64_t>(n, 30'000'000), seed + 7);
    }
    if (exact == 0.0) {
      EXPECT_EQ(mc.volume, 0.0) << i;
      ++disjoint;
      continue;
    }
    // The test only means something when 1% is well outside the sampling noise.
    ASSERT_LT(mc.sigma, 0.0025 * exact) << i;
    EXPECT_NEAR(exact, mc.volume, 0.01 * exact) << i << " mc sigma " << mc.sigma;
    EXPECT_NEAR(overlap_volume(b, a), exact, 1e-9 * exact);  // symmetric
    const double fa = exact / a.volume();
    identical += std::abs(fa - 1.0) < 1e-12 && std::abs(exact - b.volume()) < 1e-9;
    contained += std::abs(exact - b.volume()) < 1e-9 * b.volume() && fa < 1.0 - 1e-9;
    partial += fa < 1.0 - 1e-9 && exact < b.volume() * (1.0 - 1e-9);
  }
  EXPECT_EQ(identical, 4);
  EXPECT_EQ(contained, 4);
  EXPECT_EQ(disjoint, 4);
  EXPECT_GE(partial, 10);
}

TEST(Frustum, InvalidIntrinsicsAreRejected) {
  CameraIntrinsics k;
  k.fx = -1.0;
  EXPECT_THROW(Frustum(k, Pose()), std::invalid_argument);
}

}  // namespace
}  // namespace speleo::sensors
