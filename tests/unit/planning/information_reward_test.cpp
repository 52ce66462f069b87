#include "speleo/planning/information_reward.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "planning_test_grids.hpp"
#include "speleo/planning/primitive_library.hpp"

namespace speleo::planning {
namespace {

/// Brute force: every voxel of the window that the segment [0, length] (clipped to the window) passes
/// through, by slab tests, in order of entry, at the middle of its chord; probabilities from the log-odds
/// with saturated voxels certain.
BeamCells brute_beam(const occupancy::OccupancyGrid& grid, const Eigen::Vector3d& o,
                     const Eigen::Vector3d& dir, double range) {
  struct Hit {
    double t0, t1;
    std::uint32_t index;
  };
  std::vector<Hit> hits;
  for (std::uint32_t i = 0; i < grid.size(); ++i) {
    const Eigen::Vector3d lo = grid.lattice().corner(grid.key(i));
    const Eigen::Vector3d hi = lo + Eigen::Vector3d::Constant(grid.resolution());
    double t0 = 0.0, t1 = range;
    for (int a = 0; a < 3; ++a) {
      if (dir[a] == 0.0) {
        if (o[a] < lo[a] || o[a] >= hi[a]) t0 = t1 + 1.0;
        continue;
      }
      double u0 = (lo[a] - o[a]) / dir[a], u1 = (hi[a] - o[a]) / dir[a];
      if (u0 > u1) std::swap(u0, u1);
      t0 = std::max(t0, u0);
      t1 = std::min(t1, u1);
    }
    if (t1 - t0 > 1e-9) hits.push_back({t0, t1, i});
  }
  std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.t0 < b.t0; });
  BeamCells b;
  b.end_distance = hits.empty() ? 0.0 : hits.back().t1;
  for (const Hit& h : hits) {
    const float l = grid.log_odds(h.index);
    double p = 1.0 / (1.0 + std::exp(-static_cast<double>(l)));
    if (l <= grid.clamp_min_log_odds()) p = 0.0;
    if (l >= grid.clamp_max_log_odds()) p = 1.0;
    b.distance.push_back(0.5 * (h.t0 + h.t1));
    b.probability.push_back(p);
    if (p == 1.0) break;
  }
  return b;
}

/// A small grid: random log-odds (unknown, saturated free, partly observed, a few saturated hits).
occupancy::OccupancyGrid random_small_grid(std::uint32_t seed) {
  occupancy::OccupancyGrid grid = test::make_grid({24, 20, 16}, 0.1, Eigen::Vector3d(0.4, 0.1, -0.05));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::uint32_t i = 0; i < grid.size(); ++i) {
    const double x = u(rng);
    float l = 0.0f;
    if (x < 0.3)
      l = grid.clamp_min_log_odds();
    else if (x < 0.6)
      l = static_cast<float>(-1.5 + 2.0 * u(rng));
    else if (x < 0.62)
      l = grid.clamp_max_log_odds();
    grid.set_log_odds(i, l);
  }
  return grid;
}

TEST(InformationReward, BeamCellsAreTheVoxelsTheBeamCrosses) {
  const occupancy::OccupancyGrid grid = random_small_grid(1);
  DepthSensorModel sensor;
  sensor.max_range = 3.0;
  const InformationReward reward(grid, sensor);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d o = grid.centre() + Eigen::Vector3d(0.8 * u(rng), 0.6 * u(rng), 0.5 * u(rng));
    const Eigen::Vector3d dir = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const BeamCells fast = reward.beam_cells(o, dir);
    const BeamCells brute = brute_beam(grid, o, dir, sensor.max_range);
    ASSERT_EQ(fast.distance.size(), brute.distance.size()) << "trial " << trial;
    EXPECT_NEAR(fast.end_distance, brute.end_distance, 1e-9);
    for (std::size_t i = 0; i < fast.distance.size(); ++i) {
      EXPECT_NEAR(fast.distance[i], brute.distance[i], 1e-9);
      EXPECT_NEAR(fast.probability[i], brute.probability[i], 1e-6);
    }
  }
}

TEST(InformationReward, BeamMatchesTheDirectFormulaOnSmallGrids) {
  for (std::uint32_t seed : {3u, 4u}) {
    const occupancy::OccupancyGrid grid = random_small_grid(seed);
    DepthSensorModel sensor;
    sensor.max_range = 2.0;  // short beams: the reference's products stay far from underflow
    InformationOptions full;
    full.truncation_sigmas = 0.0;
    InformationReward exact(grid, sensor, full);
    InformationReward truncated(grid, sensor);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    double sum = 0.0;
    for (int trial = 0; trial < 200; ++trial) {
      const Eigen::Vector3d o = grid.centre() + Eigen::Vector3d(0.8 * u(rng), 0.6 * u(rng), 0.5 * u(rng));
      const Eigen::Vector3d dir = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
      const BeamCells brute = brute_beam(grid, o, dir, sensor.max_range);
      if (brute.distance.empty()) continue;
      const double ref = csqmi_beam_reference(brute, 0.05);
      ASSERT_TRUE(std::isfinite(ref));
      EXPECT_NEAR(exact.beam(o, dir), ref, 1e-6 * std::max(1.0, ref)) << "trial " << trial;
      EXPECT_NEAR(truncated.beam(o, dir), ref, 0.011 * std::max(0.05, ref)) << "trial " << trial;
      sum += ref;
    }
    EXPECT_GT(sum, 5.0);
  }
}

