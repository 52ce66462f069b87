#include "speleo/occupancy/occupancy_grid.hpp"

#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

namespace speleo::occupancy {
namespace {

OccupancyGridOptions small_grid(double resolution = 0.1, GridDims dims = {40, 30, 20}) {
  OccupancyGridOptions o;
  o.resolution = resolution;
  o.dims = dims;
  return o;
}

void expect_invalid(const OccupancyGridOptions& o, const std::string& field) {
  try {
    o.validate();
    ADD_FAILURE() << "no throw for " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(OccupancyGrid, ValidateNamesTheBadField) {
  OccupancyGridOptions o;
  EXPECT_NO_THROW(o.validate());
  o = {};
  o.resolution = 0.0;
  expect_invalid(o, "resolution");
  o = {};
  o.dims = {10, 0, 10};
  expect_invalid(o, "dims");
  o = {};
  o.dims = {100000, 100000, 1};
  expect_invalid(o, "dims");
  o = {};
  o.prob_hit = 0.3;
  expect_invalid(o, "prob_hit");
  o = {};
  o.prob_miss = 0.6;
  expect_invalid(o, "prob_miss");
  o = {};
  o.clamp_min = 0.99;
  expect_invalid(o, "clamp_min");
  o = {};
  o.clamp_max = 1.0;
  expect_invalid(o, "clamp_max");
  o = {};
  o.free_threshold = 0.6;
  expect_invalid(o, "free_threshold");
  o = {};
  o.centre.x() = std::nan("");
  expect_invalid(o, "centre");
  InsertOptions ins;
  ins.max_range = 0.0;
  EXPECT_THROW(ins.validate(), std::invalid_argument);
}

TEST(OccupancyGrid, IndexKeyAndCoordinatesRoundTrip) {
  OccupancyGridOptions o = small_grid(0.1);
  o.centre = {1.23, -4.56, 0.5};
  o.lattice_anchor = {0.02, 0.0, -0.03};
  const OccupancyGrid grid(o);
  EXPECT_EQ(grid.size(), 40u * 30u * 20u);
  // The centre lies in cell dims / 2.
  const auto c = grid.index_of(o.centre);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(grid.cell(*c), (std::array<std::uint32_t, 3>{20, 15, 10}));
  for (std::uint32_t idx : {0u, 1u, 39u, 40u, 1234u, static_cast<std::uint32_t>(grid.size() - 1)}) {
    const auto cell = grid.cell(idx);
    EXPECT_EQ(grid.index(cell[0], cell[1], cell[2]), idx);
    EXPECT_EQ(grid.index_of_key(grid.key(idx)), idx);
    EXPECT_EQ(grid.index_of(grid.voxel_centre(idx)), idx);
  }
  EXPECT_NEAR((grid.origin() - grid.lattice().corner(grid.offset())).norm(), 0.0, 1e-12);
  EXPECT_NEAR((grid.max_corner() - grid.origin() - Eigen::Vector3d(4.0, 3.0, 2.0)).norm(), 0.0, 1e-9);
  EXPECT_FALSE(grid.index_of(grid.origin() - Eigen::Vector3d(0.01, 0, 0)).has_value());
  EXPECT_FALSE(grid.index_of(Eigen::Vector3d(std::nan(""), 0, 0)).has_value());
  // Cell centre sits half a voxel from the lattice boundary.
  const Eigen::Vector3d centre0 = grid.voxel_centre(0);
  EXPECT_NEAR(centre0.x(), grid.origin().x() + 0.05, 1e-12);
}

TEST(OccupancyGrid, DefaultsAreOctoMapsLogOdds) {
  const OccupancyGrid grid;
  EXPECT_NEAR(grid.hit_log_odds(), 0.8473, 1e-4);
  EXPECT_NEAR(grid.miss_log_odds(), -0.4055, 1e-4);
  EXPECT_NEAR(grid.clamp_min_log_odds(), -2.0000, 1e-4);
  EXPECT_NEAR(grid.clamp_max_log_odds(), 3.5110, 1e-4);
  EXPECT_EQ(grid.occupied_log_odds(), 0.0f);
}

TEST(OccupancyGrid, SingleRayMarksEndHitAndPathMiss) {
  OccupancyGrid grid(small_grid());
  const Eigen::Vector3f o(0.05f, 0.05f, 0.05f), e(0.85f, 0.05f, 0.05f);
  const InsertStats s = grid.insert_ray(o, e);
  EXPECT_EQ(s.rays, 1u);
  EXPECT_EQ(s.occupied_updates, 1u);
  EXPECT_EQ(s.free_updates, 8u);
  for (int x = 0; x < 8; ++x) {
    const auto idx = grid.index_of(Eigen::Vector3d(0.05 + 0.1 * x, 0.05, 0.05));
    ASSERT_TRUE(idx);
    EXPECT_EQ(grid.log_odds(*idx), grid.miss_log_odds());
    EXPECT_EQ(grid.occupancy(*idx), Occupancy::free);
  }
  const auto end = grid.index_of(e.cast<double>());
  EXPECT_EQ(grid.log_odds(*end), grid.hit_log_odds());
  EXPECT_EQ(grid.occupancy(*end), Occupancy::occupied);
  const auto counts = grid.counts();
  EXPECT_EQ(counts[1], 8u);
  EXPECT_EQ(counts[2], 1u);
  EXPECT_EQ(counts[0], grid.size() - 9);
}

TEST(OccupancyGrid, ClampsAtOctoMapsBounds) {
  OccupancyGrid grid(small_grid());
  const Eigen::Vector3f o(0.05f, 0.05f, 0.05f), e(0.55f, 0.05f, 0.05f);
  for (int i = 0; i < 20; ++i) (void)grid.insert_ray(o, e);
  EXPECT_EQ(grid.log_odds(*grid.index_of(e.cast<double>())), grid.clamp_max_log_odds());
  EXPECT_EQ(grid.log_odds(*grid.index_of(o.cast<double>())), grid.clamp_min_log_odds());
  // From the clamp, the other way moves by exactly one increment.
  (void)grid.insert_ray(e, o);
  EXPECT_EQ(grid.log_odds(*grid.index_of(e.cast<double>())),
            grid.clamp_max_log_odds() + grid.miss_log_odds());
  EXPECT_EQ(grid.log_odds(*grid.index_of(o.cast<double>())), grid.clamp_min_log_odds() + grid.hit_log_odds());
}

TEST(OccupancyGrid, BatchCountsEachVoxelOnceAndHitWins) {
  OccupancyGrid grid(small_grid());
  const Eigen::Vector3f o(0.05f, 0.05f, 0.05f);
  // Three rays along x: ends at 0.45, 0.45 again, and 0.85 (which passes through 0.45's voxel).
  const std::vector<Eigen::Vector3f> points = {
      {0.45f, 0.05f, 0.05f}, {0.45f, 0.06f, 0.04f}, {0.85f, 0.05f, 0.05f}};
  const InsertStats s = grid.insert_points(o, points);
  EXPECT_EQ(s.rays, 3u);
  EXPECT_EQ(s.occupied_updates, 2u);
  EXPECT_EQ(s.free_updates, 7u);
  const auto at = [&](double x) { return grid.log_odds(*grid.index_of(Eigen::Vector3d(x, 0.05, 0.05))); };
  EXPECT_EQ(at(0.45), grid.hit_log_odds());  // hit once, not hit twice and missed once
  EXPECT_EQ(at(0.85), grid.hit_log_odds());
  EXPECT_EQ(at(0.05), grid.miss_log_odds());  // passed three times, missed once
  EXPECT_EQ(at(0.65), grid.miss_log_odds());
}

TEST(OccupancyGrid, MaxRangeTruncatesWithoutHit) {
  OccupancyGrid grid(small_grid());
  const Eigen::Vector3f o(0.05f, 0.05f, 0.05f), e(1.55f, 0.05f, 0.05f);
  InsertOptions opt;
  opt.max_range = 0.72;  // truncated end at x = 0.77: voxels 0..6 free, 7 (the truncated end's) untouched
  const InsertStats s = grid.insert_ray(o, e, opt);
  EXPECT_EQ(s.rays_truncated, 1u);
  EXPECT_EQ(s.occupied_updates, 0u);
  EXPECT_EQ(s.free_updates, 7u);
  const auto at = [&](double x) { return grid.log_odds(*grid.index_of(Eigen::Vector3d(x, 0.05, 0.05))); };
  EXPECT_EQ(at(0.65), grid.miss_log_odds());
  EXPECT_EQ(at(0.75), 0.0f);
  EXPECT_EQ(at(1.55), 0.0f);
}

TEST(OccupancyGrid, RejectsNonFiniteRays) {
  OccupancyGrid grid(small_grid());
  const std::vector<Eigen::Vector3f> points = {
      {std::nanf(""), 0.f, 0.f}, {1e30f, 0.f, 0.f}, {0.5f, 0.f, 0.f}};
  const InsertStats s = grid.insert_points({0.f, 0.f, 0.f}, points);
  EXPECT_EQ(s.rays_rejected, 2u);
  EXPECT_EQ(s.rays, 1u);
}

/// A big grid holding the whole scene and a small window inside it must agree on the window's cells:
/// rays from outside the window are clipped, not lost.
TEST(OccupancyGrid, ClippedRaysAgreeWithAGridHoldingThemWhole) {
  OccupancyGridOptions big = small_grid(0.1, {400, 400, 60});
  OccupancyGridOptions window = small_grid(0.1, {30, 24, 20});
  window.centre = {1.0, -0.5, 0.3};
  OccupancyGrid whole(big), part(window);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::size_t checked = 0, differing = 0;
  for (const double distance : {2.5, 15.0}) {  // near origins walk in exactly; far ones skip ahead
    for (int scan = 0; scan < 6; ++scan) {
      const Eigen::Vector3f origin =
          (window.centre + Eigen::Vector3d(u(rng), u(rng), 0.1 * u(rng)).normalized() * distance)
              .cast<float>();
      std::vector<Eigen::Vector3f> points;
      for (int i = 0; i < 2000; ++i)
        points.push_back(
            (window.centre + Eigen::Vector3d(1.8 * u(rng), 1.5 * u(rng), 1.2 * u(rng))).cast<float>());
      (void)whole.insert_points(origin, points);
      (void)part.insert_points(origin, points);
    }
    for (std::uint32_t i = 0; i < part.size(); ++i) {
      const auto j = whole.index_of_key(part.key(i));
      ASSERT_TRUE(j);
      ++checked;
      if (part.log_odds(i) != whole.log_odds(*j)) ++differing;
    }
    if (distance < 10.0) {
      EXPECT_EQ(differing, 0u) << "walked-in rays must be bit-identical";
    }
  }
  EXPECT_LE(differing, checked / 10000) << differing << " of " << checked;
  EXPECT_GT(part.counts()[2], 100u);
}

TEST(OccupancyGrid, RaysMissingTheWindowChangeNothing) {
  OccupancyGrid grid(small_grid());
  const std::vector<Eigen::Vector3f> points = {{10.f, 10.f, 10.f}, {10.f, -10.f, 12.f}};
  const InsertStats s = grid.insert_points({9.f, 9.f, 9.f}, points);
  EXPECT_EQ(s.rays, 2u);
  EXPECT_EQ(s.free_updates + s.occupied_updates, 0u);
  EXPECT_EQ(grid.counts()[0], grid.size());
}

using KeyMap = std::map<std::tuple<int, int, int>, float>;

KeyMap by_key(const OccupancyGrid& grid) {
  KeyMap out;
  for (std::uint32_t i = 0; i < grid.size(); ++i) {
    if (grid.log_odds(i) != 0.0f) {
      const VoxelKey k = grid.key(i);
      out[{k.x(), k.y(), k.z()}] = grid.log_odds(i);
    }
  }
  return out;
}

TEST(OccupancyGrid, RecentrePreservesOverlappingCellsExactly) {
  OccupancyGrid grid(small_grid(0.1, {17, 13, 11}));
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<float> value(-2.0f, 3.5f);
  for (std::uint32_t i = 0; i < grid.size(); ++i) grid.set_log_odds(i, value(rng));
  std::uniform_int_distribution<int> step(-8, 8);
  for (int round = 0; round < 60; ++round) {
    const KeyMap before = by_key(grid);
    const VoxelKey old_offset = grid.offset();
    VoxelKey s(step(rng), step(rng), step(rng));
    if (round % 10 == 9) s.x() = 40;  // a jump beyond the window: all unknown
    const Eigen::Vector3d target = grid.centre() + s.cast<double>() * grid.resolution();
    const VoxelKey moved = grid.recentre(target);
    EXPECT_EQ(moved, s);
    EXPECT_EQ(grid.offset(), old_offset + s);
    for (std::uint32_t i = 0; i < grid.size(); ++i) {
      const VoxelKey k = grid.key(i);
      const auto it = before.find({k.x(), k.y(), k.z()});
      const float expected = it == before.end() ? 0.0f : it->second;
      ASSERT_EQ(grid.log_odds(i), expected) << "round " << round << " cell " << i;
    }
    // Refill the unknown cells so that later rounds move real data again.
    for (std::uint32_t i = 0; i < grid.size(); ++i) {
      if (grid.log_odds(i) == 0.0f) grid.set_log_odds(i, value(rng));
    }
  }
  // A centre inside the current centre cell does not move the window.
  EXPECT_EQ(grid.recentre(grid.voxel_centre(grid.index(8, 6, 5))), VoxelKey::Zero());
}

TEST(OccupancyGrid, ChangeSetReplaysExactlyAcrossBatchesAndRecentres) {
  OccupancyGridOptions o = small_grid(0.1, {50, 40, 30});
  OccupancyGrid sender(o);
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  const auto scan = [&](OccupancyGrid& g, const Eigen::Vector3d& at) {
    std::vector<Eigen::Vector3f> points;
    for (int i = 0; i < 500; ++i)
      points.push_back((at + Eigen::Vector3d(u(rng), u(rng), u(rng))).cast<float>());
    (void)g.insert_points(at.cast<float>(), points);
  };
  scan(sender, {0.0, 0.0, 0.0});
  OccupancyGrid receiver = sender;  // state at the mark
  sender.mark_changes();
  EXPECT_TRUE(sender.recording_changes());
  EXPECT_EQ(sender.changed_count(), 0u);
  for (int step = 1; step <= 6; ++step) {
    const Eigen::Vector3d at(0.3 * step, -0.1 * step, 0.05 * step);
    (void)sender.recentre(at);
    scan(sender, at);
  }
  const ChangeSet changes = sender.changes();
  EXPECT_GT(changes.cells.size(), 100u);
  EXPECT_TRUE(std::is_sorted(changes.cells.begin(), changes.cells.end(),
                             [](const CellChange& a, const CellChange& b) { return a.index < b.index; }));
  receiver.apply_changes(changes);
  EXPECT_EQ(receiver.offset(), sender.offset());
  for (std::uint32_t i = 0; i < sender.size(); ++i) ASSERT_EQ(receiver.log_odds(i), sender.log_odds(i)) << i;

  // Without moving, the record is exactly the set of cells that differ from the mark (plus reverts).
  OccupancyGrid snapshot = sender;
  sender.mark_changes();
  scan(sender, Eigen::Vector3d(1.8, -0.6, 0.3));
  const ChangeSet second = sender.changes();
  std::size_t differ = 0;
  for (std::uint32_t i = 0; i < sender.size(); ++i) differ += sender.log_odds(i) != snapshot.log_odds(i);
  EXPECT_EQ(differ, second.cells.size());
  snapshot.apply_changes(second);
  for (std::uint32_t i = 0; i < sender.size(); ++i) ASSERT_EQ(snapshot.log_odds(i), sender.log_odds(i));

  OccupancyGridOptions other = o;
  other.dims = {50, 40, 31};
  OccupancyGrid wrong(other);
  EXPECT_THROW(wrong.apply_changes(second), std::invalid_argument);
}

}  // namespace
}  // namespace speleo::occupancy
