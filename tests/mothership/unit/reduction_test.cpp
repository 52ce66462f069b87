/// @file reduction_test.cpp
/// @brief Component reduction against closed forms and a brute-force search.

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

#include "speleo/mothership/component_reducer.hpp"
#include "speleo/mothership/global_map.hpp"

namespace speleo::mothership {
namespace {

MapComponent make(const Eigen::Vector3f& mean, const Eigen::Matrix3f& cov, double mass, std::uint32_t kf) {
  MapComponent c;
  c.mean = mean;
  c.cov = cov;
  c.mass = mass;
  c.keyframe = kf;
  EXPECT_TRUE(refresh_derived(c));
  return c;
}

Eigen::Matrix3f random_spd(std::mt19937_64& rng, float scale) {
  std::normal_distribution<float> n;
  Eigen::Matrix3f a;
  for (int i = 0; i < 9; ++i) a.data()[i] = n(rng);
  return scale * scale * (a * a.transpose() + 0.1f * Eigen::Matrix3f::Identity());
}

TEST(MergeTest, PreservesTheMixtureMoments) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    std::normal_distribution<float> n;
    const MapComponent a = make({n(rng), n(rng), n(rng)}, random_spd(rng, 0.3f), 1.0 + trial, 0);
    const MapComponent b = make({n(rng), n(rng), n(rng)}, random_spd(rng, 0.3f), 7.0, 1);
    // Oracle: first and second raw moments of the two-component mixture.
    const double wa = a.mass / (a.mass + b.mass), wb = 1.0 - wa;
    const Eigen::Vector3d ma = a.mean.cast<double>(), mb = b.mean.cast<double>();
    const Eigen::Vector3d mean = wa * ma + wb * mb;
    const Eigen::Matrix3d second =
        wa * (a.cov.cast<double>() + ma * ma.transpose()) + wb * (b.cov.cast<double>() + mb * mb.transpose());
    const Eigen::Matrix3d cov = second - mean * mean.transpose();
    MapComponent m = a;
    merge_into(m, b);
    EXPECT_NEAR((m.mean.cast<double>() - mean).norm(), 0.0, 1e-5);
    EXPECT_NEAR((m.cov.cast<double>() - cov).norm(), 0.0, 1e-4 * cov.norm());
    EXPECT_DOUBLE_EQ(m.mass, a.mass + b.mass);
    EXPECT_EQ(m.merges, 2u);
    EXPECT_EQ(m.keyframe, b.mass > a.mass ? 1u : 0u);
  }
}

TEST(MergeTest, CostIsZeroForTwinsAndMatchesTheClosedFormForAShift) {
  const Eigen::Matrix3f cov = Eigen::Vector3f(0.04f, 0.01f, 0.0025f).asDiagonal();
  const MapComponent a = make({1, 2, 3}, cov, 5.0, 0);
  EXPECT_NEAR(merge_cost(a, a), 0.0, 1e-6);
  // Equal masses, shift d along x (sigma_x = 0.2): |Sigma| grows by (1 + d^2 / (4 sigma_x^2)).
  for (const float d : {0.05f, 0.1f, 0.3f}) {
    const MapComponent b = make({1 + d, 2, 3}, cov, 5.0, 1);
    const double expected = 0.5 * std::log(1.0 + d * d / (4.0 * 0.04));
    EXPECT_NEAR(merge_cost(a, b), expected, 1e-5) << d;
  }
}

TEST(MergeTest, CostIsNeverNegative) {
  std::mt19937_64 rng(11);
  std::normal_distribution<float> n;
  for (int i = 0; i < 200; ++i) {
    const MapComponent a = make({n(rng), n(rng), n(rng)}, random_spd(rng, 0.2f), 1.0 + i % 5, 0);
    const MapComponent b = make({n(rng), n(rng), n(rng)}, random_spd(rng, 0.2f), 2.0, 1);
    EXPECT_GE(merge_cost(a, b), -1e-6);
  }
}

/// A keyframe of @p k small Gaussians on the plane x = 2 (y, z in [0, 4)), weights 1 / k.
gmm::KeyframeGmm wall_keyframe(std::mt19937_64& rng, int k, float jitter) {
  std::uniform_real_distribution<float> u(0.0f, 4.0f);
  std::normal_distribution<float> n(0.0f, jitter);
  std::vector<gmm::Gaussian> gs;
  for (int i = 0; i < k; ++i) {
    gmm::Gaussian g;
    g.weight = 1.0f / static_cast<float>(k);
    g.mean = Eigen::Vector3f(2.0f + n(rng), u(rng), u(rng));
    g.cov = Eigen::Vector3f(0.0004f, 0.01f, 0.01f).asDiagonal();
    gs.push_back(g);
  }
  return {gmm::GaussianMixture(gs, 10000), geometry::Pose()};
}

TEST(GlobalMapTest, RevisitingTheSameKeyframeAddsNoComponents) {
  std::mt19937_64 rng(5);
  const gmm::KeyframeGmm kf = wall_keyframe(rng, 100, 0.0f);
  ReductionOptions on;
  GlobalMap reduced(on);
  ReductionOptions off;
  off.enabled = false;
  GlobalMap full(off);
  for (int i = 0; i < 10; ++i) {
    (void)reduced.add_keyframe(1, static_cast<std::uint64_t>(i), 0, kf);
    (void)full.add_keyframe(1, static_cast<std::uint64_t>(i), 0, kf);
  }
  EXPECT_EQ(full.component_count(), 1000u);
  EXPECT_EQ(reduced.component_count(), 100u);  // each revisit merges every component into its twin
  EXPECT_EQ(reduced.keyframe_count(), 10u);
  double mass = 0.0;
  for (const MapComponent& c : reduced.data().components) mass += c.mass;
  EXPECT_NEAR(mass, 10.0 * 10000.0, 1e-6 * 10.0 * 10000.0);  // mass is conserved (float weights)
}

