// Team coverage against a brute-force count: every voxel box tested against every segment (slab test).
#include "speleo/explore/team_coverage.hpp"

#include "speleo/explore/observed_voxels.hpp"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

namespace speleo::explore {
namespace {

/// Whether the segment a-b touches the closed box [lo, hi] (slab test).
bool segment_touches_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& lo,
                         const Eigen::Vector3d& hi) {
  double t0 = 0.0, t1 = 1.0;
  for (int i = 0; i < 3; ++i) {
    const double d = b[i] - a[i];
    if (d == 0.0) {
      if (a[i] < lo[i] || a[i] > hi[i]) return false;
      continue;
    }
    double u = (lo[i] - a[i]) / d, v = (hi[i] - a[i]) / d;
    if (u > v) std::swap(u, v);
    t0 = std::max(t0, u);
    t1 = std::min(t1, v);
  }
  return t0 <= t1;
}

sim::VoxelGrid tiny_world(std::uint32_t seed) {
  sim::VoxelGrid g;
  g.resolution_m = 0.3;
  g.origin = Eigen::Vector3d(-1.0, 0.5, -0.4);
  g.size = Eigen::Vector3i(9, 7, 5);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> state(0, 2);
  for (int i = 0; i < g.size.prod(); ++i) g.cells.push_back(static_cast<sim::VoxelState>(state(rng)));
  return g;
}

TEST(TeamCoverage, MatchesABruteForceCountOnATinyWorld) {
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    const sim::VoxelGrid g = tiny_world(seed);
    TeamCoverage coverage(g);
    std::mt19937 rng(seed + 10);
    // Rays start inside and outside the grid and end inside and outside it.
    std::uniform_real_distribution<double> x(-2.0, 2.5), y(-0.5, 3.5), z(-1.5, 2.0);
    std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> rays;
    for (int r = 0; r < 40; ++r) {
      rays.push_back({{x(rng), y(rng), z(rng)}, {x(rng), y(rng), z(rng)}});
      (void)coverage.add_ray(rays.back().first, rays.back().second);
      // Brute force after every ray: the voxels some ray so far touches, free or occupied ones counted.
      std::size_t seen = 0, targets = 0;
      for (int k = 0; k < g.size.z(); ++k) {
        for (int j = 0; j < g.size.y(); ++j) {
          for (int i = 0; i < g.size.x(); ++i) {
            if (g.at(i, j, k) == sim::VoxelState::outside) continue;
            ++targets;
            const Eigen::Vector3d lo = g.origin + Eigen::Vector3d(i, j, k) * g.resolution_m;
            const Eigen::Vector3d hi = lo + Eigen::Vector3d::Constant(g.resolution_m);
            bool touched = false;
            for (const auto& [a, b] : rays) touched = touched || segment_touches_box(a, b, lo, hi);
            seen += touched ? 1 : 0;
            ASSERT_EQ(coverage.seen(g.index(i, j, k)), touched)
                << "seed " << seed << " ray " << r << " voxel " << i << "," << j << "," << k;
          }
        }
      }
      ASSERT_EQ(coverage.observed(), seen);
      ASSERT_EQ(coverage.targets(), targets);
      ASSERT_DOUBLE_EQ(coverage.coverage(), static_cast<double>(seen) / static_cast<double>(targets));
    }
    EXPECT_GT(coverage.coverage(), 0.1);
  }
}

TEST(TeamCoverage, ReportsFreshVoxelsOnce) {
  sim::VoxelGrid g;
  g.resolution_m = 1.0;
  g.size = Eigen::Vector3i(4, 1, 1);
  g.cells = {sim::VoxelState::free, sim::VoxelState::outside, sim::VoxelState::occupied,
             sim::VoxelState::free};
  TeamCoverage c(g);
  EXPECT_EQ(c.add_ray({0.5, 0.5, 0.5}, {2.5, 0.5, 0.5}), 2u);  // free, (outside), occupied
  EXPECT_EQ(c.add_ray({0.5, 0.5, 0.5}, {3.5, 0.5, 0.5}), 1u);  // only the last is new
  EXPECT_DOUBLE_EQ(c.coverage(), 1.0);
  EXPECT_EQ(c.add_ray({9, 9, 9}, {10, 10, 10}), 0u);  // misses the grid
}

TEST(TeamCoverage, RefusesAnEmptyTruth) {
  sim::VoxelGrid g;
  g.resolution_m = 1.0;
  g.size = Eigen::Vector3i(1, 1, 1);
  g.cells = {sim::VoxelState::outside};
  EXPECT_THROW(TeamCoverage{g}, std::invalid_argument);
}

TEST(ObservedVoxels, MarksTheVoxelsTeamCoverageMarksForTheSameRays) {
  // What a robot records over DDS (--mode dds) is scored as the fast mode scores its rays: every voxel the
  // team's coverage marks (free, occupied or outside) is in the robot's fresh list, once, and no other.
  for (std::uint32_t seed : {4u, 5u}) {
    const sim::VoxelGrid g = tiny_world(seed);
    TeamCoverage coverage(g);
    ObservedVoxels observed(CoverageLattice::of(g));
    std::mt19937 rng(seed + 20);
    std::uniform_real_distribution<double> x(-2.0, 2.5), y(-0.5, 3.5), z(-1.5, 2.0);
    std::vector<std::uint32_t> fresh;
    for (int scan = 0; scan < 10; ++scan) {
      const Eigen::Vector3d origin(x(rng), y(rng), z(rng));
      std::vector<Eigen::Vector3f> points;
      for (int p = 0; p < 8; ++p) points.emplace_back(Eigen::Vector3d(x(rng), y(rng), z(rng)).cast<float>());
      (void)coverage.add_scan(origin, points);
      const std::size_t before = fresh.size();
      const std::size_t added = observed.add_scan(origin, points, fresh);
      EXPECT_EQ(added, fresh.size() - before);
    }
    std::vector<std::uint32_t> sorted = fresh;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end()) << "an index twice";
    std::size_t targets_seen = 0;
    for (std::size_t i = 0; i < g.cells.size(); ++i) {
      const bool in_list = std::binary_search(sorted.begin(), sorted.end(), static_cast<std::uint32_t>(i));
      ASSERT_EQ(observed.seen(i), in_list) << i;
      if (in_list && g.cells[i] != sim::VoxelState::outside) ++targets_seen;
    }
    EXPECT_EQ(targets_seen, coverage.observed());
    EXPECT_EQ(observed.observed(), fresh.size());
    EXPECT_GT(fresh.size(), 10u);
  }
}

TEST(ObservedVoxels, RefusesABadLattice) {
  EXPECT_THROW(ObservedVoxels(CoverageLattice{Eigen::Vector3d::Zero(), Eigen::Vector3i(0, 1, 1), 0.25}),
               std::invalid_argument);
  EXPECT_THROW(ObservedVoxels(CoverageLattice{Eigen::Vector3d::Zero(), Eigen::Vector3i(1, 1, 1), 0.0}),
               std::invalid_argument);
}

}  // namespace
}  // namespace speleo::explore
