#include "speleo/baselines/octomap_baseline.hpp"

#include <map>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "speleo/occupancy/occupancy_grid.hpp"

namespace speleo::baselines {
namespace {

std::vector<Eigen::Vector3f> blob_scan(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g(0.0f, 0.15f);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(1.0f + 0.2f * g(rng), g(rng), 0.5f + g(rng));
  return pts;
}

TEST(OctoMapBaseline, StreamRoundTripsLeavesAndLogOdds) {
  OctoMapOptions o;
  o.resolution = 0.05;
  OctoMapModel tree(o);
  tree.insert_scan(Eigen::Vector3f::Zero(), blob_scan(2000, 1));
  tree.insert_scan(Eigen::Vector3f(0.1f, 0.0f, 0.0f), blob_scan(2000, 2));
  const std::vector<std::uint8_t> bytes = tree.serialise();
  ASSERT_GT(bytes.size(), 5 * tree.node_count());
  EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + 21), "# Octomap OcTree file");
  const OctoMapDecodeResult back = decode_octomap(bytes);
  ASSERT_TRUE(back) << back.error;
  EXPECT_EQ(back.value->leaf_count(), tree.leaf_count());
  EXPECT_EQ(back.value->node_count(), tree.node_count());
  EXPECT_DOUBLE_EQ(back.value->resolution(), 0.05);
  EXPECT_EQ(back.value->leaves(), tree.leaves());  // keys, depths and float log-odds all equal
  EXPECT_EQ(back.value->serialise(), bytes);
  EXPECT_EQ(back.value->occupied_voxels().keys, tree.occupied_voxels().keys);
}

TEST(OctoMapBaseline, EmptyTreeRoundTrips) {
  const OctoMapModel tree;
  const OctoMapDecodeResult back = decode_octomap(tree.serialise());
  ASSERT_TRUE(back) << back.error;
  EXPECT_EQ(back.value->leaf_count(), 0u);
}

TEST(OctoMapBaseline, OccupiedVoxelsMatchTheDenseGridOnTheSameRays) {
  const std::vector<Eigen::Vector3f> pts = blob_scan(3000, 5);
  OctoMapOptions o;
  o.resolution = 0.1;
  OctoMapModel tree(o);
  tree.insert_scan(Eigen::Vector3f::Zero(), pts);
  occupancy::OccupancyGridOptions go;
  go.resolution = 0.1;
  go.dims = {64, 64, 64};
  occupancy::OccupancyGrid grid(go);
  grid.move_to(occupancy::VoxelKey(-32, -32, -32));
  grid.insert_points(Eigen::Vector3f::Zero(), pts);
  EXPECT_EQ(tree.occupied_voxels().keys, occupied_voxels(grid).keys);
  // Every finest leaf carries the grid's log-odds for its voxel.
  for (const OctoMapLeaf& leaf : tree.leaves()) {
    if (leaf.depth != 16) continue;
    const occupancy::VoxelKey k(leaf.key[0] - 32768, leaf.key[1] - 32768, leaf.key[2] - 32768);
    const auto index = grid.index_of_key(k);
    ASSERT_TRUE(index.has_value());
    EXPECT_FLOAT_EQ(grid.log_odds(*index), leaf.log_odds);
  }
}

TEST(OctoMapBaseline, DecoderRefusesBadStreams) {
  OctoMapModel tree;
  tree.insert_scan(Eigen::Vector3f::Zero(), blob_scan(300, 9));
  const std::vector<std::uint8_t> good = tree.serialise();
  ASSERT_TRUE(decode_octomap(good));
  // Every truncation, and trailing bytes.
  for (std::size_t len = 0; len < good.size(); len += 1 + len / 16) {
    EXPECT_FALSE(decode_octomap(std::span(good.data(), len))) << len;
  }
  std::vector<std::uint8_t> longer = good;
  longer.push_back(0);
  EXPECT_FALSE(decode_octomap(longer));
  auto text = [](const std::string& s) { return std::vector<std::uint8_t>(s.begin(), s.end()); };
  EXPECT_FALSE(decode_octomap(text("garbage")));
  EXPECT_FALSE(decode_octomap(text("# Octomap OcTree file\nid ColorOcTree\nsize 0\nres 0.1\ndata\n")));
  EXPECT_FALSE(decode_octomap(text("# Octomap OcTree file\nid OcTree\nsize 0\nres -1\ndata\n")));
  EXPECT_FALSE(decode_octomap(text("# Octomap OcTree file\nid OcTree\nsize 99999999999\nres 0.1\ndata\n")));
  // A chain of nodes that each claim one child never ends above the finest level: refused at depth 16.
  std::string deep = "# Octomap OcTree file\nid OcTree\nsize 40\nres 0.1\ndata\n";
  for (int i = 0; i < 40; ++i) deep += std::string("\0\0\0\0\x01", 5);
  const OctoMapDecodeResult r = decode_octomap(text(deep));
  EXPECT_FALSE(r);
  EXPECT_NE(r.error.find("finest"), std::string::npos) << r.error;
  // A non-finite log-odds.
  std::string nan_node = "# Octomap OcTree file\nid OcTree\nsize 1\nres 0.1\ndata\n";
  nan_node += std::string("\0\0\xC0\x7F\0", 5);
  EXPECT_FALSE(decode_octomap(text(nan_node)));
}

}  // namespace
}  // namespace speleo::baselines

