// OccupancyGrid::insert_points with each walk kernel against a brute-force oracle: the batch rules applied
// to per-ray voxel sets from traverse_ray (computeRayKeys' reference walk, itself checked against a slab
// oracle and OctoMap), kept in std::set, then OctoMap's updateNode rules per cell. Windows are small and
// thin, origins inside and outside, ends on and beside the window's faces, so both the batched walk and the
// clipped walk run, and every cell of the window is compared bit for bit.
#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "speleo/occupancy/detail/batched_walk.hpp"
#include "speleo/occupancy/occupancy_grid.hpp"

namespace speleo::occupancy {
namespace {

using detail::WalkKernel;

struct Batch {
  Eigen::Vector3f origin;
  std::vector<Eigen::Vector3f> points;
  double max_range = -1.0;
};

/// The oracle's grid: values per window cell after the batches.
struct Oracle {
  std::vector<float> values;
  std::size_t free_updates = 0, occupied_updates = 0;
};

Oracle run_oracle(const OccupancyGrid& shape, const std::vector<Batch>& batches) {
  const Lattice& lattice = shape.lattice();
  Oracle out;
  out.values.assign(shape.size(), 0.0f);
  const auto cell_of = [&](const VoxelKey& k) { return shape.index_of_key(k); };
  for (const Batch& b : batches) {
    std::set<std::uint32_t> traversed, ends;
    for (const Eigen::Vector3f& p : b.points) {
      Eigen::Vector3f end = p;
      bool hit = true;
      const Eigen::Vector3f d = p - b.origin;
      const double range = std::sqrt(static_cast<double>(d.x() * d.x() + d.y() * d.y() + d.z() * d.z()));
      if (b.max_range >= 0.0 && range > b.max_range) {  // OctoMap's truncation, in its float arithmetic
        const float r = static_cast<float>(range), m = static_cast<float>(b.max_range);
        end = Eigen::Vector3f(b.origin.x() + (d.x() / r) * m, b.origin.y() + (d.y() / r) * m,
                              b.origin.z() + (d.z() / r) * m);
        hit = false;
      }
      traverse_ray(lattice, b.origin, end, [&](const std::int32_t* k) {
        if (const auto idx = cell_of(VoxelKey(k[0], k[1], k[2]))) traversed.insert(*idx);
        return true;
      });
      if (hit) {
        if (const auto idx = cell_of(lattice.key(end))) ends.insert(*idx);
      }
    }
    const auto update = [&](std::uint32_t idx, bool occupied) {
      float& v = out.values[idx];
      if (occupied ? v >= shape.clamp_max_log_odds() : v <= shape.clamp_min_log_odds()) return;
      v += occupied ? shape.hit_log_odds() : shape.miss_log_odds();
      v = std::min(std::max(v, shape.clamp_min_log_odds()), shape.clamp_max_log_odds());
    };
    for (std::uint32_t idx : ends) update(idx, true);
    for (std::uint32_t idx : traversed) {
      if (!ends.count(idx)) update(idx, false);
    }
    out.occupied_updates += ends.size();
    for (std::uint32_t idx : traversed) out.free_updates += ends.count(idx) == 0;
  }
  return out;
}

/// Runs the batches through a grid with @p kernel and compares every cell with the oracle.
void expect_matches_oracle(const OccupancyGridOptions& options, const std::vector<Batch>& batches,
                           WalkKernel kernel, const std::string& what) {
  OccupancyGrid grid(options);
  grid.set_walk_kernel(kernel);
  std::size_t free_updates = 0, occupied_updates = 0;
  for (const Batch& b : batches) {
    InsertOptions o;
    o.max_range = b.max_range;
    const InsertStats s = grid.insert_points(b.origin, b.points, o);
    free_updates += s.free_updates;
    occupied_updates += s.occupied_updates;
  }
  const Oracle oracle = run_oracle(grid, batches);
  std::size_t different = 0, known = 0;
  for (std::uint32_t i = 0; i < grid.size(); ++i) {
    different += grid.log_odds(i) != oracle.values[i];
    known += oracle.values[i] != 0.0f;
  }
  EXPECT_EQ(different, 0u) << what;
  EXPECT_GT(known, 0u) << what;
  EXPECT_EQ(free_updates, oracle.free_updates) << what;
  EXPECT_EQ(occupied_updates, oracle.occupied_updates) << what;
}

/// Every kernel this CPU runs: scalar always, AVX2 where present.
std::vector<WalkKernel> kernels() {
  std::vector<WalkKernel> out = {WalkKernel::scalar};
  if (detail::resolve_kernel(WalkKernel::avx2) == WalkKernel::avx2) out.push_back(WalkKernel::avx2);
  return out;
}

std::string name(WalkKernel k) {
  return k == WalkKernel::avx2 ? "avx2" : "scalar";
}

TEST(BatchedWalk, KernelsMatchABruteForceOracleOnRandomBatches) {
  std::mt19937_64 rng(4242);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 24; ++trial) {
    OccupancyGridOptions o;
    o.resolution = trial % 3 == 0 ? 0.1 : (trial % 3 == 1 ? 0.05 : 0.2);
    // Thin windows too (1, 2 and 3 cells across), where no end has a spare cell on that axis.
    o.dims = {static_cast<std::uint32_t>(1 + (trial * 7) % 23),
              static_cast<std::uint32_t>(1 + (trial * 5) % 19),
              static_cast<std::uint32_t>(2 + (trial * 3) % 17)};
    o.centre = {u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5};
    const OccupancyGrid shape(o);
    const Eigen::Vector3d lo = shape.origin(), span = shape.max_corner() - shape.origin();
    // Points from 20% beyond each face to 20% inside it: ends on, beside and well within the window.
    const auto point = [&](double spill) -> Eigen::Vector3f {
      Eigen::Vector3d p;
      for (int i = 0; i < 3; ++i) p[i] = lo[i] + span[i] * (-spill + (1.0 + 2.0 * spill) * u(rng));
      return p.cast<float>();
    };
    std::vector<Batch> batches;
    for (int b = 0; b < 5; ++b) {
      Batch batch;
      batch.origin = point(b == 4 ? 0.5 : 0.0);  // the last from outside as often as not
      for (int i = 0; i < 400; ++i) batch.points.push_back(point(0.2));
      batch.max_range = b % 2 ? 0.6 * span.norm() : -1.0;
      batches.push_back(std::move(batch));
    }
    for (WalkKernel k : kernels())
      expect_matches_oracle(o, batches, k, "trial " + std::to_string(trial) + " kernel " + name(k));
  }
}

TEST(BatchedWalk, TiesFromLatticeCornersAndAxisAlignedRays) {
  // Origins and ends on voxel corners, edges and faces: every comparison in the walk can tie.
  OccupancyGridOptions o;
  o.resolution = 0.125;  // a power of two: lattice points are exact floats
  o.dims = {24, 20, 16};
  const OccupancyGrid shape(o);
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> cell(-9, 9);
  std::vector<Batch> batches;
  for (int b = 0; b < 6; ++b) {
    Batch batch;
    batch.origin =
        Eigen::Vector3f(0.125f * static_cast<float>(cell(rng) / 3), 0.125f * static_cast<float>(b - 3), 0.0f);
    for (int i = 0; i < 600; ++i) {
      Eigen::Vector3f p(0.125f * static_cast<float>(cell(rng)), 0.125f * static_cast<float>(cell(rng)),
                        0.125f * static_cast<float>(cell(rng) * 2 / 3));
      if (i % 3 == 0) p.y() = batch.origin.y();  // in a lattice plane through the origin
      if (i % 5 == 0) p.z() = batch.origin.z();
      batch.points.push_back(p);
    }
    batch.max_range = b % 2 ? 0.9 : -1.0;
    batches.push_back(std::move(batch));
  }
  for (WalkKernel k : kernels()) expect_matches_oracle(o, batches, k, "kernel " + name(k));
}

TEST(BatchedWalk, LongRaysAcrossALargeWindow) {
  // Hundreds of steps per ray, refilling lanes many times, batches larger than one walk chunk.
  OccupancyGridOptions o;
  o.resolution = 0.05;
  o.dims = {160, 120, 90};
  o.centre = {0.31, -0.17, 0.05};
  const OccupancyGrid shape(o);
  const Eigen::Vector3d lo = shape.origin(), span = shape.max_corner() - shape.origin();
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(0.02, 0.98);
  std::vector<Batch> batches;
  for (int b = 0; b < 2; ++b) {
    Batch batch;
    batch.origin = (lo + span.cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)))).cast<float>();
    for (int i = 0; i < 3000; ++i)
      batch.points.push_back((lo + span.cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)))).cast<float>());
    batches.push_back(std::move(batch));
  }
  for (WalkKernel k : kernels()) expect_matches_oracle(o, batches, k, "kernel " + name(k));
}

TEST(BatchedWalk, ReportsWhichKernelsRun) {
  EXPECT_EQ(detail::resolve_kernel(WalkKernel::scalar), WalkKernel::scalar);
  const WalkKernel widest = detail::resolve_kernel(WalkKernel::automatic);
  if (widest == WalkKernel::scalar) GTEST_SKIP() << "no AVX2 on this CPU: only the scalar walk was compared";
  EXPECT_EQ(widest, WalkKernel::avx2);
  EXPECT_EQ(detail::resolve_kernel(WalkKernel::avx2), WalkKernel::avx2);
}

}  // namespace
}  // namespace speleo::occupancy
