#include "speleo/baselines/fidelity.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace speleo::baselines {
namespace {

VoxelSet set_of(std::vector<std::array<int, 3>> keys) {
  VoxelSet s;
  for (const auto& k : keys) s.keys.push_back(pack_key(k[0], k[1], k[2]));
  s.normalise();
  return s;
}

TEST(Fidelity, PackedKeysRoundTripAndOrder) {
  for (const occupancy::VoxelKey k :
       {occupancy::VoxelKey(0, 0, 0), occupancy::VoxelKey(-1, 5, -kMaxPackedKey),
        occupancy::VoxelKey(kMaxPackedKey, -kMaxPackedKey, 17)}) {
    EXPECT_EQ(unpack_key(pack_key(k.x(), k.y(), k.z())), k);
  }
  EXPECT_LT(pack_key(5, 0, 0), pack_key(0, 1, 0));
  EXPECT_LT(pack_key(0, 5, 0), pack_key(0, 0, 1));
}

TEST(Fidelity, ScoresOfAHandCase) {
  // predicted {a, b, c}, truth {b, c, d, e}: TP 2, FP 1, FN 2; P = 2/3, R = 1/2, F1 = 2*2/(2*2+1+2) = 4/7.
  const VoxelSet predicted = set_of({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}});
  const VoxelSet truth = set_of({{1, 0, 0}, {2, 0, 0}, {0, 1, 0}, {-3, 0, 7}});
  const OccupancyScores s = score_occupancy(predicted, truth);
  EXPECT_EQ(s.true_positives, 2u);
  EXPECT_EQ(s.false_positives, 1u);
  EXPECT_EQ(s.false_negatives, 2u);
  EXPECT_DOUBLE_EQ(s.precision, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.recall, 0.5);
  EXPECT_DOUBLE_EQ(s.f1, 4.0 / 7.0);
  EXPECT_DOUBLE_EQ(score_occupancy(truth, truth).f1, 1.0);
  EXPECT_DOUBLE_EQ(score_occupancy(VoxelSet{}, truth).f1, 0.0);
  EXPECT_DOUBLE_EQ(score_occupancy(VoxelSet{}, VoxelSet{}).f1, 1.0);
}

TEST(Fidelity, VoxelsOfPointsUseFloorOnTheLattice) {
  const occupancy::Lattice lattice(0.5);
  const std::vector<Eigen::Vector3f> pts = {{0.1f, 0.1f, 0.1f},
                                            {0.4f, 0.2f, 0.3f},  // same voxel
                                            {-0.1f, 0.0f, 0.0f},
                                            {1.2f, -1.2f, 0.6f},
                                            {NAN, 0.0f, 0.0f}};
  const VoxelSet s = voxels_of_points(pts, lattice);
  EXPECT_EQ(s.keys, set_of({{0, 0, 0}, {-1, 0, 0}, {2, -3, 1}}).keys);
}

TEST(Fidelity, OccupiedVoxelsOfAGridLeaveUnknownAndFreeOut) {
  occupancy::OccupancyGridOptions o;
  o.resolution = 0.1;
  o.dims = {4, 4, 4};
  occupancy::OccupancyGrid grid(o);
  grid.move_to(occupancy::VoxelKey(-2, 0, 1));
  grid.set_log_odds(grid.index(1, 2, 3), 0.85f);  // occupied
  grid.set_log_odds(grid.index(0, 0, 0), -0.4f);  // free
  grid.set_log_odds(grid.index(3, 3, 0), 2.0f);   // occupied
  EXPECT_EQ(occupied_voxels(grid).keys, set_of({{-1, 2, 4}, {1, 3, 1}}).keys);
}

double brute_nearest(const std::vector<Eigen::Vector3f>& cloud, const Eigen::Vector3f& q) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& p : cloud) best = std::min(best, (p - q).cast<double>().squaredNorm());
  return best;
}

TEST(Fidelity, KdTreeMatchesBruteForce) {
  std::mt19937_64 rng(11);
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<Eigen::Vector3f> cloud;
  for (int i = 0; i < 700; ++i)
    cloud.emplace_back(g(rng), 0.1f * g(rng), std::round(3 * g(rng)));  // ties too
  const KdTree tree(cloud);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3f q(2 * g(rng), g(rng), g(rng));
    EXPECT_EQ(tree.nearest_squared_distance(q), brute_nearest(cloud, q));
  }
  EXPECT_EQ(KdTree(std::vector<Eigen::Vector3f>{}).nearest_squared_distance(Eigen::Vector3f::Zero()),
            std::numeric_limits<double>::infinity());
}

TEST(Fidelity, ChamferMatchesBruteForceOnSmallClouds) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<Eigen::Vector3f> a, b;
  for (int i = 0; i < 150; ++i) a.emplace_back(u(rng), u(rng), u(rng));
  for (int i = 0; i < 90; ++i) b.emplace_back(u(rng) + 0.3f, u(rng), 0.5f * u(rng));
  double ab = 0.0, ba = 0.0;
  for (const auto& p : a) ab += std::sqrt(brute_nearest(b, p));
  for (const auto& p : b) ba += std::sqrt(brute_nearest(a, p));
  ab /= a.size();
  ba /= b.size();
  const ChamferDistance c = chamfer_distance(a, b);
  EXPECT_NEAR(c.a_to_b, ab, 1e-12);
  EXPECT_NEAR(c.b_to_a, ba, 1e-12);
  EXPECT_NEAR(c.symmetric, ab + ba, 1e-12);
  // Closed form: two single points 0.3 apart give 0.3 each way.
  const ChamferDistance two =
      chamfer_distance(std::vector<Eigen::Vector3f>{{0, 0, 0}}, std::vector<Eigen::Vector3f>{{0.3f, 0, 0}});
  EXPECT_NEAR(two.symmetric, 2 * 0.3, 1e-7);
  EXPECT_THROW((void)chamfer_distance(std::vector<Eigen::Vector3f>{}, b), std::invalid_argument);
}

}  // namespace
}  // namespace speleo::baselines
