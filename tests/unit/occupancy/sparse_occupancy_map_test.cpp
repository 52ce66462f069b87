#include "speleo/occupancy/sparse_occupancy_map.hpp"

#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace speleo::occupancy {
namespace {

/// Random scans in a box that a dense window holds entirely (the oracle): origins and ends spread over
/// negative and positive keys, some ends beyond max_range, repeated so that values reach the clamps.
std::vector<Eigen::Vector3f> random_scan(std::mt19937_64& rng, std::size_t n, float half_extent) {
  std::uniform_real_distribution<float> u(-half_extent, half_extent);
  std::vector<Eigen::Vector3f> pts(n);
  for (auto& p : pts) p = {u(rng), u(rng), 0.5f * u(rng)};
  return pts;
}

TEST(SparseOccupancyMap, MatchesTheDenseGridBitForBitBatchByBatch) {
  for (const double resolution : {0.05, 0.1, 0.3}) {
    OccupancyGridOptions o;
    o.resolution = resolution;
    const float half = 2.0f;
    const auto cells = static_cast<std::uint32_t>(std::ceil(2.0 * half / resolution)) + 6;
    o.dims = {cells, cells, cells};
    OccupancyGrid dense(o);
    SparseOccupancyMap sparse(o);
    dense.mark_changes();
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<float> u(-0.5f, 0.5f);
    InsertOptions io;
    io.max_range = 2.5;
    std::size_t changes_seen = 0;
    for (int batch = 0; batch < 12; ++batch) {
      const Eigen::Vector3f origin(u(rng), u(rng), u(rng));
      const auto pts = random_scan(rng, 400, half);
      const InsertStats a = dense.insert_points(origin, pts, io);
      const InsertStats b = sparse.insert_points(origin, pts, io);
      EXPECT_EQ(a.rays, b.rays);
      EXPECT_EQ(a.rays_truncated, b.rays_truncated);
      EXPECT_EQ(a.occupied_updates, b.occupied_updates);
      EXPECT_EQ(a.free_updates, b.free_updates);
      const ChangeSet cs = dense.changes();
      ASSERT_EQ(cs.cells.size(), sparse.last_changes().size()) << "batch " << batch;
      for (std::size_t i = 0; i < cs.cells.size(); ++i) {
        EXPECT_EQ(dense.key(cs.cells[i].index), sparse.last_changes()[i].key);
        EXPECT_EQ(cs.cells[i].log_odds, sparse.last_changes()[i].log_odds);
      }
      changes_seen += cs.cells.size();
      dense.mark_changes();
    }
    EXPECT_GT(changes_seen, 1000u);
    std::size_t known = 0;
    for (std::uint32_t i = 0; i < dense.size(); ++i) {
      const float v = dense.log_odds(i);
      ASSERT_EQ(v, sparse.log_odds(dense.key(i))) << "cell " << i;
      if (v != 0.0f) ++known;
      EXPECT_EQ(dense.occupancy(i), sparse.classify(sparse.log_odds(dense.key(i))));
    }
    EXPECT_EQ(known, sparse.known_voxels().size());
    const auto dc = dense.counts();
    const auto sc = sparse.counts();
    EXPECT_EQ(dc[1], sc[1]);
    EXPECT_EQ(dc[2], sc[2]);
  }
}

TEST(SparseOccupancyMap, RejectsRaysBeyondItsKeyRangeAndNonFinitePoints) {
  OccupancyGridOptions o;
  o.resolution = 0.1;
  SparseOccupancyMap m(o);
  const std::vector<Eigen::Vector3f> pts = {{1.05f, 0.05f, 0.05f}, {1e7f, 0.0f, 0.0f}, {NAN, 0.0f, 0.0f}};
  const InsertStats s = m.insert_points(Eigen::Vector3f(0.05f, 0.05f, 0.05f), pts);
  EXPECT_EQ(s.rays, 1u);
  EXPECT_EQ(s.rays_rejected, 2u);
  // The one ray: origin voxel .. voxel 9 free (10 voxels), voxel 10 occupied.
  EXPECT_EQ(s.free_updates, 10u);
  EXPECT_EQ(s.occupied_updates, 1u);
  EXPECT_EQ(m.classify(m.log_odds({10, 0, 0})), Occupancy::occupied);
  EXPECT_EQ(m.classify(m.log_odds({9, 0, 0})), Occupancy::free);
  EXPECT_EQ(m.classify(m.log_odds({-1, 0, 0})), Occupancy::unknown);
}

}  // namespace
}  // namespace speleo::occupancy