TEST(InformationReward, NoInformationInSaturatedSpaceMoreFacingTheUnknown) {
  // Saturated free everywhere, a saturated wall at x > 2.5 with an opening to unknown space behind it.
  occupancy::OccupancyGrid grid = test::make_grid({60, 40, 24}, 0.1, Eigen::Vector3d(1.0, 0.0, 0.0));
  test::fill(grid, grid.clamp_min_log_odds(), [](const Eigen::Vector3d&) { return true; });
  test::fill(grid, grid.clamp_max_log_odds(),
             [](const Eigen::Vector3d& c) { return c.x() > 2.5 && c.x() < 2.7; });
  CountedCells counted(grid.size());
  {
    InformationReward reward(grid);
    for (double yaw : {0.0, 1.5, 3.1}) {
      const geometry::Pose pose = geometry::Pose::from_xyz_rpy(0.5, 0.0, 0.0, 0.0, 0.0, yaw);
      EXPECT_EQ(reward.at_pose(pose, counted), 0.0) << yaw;
    }
  }
  test::fill(grid, 0.0f, [](const Eigen::Vector3d& c) { return c.x() > 2.5 && std::abs(c.y()) < 0.6; });
  InformationReward reward(grid);
  counted.clear();
  const double facing = reward.at_pose(geometry::Pose::from_xyz_rpy(0.5, 0.0, 0.0, 0.0, 0.0, 0.0), counted);
  counted.clear();
  const double away = reward.at_pose(geometry::Pose::from_xyz_rpy(0.5, 0.0, 0.0, 0.0, 0.0, M_PI), counted);
  EXPECT_GT(facing, 1.0);
  EXPECT_EQ(away, 0.0);
}

TEST(InformationReward, RedundantBeamsAreSkipped) {
  occupancy::OccupancyGrid grid = test::make_grid({60, 40, 24}, 0.1, Eigen::Vector3d(1.0, 0.0, 0.0));
  test::fill(grid, grid.clamp_min_log_odds(), [](const Eigen::Vector3d& c) { return c.x() < 1.5; });
  const geometry::Pose pose = geometry::Pose::from_xyz_rpy(0.5, 0.0, 0.0, 0.0, 0.0, 0.2);
  InformationReward reward(grid);
  CountedCells counted(grid.size());
  std::vector<std::uint32_t> newly;
  const double first = reward.at_pose(pose, counted, &newly);
  EXPECT_GT(first, 1.0);
  EXPECT_FALSE(newly.empty());
  for (std::uint32_t i : newly) EXPECT_TRUE(counted.contains(i));
  const std::size_t evaluated = reward.stats().beams_evaluated;
  EXPECT_EQ(reward.at_pose(pose, counted), 0.0);  // the same beams again: all redundant
  EXPECT_EQ(reward.stats().beams_evaluated, evaluated);
  EXPECT_GT(reward.stats().beams_skipped, 0u);
  counted.clear();
  EXPECT_DOUBLE_EQ(reward.at_pose(pose, counted), first);  // a fresh context counts them again
  // Never skipping: the sum of the beams' CSQMI, beam by beam.
  InformationOptions never;
  never.redundant_fraction = 2.0;
  InformationReward all(grid, {}, never);
  counted.clear();
  double sum = 0.0;
  const Eigen::Matrix3d r = pose.rotation() * all.sensor().body_from_optical;
  for (const Eigen::Vector3d& d : all.sensor().beam_directions()) sum += all.beam(pose.translation(), r * d);
  counted.clear();
  EXPECT_NEAR(all.at_pose(pose, counted), sum, 1e-9 * sum);
  EXPECT_GE(sum, first);
}

TEST(CountedCells, BehavesAsASetAcrossClears) {
  CountedCells cells(50001);
  std::set<std::uint32_t> oracle;
  std::mt19937 rng(12);
  std::uniform_int_distribution<std::uint32_t> u(0, 50000);
  for (int round = 0; round < 5; ++round) {
    for (int i = 0; i < 3000; ++i) {
      const std::uint32_t v = u(rng);
      if (i % 3 == 0) {
        EXPECT_EQ(cells.contains(v), oracle.count(v) == 1);
      } else {
        cells.insert(v);
        oracle.insert(v);
      }
    }
    for (std::uint32_t v : oracle) ASSERT_TRUE(cells.contains(v));
    cells.clear();
    for (std::uint32_t v : oracle) ASSERT_FALSE(cells.contains(v));
    oracle.clear();
  }
}

TEST(InformationReward, ViewPosesAlongAPrimitive) {
  const occupancy::OccupancyGrid grid = test::make_grid({40, 40, 20});
  const InformationReward reward(grid);
  const PrimitiveLibrary library;
  Action a;
  a.body_velocity = Eigen::Vector3d(1.0, 0.0, 0.0);
  a.yaw_rate = 0.5;
  const MotionPrimitive p = library.unchecked(FlatState{}, a);
  const std::vector<geometry::Pose> poses = reward.view_poses(p);
  ASSERT_EQ(poses.size(), 2u);  // 1 s and the end (2 s)
  EXPECT_NEAR(poses[1].distance_to(p.end().body_pose()), 0.0, 1e-12);
  EXPECT_NEAR(poses[0].distance_to(p.state_at(1.0).body_pose()), 0.0, 1e-12);
}

}  // namespace
}  // namespace speleo::planning
