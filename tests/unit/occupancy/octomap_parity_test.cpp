// The grid against octomap::OcTree::insertPointCloud (discretize = false) on the same rays: every voxel of
// the window must hold OctoMap's log-odds bit for bit (unknown where OctoMap has no node).
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include "speleo/occupancy/occupancy_grid.hpp"
#include "speleo/sensors/pinhole_camera.hpp"
#include "speleo/sensors/synthetic_tunnel.hpp"

namespace speleo::occupancy {
namespace {

constexpr std::int32_t kOctoMapKeyOffset = 32768;  // OcTree's tree_max_val at depth 16

struct Comparison {
  std::size_t checked = 0;        ///< voxels known to OctoMap or to the grid
  std::size_t outside = 0;        ///< OctoMap voxels outside the window
  std::size_t same_value = 0;     ///< identical log-odds
  std::size_t same_decision = 0;  ///< same occupied / free / unknown
};

/// Every voxel of every OctoMap leaf (pruned leaves expanded) and every known voxel of the grid.
Comparison compare(const OccupancyGrid& grid, const octomap::OcTree& tree) {
  Comparison c;
  std::vector<std::uint8_t> seen(grid.size(), 0);
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const octomap::OcTreeKey base = it.getIndexKey();
    const int n = 1 << (tree.getTreeDepth() - it.getDepth());
    const float theirs_value = it->getLogOdds();
    const Occupancy theirs = tree.isNodeOccupied(*it) ? Occupancy::occupied : Occupancy::free;
    for (int dz = 0; dz < n; ++dz) {
      for (int dy = 0; dy < n; ++dy) {
        for (int dx = 0; dx < n; ++dx) {
          ++c.checked;
          const VoxelKey k(base[0] + dx - kOctoMapKeyOffset, base[1] + dy - kOctoMapKeyOffset,
                           base[2] + dz - kOctoMapKeyOffset);
          const auto idx = grid.index_of_key(k);
          if (!idx) {
            ++c.outside;
            continue;
          }
          seen[*idx] = 1;
          c.same_value += grid.log_odds(*idx) == theirs_value;
          c.same_decision += grid.occupancy(*idx) == theirs;
        }
      }
    }
  }
  for (std::uint32_t i = 0; i < grid.size(); ++i) {
    if (seen[i] || grid.log_odds(i) == 0.0f) continue;
    ++c.checked;  // known to the grid only: a mismatch in value, and in decision unless unknown anyway
    c.same_decision += grid.occupancy(i) == Occupancy::unknown;
  }
  return c;
}

octomap::Pointcloud to_octomap(const std::vector<Eigen::Vector3f>& points) {
  octomap::Pointcloud cloud;
  cloud.reserve(points.size());
  for (const auto& p : points) cloud.push_back(p.x(), p.y(), p.z());
  return cloud;
}

TEST(OctoMapParity, DefaultsAreOcTreesBitForBit) {
  const octomap::OcTree tree(0.1);
  const OccupancyGrid grid;
  EXPECT_EQ(grid.hit_log_odds(), tree.getProbHitLog());
  EXPECT_EQ(grid.miss_log_odds(), tree.getProbMissLog());
  EXPECT_EQ(grid.clamp_min_log_odds(), tree.getClampingThresMinLog());
  EXPECT_EQ(grid.clamp_max_log_odds(), tree.getClampingThresMaxLog());
  EXPECT_EQ(grid.occupied_log_odds(), tree.getOccupancyThresLog());
}

TEST(OctoMapParity, RandomScansAtTwoResolutions) {
  for (const double resolution : {0.1, 0.05}) {
    OccupancyGridOptions o;
    o.resolution = resolution;
    o.dims = {static_cast<std::uint32_t>(std::lround(6.0 / resolution)),
              static_cast<std::uint32_t>(std::lround(5.0 / resolution)),
              static_cast<std::uint32_t>(std::lround(4.0 / resolution))};
    o.centre = {0.7, -0.4, 0.25};
    OccupancyGrid grid(o);
    octomap::OcTree tree(resolution);
    std::mt19937_64 rng(77);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const Eigen::Vector3d lo = grid.origin() + Eigen::Vector3d::Constant(1e-3);
    const Eigen::Vector3d span = grid.max_corner() - grid.origin() - Eigen::Vector3d::Constant(2e-3);
    const auto inside = [&]() -> Eigen::Vector3f {
      return (lo + Eigen::Vector3d(u(rng) * span.x(), u(rng) * span.y(), u(rng) * span.z())).cast<float>();
    };
    for (int scan = 0; scan < 8; ++scan) {
      const Eigen::Vector3f origin = inside();
      std::vector<Eigen::Vector3f> points;
      for (int i = 0; i < 3000; ++i) points.push_back(inside());
      const double max_range = scan % 2 ? 2.0 : -1.0;
      InsertOptions opt;
      opt.max_range = max_range;
      (void)grid.insert_points(origin, points, opt);
      tree.insertPointCloud(to_octomap(points), octomap::point3d(origin.x(), origin.y(), origin.z()),
                            max_range);
    }
    // Points and origins lie in the window, so everything OctoMap touched must too.
    const Comparison c = compare(grid, tree);
    EXPECT_GT(c.checked, grid.size() / 20);
    EXPECT_EQ(c.outside, 0u);
    EXPECT_EQ(c.same_value, c.checked) << "resolution " << resolution;
    EXPECT_EQ(c.same_decision, c.checked) << "resolution " << resolution;
  }
}

TEST(OctoMapParity, SyntheticTunnelFrameFromALatticeCorner) {
  // The sensor at (0, 0, 0) lies on voxel corners: ties in the traversal must break as OctoMap's do.
  const sensors::PinholeCamera camera(sensors::CameraIntrinsics::kinect().decimated(4));
  const std::vector<Eigen::Vector3f> points = camera.to_points(sensors::SyntheticTunnel().render(camera));
  ASSERT_GT(points.size(), 10000u);
  for (const double resolution : {0.1, 0.05}) {
    OccupancyGridOptions o;
    o.resolution = resolution;
    o.dims = {static_cast<std::uint32_t>(std::lround(7.0 / resolution)),
              static_cast<std::uint32_t>(std::lround(7.0 / resolution)),
              static_cast<std::uint32_t>(std::lround(11.0 / resolution))};
    o.centre = {0.0, 0.0, 5.0};
    OccupancyGrid grid(o);
    octomap::OcTree tree(resolution);
    for (const double max_range : {-1.0, 6.0}) {
      InsertOptions opt;
      opt.max_range = max_range;
      (void)grid.insert_points(Eigen::Vector3f::Zero(), points, opt);
      tree.insertPointCloud(to_octomap(points), octomap::point3d(0, 0, 0), max_range);
    }
    const Comparison c = compare(grid, tree);
    EXPECT_GT(c.checked, 10000u);
    EXPECT_EQ(c.outside, 0u);
    EXPECT_EQ(c.same_value, c.checked) << "resolution " << resolution;
    EXPECT_EQ(c.same_decision, c.checked) << "resolution " << resolution;
  }
}

}  // namespace
}  // namespace speleo::occupancy
