/// @file ground_contact_test.cpp
/// @brief The harness's ground-truth contacts (explore/ground_contact.hpp) against closed forms: walls of a
/// box at known distances, robots on straight lines towards each other, linear interpolation by hand.

#include "speleo/explore/ground_contact.hpp"

#include <gtest/gtest.h>

#include "speleo/sim/primitives.hpp"

namespace speleo::explore {
namespace {

TEST(CaveContactCheck, ClearanceIsTheNearestWallAndAContactIsAWallInsideTheBodyOrACrossing) {
  const sim::RayScene scene(sim::make_box({10, 10, 10}));  // walls at +-5 m
  const CaveContactCheck cave(scene, 0.3);
  const CaveContact centre = cave.check({0, 0, 0}, {0, 0, 0});
  EXPECT_FALSE(centre.hit);
  EXPECT_DOUBLE_EQ(centre.clearance_m, kProbeRangeM);  // every wall beyond the probes' range
  const CaveContact near = cave.check({4, 0, 0}, {4.5, 0, 0});
  EXPECT_FALSE(near.hit);
  EXPECT_NEAR(near.clearance_m, 0.5, 1e-4);
  const CaveContact touching = cave.check({4.5, 0, 0}, {4.8, 0, 0});
  EXPECT_TRUE(touching.hit);
  EXPECT_NEAR(touching.clearance_m, 0.2, 1e-4);
  // Through the wall and out: the end point is 1 m clear of it, the crossing is the contact.
  const CaveContact through = cave.check({4, 0, 0}, {6, 0, 0});
  EXPECT_TRUE(through.hit);
  EXPECT_NEAR(through.clearance_m, 1.0, 1e-4);
  EXPECT_THROW(CaveContactCheck(scene, 0.0), std::invalid_argument);
}

TEST(PairContact, BodiesAndTheCylinderModelByTheirClosedForms) {
  const PairContact close = pair_contact({0, 0, 0}, {0.5, 0, 0}, 0.3, 0.5, 0.6);
  EXPECT_DOUBLE_EQ(close.distance_m, 0.5);
  EXPECT_TRUE(close.bodies_overlap);
  EXPECT_TRUE(close.inside_cylinders);
  const PairContact stacked = pair_contact({0, 0, 0}, {0.9, 0, 0.5}, 0.3, 0.5, 0.6);
  EXPECT_FALSE(stacked.bodies_overlap);   // 1.03 m apart
  EXPECT_TRUE(stacked.inside_cylinders);  // 0.9 < 1.0 across, 0.5 < 0.6 up
  EXPECT_FALSE(pair_contact({0, 0, 0}, {0.9, 0, 0.7}, 0.3, 0.5, 0.6).inside_cylinders);
}

TEST(ResamplePath, InterpolatesLinearlyAndHoldsTheEnds) {
  const std::vector<PathPoint> path = {{1.0, {0, 0, 0}}, {2.0, {2, 0, 0}}, {4.0, {2, 4, 0}}};
  const auto p = resample_path(path, {0.0, 1.0, 1.25, 2.0, 3.0, 5.0});
  ASSERT_EQ(p.size(), 6u);
  EXPECT_TRUE(p[0].isApprox(Eigen::Vector3d(0, 0, 0)));
  EXPECT_TRUE(p[1].isApprox(Eigen::Vector3d(0, 0, 0)));
  EXPECT_TRUE(p[2].isApprox(Eigen::Vector3d(0.5, 0, 0)));
  EXPECT_TRUE(p[3].isApprox(Eigen::Vector3d(2, 0, 0)));
  EXPECT_TRUE(p[4].isApprox(Eigen::Vector3d(2, 2, 0)));
  EXPECT_TRUE(p[5].isApprox(Eigen::Vector3d(2, 4, 0)));
  EXPECT_THROW((void)resample_path({}, {0.0}), std::invalid_argument);
}

TEST(CountContacts, TwoRobotsFlyingHeadOnCountTheSamplesTheirDistanceFormulaGives) {
  const sim::RayScene scene(sim::make_box({40, 40, 40}));
  const CaveContactCheck cave(scene, 0.275);
  // A at x = -2 + t, B at x = 2 - t, sampled every 0.1 s over [0, 4]: distance |4 - 2 t|.
  std::vector<double> times;
  std::vector<std::vector<Eigen::Vector3d>> paths(2);
  for (int k = 0; k <= 40; ++k) {
    const double t = 0.1 * k;
    times.push_back(t);
    paths[0].push_back({-2 + t, 0, 0});
    paths[1].push_back({2 - t, 0, 0});
  }
  const ContactCounts c = count_contacts(cave, paths, times, 0.275, 0.49, 0.6);
  EXPECT_EQ(c.cave_collisions, 0u);
  EXPECT_EQ(c.robot_collisions, 5u);     // |4 - 2t| < 0.55: t in (1.725, 2.275) -> 1.8 .. 2.2
  EXPECT_EQ(c.cylinder_violations, 9u);  // |4 - 2t| < 0.98: t in (1.51, 2.49) -> 1.6 .. 2.4
  EXPECT_NEAR(c.min_robot_distance_m, 0.0, 1e-9);
  ASSERT_EQ(c.min_wall_clearance_m.size(), 2u);
  EXPECT_DOUBLE_EQ(c.min_wall_clearance_m[0], kProbeRangeM);
  EXPECT_DOUBLE_EQ(c.first_collision_time[1], -1.0);
  // One robot flown into the wall at x = 20 from t = 1: its first contact is the sample that crosses.
  std::vector<std::vector<Eigen::Vector3d>> wall(1);
  for (int k = 0; k <= 40; ++k) wall[0].push_back({k < 10 ? 19.0 : 21.0, 0, 0});
  const ContactCounts w = count_contacts(cave, wall, times, 0.275, 0.49, 0.6);
  EXPECT_EQ(w.robot_cave_collisions[0], 1u);  // 21 m is 1 m outside the wall: only the crossing counts
  EXPECT_DOUBLE_EQ(w.first_collision_time[0], 0.1 * 10);
  EXPECT_THROW((void)count_contacts(cave, {{Eigen::Vector3d::Zero()}}, times, 0.275, 0.49, 0.6),
               std::invalid_argument);
}

}  // namespace
}  // namespace speleo::explore