TEST(GlobalMapTest, DisjointKeyframesAreNotMerged) {
  std::mt19937_64 rng(6);
  GlobalMap map;
  gmm::KeyframeGmm a = wall_keyframe(rng, 50, 0.0f);
  const gmm::KeyframeGmm b{a.mixture.transformed(geometry::Pose::from_xyz_rpy(20, 0, 0, 0, 0, 0)),
                           geometry::Pose()};
  (void)map.add_keyframe(1, 0, 0, a);
  const FuseStats s = map.add_keyframe(2, 0, 0, b);
  EXPECT_EQ(s.merged, 0u);
  EXPECT_EQ(map.component_count(), 100u);
}

TEST(GlobalMapTest, SpatialHashFindsWhatABruteForceSearchFinds) {
  // Small covariances keep every gated candidate within one hash cell of the new mean, so a hash with 0.5 m
  // cells must make exactly the decisions of one covering everything (brute force over all components).
  std::mt19937_64 rng(9);
  ReductionOptions hashed;
  hashed.max_divergence = 0.2;
  ReductionOptions brute = hashed;
  brute.hash_cell_m = 1000.0;
  GlobalMap a(hashed), b(brute);
  for (int i = 0; i < 30; ++i) {
    const gmm::KeyframeGmm kf = wall_keyframe(rng, 60, 0.01f);
    const FuseStats sa = a.add_keyframe(1, static_cast<std::uint64_t>(i), 0, kf);
    const FuseStats sb = b.add_keyframe(1, static_cast<std::uint64_t>(i), 0, kf);
    ASSERT_EQ(sa.merged, sb.merged) << "keyframe " << i;
  }
  EXPECT_EQ(a.data().digest(), b.data().digest());
  EXPECT_LT(a.component_count(), 30u * 60u);  // the test exercises merging
}

TEST(GlobalMapTest, SameKeyframesInTheSameOrderGiveTheSameMap) {
  std::mt19937_64 r1(12), r2(12);
  GlobalMap a, b;
  for (int i = 0; i < 20; ++i) {
    (void)a.add_keyframe(1, static_cast<std::uint64_t>(i), 0, wall_keyframe(r1, 40, 0.02f));
    (void)b.add_keyframe(1, static_cast<std::uint64_t>(i), 0, wall_keyframe(r2, 40, 0.02f));
  }
  EXPECT_EQ(a.data().digest(), b.data().digest());
}

TEST(GlobalMapTest, MixtureSamplesAndPerRobotViews) {
  std::mt19937_64 rng(13);
  GlobalMap map;
  const gmm::KeyframeGmm a = wall_keyframe(rng, 30, 0.0f);
  const gmm::KeyframeGmm b{a.mixture.transformed(geometry::Pose::from_xyz_rpy(10, 0, 0, 0, 0, 0)),
                           geometry::Pose()};
  (void)map.add_keyframe(1, 0, 0, a);
  (void)map.add_keyframe(2, 0, 0, b);
  const gmm::KeyframeGmm all = map.data().mixture();
  EXPECT_EQ(all.mixture.size(), 60u);
  EXPECT_TRUE(all.mixture.validate().empty());
  EXPECT_EQ(map.data().mixture(2).mixture.size(), 30u);
  std::mt19937_64 srng(1);
  const SampledPoints pts = sample_points(map.data(), 2000, srng, 2);
  ASSERT_EQ(pts.points.size(), 2000u);
  for (std::size_t i = 0; i < pts.points.size(); ++i) {
    EXPECT_EQ(pts.robot_ids[i], 2u);
    EXPECT_NEAR(pts.points[i].x(), 12.0f, 0.15f);  // robot 2's wall is at x = 12 (sigma_x = 0.02)
  }
}

TEST(OccupancyQueryTest, WallIsOccupiedAndTheSpaceBeforeItFree) {
  // A wall at x = 2 seen from the origin: voxels on it occupied, voxels on the way free (closed form
  // geometry).
  std::mt19937_64 rng(14);
  GlobalMap map;
  gmm::KeyframeGmm kf = wall_keyframe(rng, 200, 0.0f);
  kf.sensor_pose = geometry::Pose::from_xyz_rpy(0, 2, 2, 0, 0, 0);
  (void)map.add_keyframe(1, 0, 0, kf);
  OccupancyQuery q;
  q.min = Eigen::Vector3d(-0.5, -0.5, -0.5);
  q.max = Eigen::Vector3d(3, 4.5, 4.5);
  q.resolution = 0.1;
  const occupancy::OccupancyGrid grid = occupancy_in_box(map.data(), q);
  std::size_t occupied = 0, occupied_off_wall = 0;
  for (std::uint32_t i = 0; i < grid.size(); ++i) {
    if (grid.occupancy(i) != occupancy::Occupancy::occupied) continue;
    ++occupied;
    if (std::abs(grid.voxel_centre(i).x() - 2.0) > 0.15) ++occupied_off_wall;
  }
  EXPECT_GT(occupied, 300u);
  EXPECT_LT(occupied_off_wall, occupied / 100);
  const auto mid = grid.index_of(Eigen::Vector3d(1.0, 2.0, 2.0));
  ASSERT_TRUE(mid.has_value());
  EXPECT_EQ(grid.occupancy(*mid), occupancy::Occupancy::free);
  q.max_voxels = 1000;
  EXPECT_THROW((void)occupancy_in_box(map.data(), q), std::invalid_argument);
}

}  // namespace
}  // namespace speleo::mothership
