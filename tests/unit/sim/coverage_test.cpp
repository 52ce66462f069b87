#include "speleo/sim/coverage.hpp"

#include <gtest/gtest.h>

#include "speleo/sim/primitives.hpp"

namespace speleo::sim {
namespace {

TEST(Coverage, SamplesAreAreaWeighted) {
  TriangleMesh m;
  m.add_triangle({0, 0, 0}, {1, 0, 0}, {0, 2, 0});  // area 1
  m.add_triangle({5, 0, 0}, {8, 0, 0}, {5, 2, 0});  // area 3
  const SurfaceSamples s = sample_surface(m, 40000, 2);
  EXPECT_DOUBLE_EQ(s.total_area_m2, 4.0);
  std::size_t on_big = 0;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    on_big += s.triangles[i] == 1 ? 1 : 0;
    EXPECT_NEAR(s.points[i].z(), 0.0, 1e-12);
    EXPECT_EQ(s.points[i].x() >= 5.0, s.triangles[i] == 1);
  }
  EXPECT_NEAR(static_cast<double>(on_big) / 40000.0, 0.75, 0.01);
}

sensors::CameraIntrinsics camera(double max_range) {
  sensors::CameraIntrinsics k = sensors::CameraIntrinsics::kinect().decimated(2);
  k.max_range = max_range;
  return k;
}

// A 20 m cube seen from its centre along +x: the frustum cuts the far wall (x = 10) in a rectangle of
// 10 * w / fx by 10 * h / fy (the pixel grid spans u in [-0.5, w - 0.5)) and touches no other wall.
TEST(Coverage, MatchesTheAnalyticFrustumFootprint) {
  const TriangleMesh room = make_box({20, 20, 20});
  const RayScene scene(room);
  const auto k = camera(20.0);
  CoverageTracker tracker(scene, sample_surface(room, 200000, 1), k);
  EXPECT_GT(tracker.add_view(geometry::Pose()), 0u);
  const double seen = (10.0 * k.width / k.fx) * (10.0 * k.height / k.fy);
  EXPECT_NEAR(tracker.coverage(), seen / 2400.0, 0.002);
  EXPECT_NEAR(tracker.seen_area_m2(), seen, 5.0);
  // Looking again from the same place sees nothing new; out of range sees nothing at all.
  EXPECT_EQ(tracker.add_view(geometry::Pose()), 0u);
  CoverageTracker short_range(scene, sample_surface(room, 20000, 1), camera(9.0));
  EXPECT_EQ(short_range.add_view(geometry::Pose()), 0u);
  EXPECT_EQ(short_range.coverage(), 0.0);
}

TEST(Coverage, OccludersCastShadows) {
  TriangleMesh world = make_box({20, 20, 20});
  world.append(make_box({1, 1, 1}).transformed(geometry::Pose::from_xyz_rpy(5, 0, 0, 0, 0, 0)));
  const RayScene scene(world);
  const auto k = camera(20.0);
  CoverageTracker tracker(scene, sample_surface(world, 300000, 4), k);
  tracker.add_view(geometry::Pose());
  // The block's front face (1 m^2 at x = 4.5) hides (10 / 4.5)^2 m^2 of the far wall.
  const double wall = (10.0 * k.width / k.fx) * (10.0 * k.height / k.fy);
  const double seen = wall - (10.0 / 4.5) * (10.0 / 4.5) + 1.0;
  EXPECT_NEAR(tracker.seen_area_m2(), seen, 4.0);
  EXPECT_NEAR(tracker.coverage(), seen / 2406.0, 0.0017);
}

}  // namespace
}  // namespace speleo::sim