namespace speleo::baselines {
namespace {

/// Random voxel sets with solid blocks of one value (so that OctoMap prunes) and scattered voxels of
/// mixed values, on negative and positive keys.
std::vector<occupancy::KeyedLogOdds> random_voxels(std::mt19937_64& rng) {
  std::map<std::tuple<int, int, int>, float> cells;
  std::uniform_int_distribution<int> pos(-40, 40), edge(1, 9);
  const float values[3] = {-2.0f, 0.847f, 3.5f};
  for (int b = 0; b < 6; ++b) {
    const int x0 = pos(rng) & ~3, y0 = pos(rng) & ~3, z0 = pos(rng) & ~3, n = edge(rng);
    const float v = values[b % 3];
    for (int z = z0; z < z0 + n; ++z)
      for (int y = y0; y < y0 + n; ++y)
        for (int x = x0; x < x0 + n; ++x) cells[{x, y, z}] = v;
  }
  for (int i = 0; i < 300; ++i)
    cells[{pos(rng), pos(rng), pos(rng)}] = values[static_cast<std::size_t>(i % 3)];
  std::vector<occupancy::KeyedLogOdds> out;
  for (const auto& [k, v] : cells)
    out.push_back({occupancy::VoxelKey(std::get<0>(k), std::get<1>(k), std::get<2>(k)), v});
  return out;
}

TEST(OctoMapBaseline, StreamBytesWithoutATreeEqualTheSerialisedTree) {
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const auto voxels = random_voxels(rng);
    for (const double res : {0.025, 0.1, 0.3}) {
      OctoMapOptions o;
      o.resolution = res;
      OctoMapModel tree(o);
      ASSERT_EQ(tree.set_voxels(voxels), 0u);
      EXPECT_EQ(octomap_stream_bytes(voxels, res), tree.serialise().size()) << "trial " << trial;
      if (trial == 0) EXPECT_LT(tree.leaf_count(), voxels.size()) << "nothing was pruned";
    }
  }
  const std::vector<occupancy::KeyedLogOdds> far = {{occupancy::VoxelKey(1 << 15, 0, 0), 1.0f}};
  EXPECT_THROW((void)octomap_stream_bytes(far, 0.1), std::invalid_argument);
}

TEST(OctoMapBaseline, SetVoxelsRebuildsTheSameLeavesAsTheInsertedTree) {
  // A tree built by insertPointCloud, flattened to voxels and rebuilt with set_voxels, holds the same
  // voxels and the same stream: what a receiver of an OM change set reconstructs.
  OctoMapOptions o;
  o.resolution = 0.1;
  OctoMapModel inserted(o);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 800; ++i) pts.emplace_back(u(rng), u(rng), 2.5f + 0.2f * u(rng));
  inserted.insert_scan(Eigen::Vector3f::Zero(), pts);
  const auto voxels = inserted.voxel_values();
  OctoMapModel rebuilt(o);
  ASSERT_EQ(rebuilt.set_voxels(voxels), 0u);
  EXPECT_EQ(rebuilt.serialise(), inserted.serialise());
  EXPECT_EQ(rebuilt.occupied_voxels().keys, inserted.occupied_voxels().keys);
  EXPECT_EQ(octomap_stream_bytes(voxels, 0.1), inserted.serialise().size());
}

}  // namespace
}  // namespace speleo::baselines
