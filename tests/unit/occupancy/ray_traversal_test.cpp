#include "speleo/occupancy/ray_traversal.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

namespace speleo::occupancy {
namespace {

using Key3 = std::tuple<int, int, int>;

Key3 as_tuple(const VoxelKey& k) {
  return {k.x(), k.y(), k.z()};
}

std::vector<Key3> dda_keys(const Lattice& lattice, const Eigen::Vector3f& o, const Eigen::Vector3f& e) {
  std::vector<Key3> out;
  traverse_ray(lattice, o, e, [&](const std::int32_t* k) {
    out.emplace_back(k[0], k[1], k[2]);
    return true;
  });
  return out;
}

/// The slow oracle: the length of the segment inside each candidate voxel's closed box (slab test in long
/// double; negative when it misses). Candidates: the 3x3x3 neighbourhoods of the voxels of points sampled
/// every resolution / 4 along the segment, which hold every voxel the segment meets.
std::map<Key3, long double> oracle_overlaps(const Lattice& lattice, const Eigen::Vector3f& o,
                                            const Eigen::Vector3f& e) {
  const Eigen::Vector3d od = o.cast<double>(), ed = e.cast<double>();
  const long double length = std::sqrt(static_cast<long double>((ed - od).squaredNorm()));
  std::set<Key3> candidates;
  const int samples =
      static_cast<int>(std::ceil(static_cast<double>(length) / (0.25 * lattice.resolution()))) + 1;
  for (int s = 0; s <= samples; ++s) {
    const VoxelKey k = lattice.key(Eigen::Vector3d(od + (ed - od) * (static_cast<double>(s) / samples)));
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) candidates.insert({k.x() + dx, k.y() + dy, k.z() + dz});
  }
  std::map<Key3, long double> out;
  for (const Key3& key : candidates) {
    const int k[3] = {std::get<0>(key), std::get<1>(key), std::get<2>(key)};
    long double s0 = 0.0L, s1 = 1.0L;
    for (int i = 0; i < 3; ++i) {
      const long double lo = static_cast<long double>(k[i]) * lattice.resolution() + lattice.anchor()[i];
      const long double hi = lo + lattice.resolution();
      const long double oi = o[i], di = static_cast<long double>(e[i]) - oi;
      if (di == 0.0L) {
        if (oi < lo || oi > hi) s1 = -1.0L;  // misses (by an amount we do not need)
        continue;
      }
      long double a = (lo - oi) / di, b = (hi - oi) / di;
      if (a > b) std::swap(a, b);
      s0 = std::max(s0, a);
      s1 = std::min(s1, b);
    }
    out[key] = (s1 - s0) * length;
  }
  return out;
}

Eigen::Vector3f random_point(std::mt19937_64& rng, double half_extent) {
  std::uniform_real_distribution<double> u(-half_extent, half_extent);
  return Eigen::Vector3f(static_cast<float>(u(rng)), static_cast<float>(u(rng)), static_cast<float>(u(rng)));
}

struct OracleCheck {
  int rays = 0;
  int exact = 0;  ///< DDA set == {voxels with overlap > 0} minus the end voxel
  int violations =
      0;  ///< a DDA voxel the segment misses by more than tol, or a clearly crossed voxel left out
  int bad_order = 0;  ///< not a face-connected walk from the origin's voxel
};

void check_ray(const Lattice& lattice, const Eigen::Vector3f& o, const Eigen::Vector3f& e,
               OracleCheck& check) {
  ++check.rays;
  const double tol = 1e-4 * lattice.resolution();
  const std::vector<Key3> dda = dda_keys(lattice, o, e);
  const Key3 ko = as_tuple(lattice.key(o)), ke = as_tuple(lattice.key(e));
  const std::map<Key3, long double> overlap = oracle_overlaps(lattice, o, e);
  std::set<Key3> dda_set(dda.begin(), dda.end());
  bool ok = dda_set.size() == dda.size() && !dda_set.contains(ke);
  if (ko == ke) {
    ok = ok && dda.empty();
  } else {
    ok = ok && !dda.empty() && dda.front() == ko;
  }
  for (std::size_t i = 1; i < dda.size(); ++i) {
    const int manhattan = std::abs(std::get<0>(dda[i]) - std::get<0>(dda[i - 1])) +
                          std::abs(std::get<1>(dda[i]) - std::get<1>(dda[i - 1])) +
                          std::abs(std::get<2>(dda[i]) - std::get<2>(dda[i - 1]));
    ok = ok && manhattan == 1;
  }
  if (!ok) ++check.bad_order;
  bool exact = true;
  bool violated = false;
  for (const auto& [key, len] : overlap) {
    if (key == ke) continue;
    const bool in_dda = dda_set.contains(key);
    if (in_dda != (len > 0.0L)) exact = false;
    if (in_dda && len < -tol) violated = true;
    if (!in_dda && len > tol) violated = true;
  }
  for (const Key3& k : dda) {
    if (!overlap.contains(k)) violated = true;
  }
  if (exact) ++check.exact;
  if (violated) ++check.violations;
}

TEST(RayTraversal, MatchesSlabOracleOnRandomRays) {
  std::mt19937_64 rng(20240611);
  for (const double resolution : {0.1, 0.05, 0.37}) {
    for (const Eigen::Vector3d& anchor : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.013, -0.41, 7.7)}) {
      const Lattice lattice(resolution, anchor);
      OracleCheck check;
      std::uniform_real_distribution<double> len(0.001, 3.0);
      for (int i = 0; i < 1500; ++i) {
        const Eigen::Vector3f o = random_point(rng, 2.0);
        Eigen::Vector3f dir = random_point(rng, 1.0).normalized();
        const Eigen::Vector3f e = o + dir * static_cast<float>(len(rng));
        check_ray(lattice, o, e, check);
      }
      EXPECT_EQ(check.violations, 0) << "resolution " << resolution;
      EXPECT_EQ(check.bad_order, 0) << "resolution " << resolution;
      // Only near-tangent rays (voxels touched for less than rounding) may differ from the ideal set.
      EXPECT_GE(check.exact, check.rays - 2) << "resolution " << resolution;
    }
  }
}

TEST(RayTraversal, AxisAlignedAndDiagonalRays) {
  const Lattice lattice(0.1);
  OracleCheck check;
  std::mt19937_64 rng(5);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3f o = random_point(rng, 1.0);
    for (int axis = 0; axis < 3; ++axis) {
      Eigen::Vector3f e = o;
      e[axis] += (i % 2 ? 1.0f : -1.0f) * static_cast<float>(0.05 + 0.01 * i);
      check_ray(lattice, o, e, check);
    }
    Eigen::Vector3f e = o;
    e.x() += 0.7f;
    e.y() -= 0.3f;  // a ray in a lattice plane: z stays
    check_ray(lattice, o, e, check);
  }
  EXPECT_EQ(check.violations, 0);
  EXPECT_EQ(check.bad_order, 0);
  EXPECT_EQ(check.exact, check.rays);
}

TEST(RayTraversal, SameVoxelGivesNothingAndNeighbourGivesOrigin) {
  const Lattice lattice(0.1);
  EXPECT_TRUE(dda_keys(lattice, {0.01f, 0.02f, 0.03f}, {0.09f, 0.08f, 0.07f}).empty());
  const std::vector<Key3> one = dda_keys(lattice, {0.05f, 0.05f, 0.05f}, {0.15f, 0.05f, 0.05f});
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one.front(), Key3(0, 0, 0));
  const std::vector<Key3> back = dda_keys(lattice, {0.05f, 0.05f, 0.05f}, {-0.25f, 0.05f, 0.05f});
  EXPECT_EQ(back, (std::vector<Key3>{{0, 0, 0}, {-1, 0, 0}, {-2, 0, 0}}));
}

TEST(RayTraversal, SkipAheadMatchesTheFullWalkPastTheSkip) {
  const Lattice lattice(0.05);
  std::mt19937_64 rng(9);
  int rays = 0, identical = 0;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3f o = random_point(rng, 40.0);
    const Eigen::Vector3f e = random_point(rng, 2.0);
    const double length = (e - o).cast<double>().norm();
    const double skip = 0.5 * length;
    std::vector<Key3> full;
    traverse_ray(lattice, o, e, [&](const std::int32_t* k) {
      full.emplace_back(k[0], k[1], k[2]);
      return true;
    });
    std::vector<Key3> skipped;
    traverse_ray(
        lattice, o, e,
        [&](const std::int32_t* k) {
          skipped.emplace_back(k[0], k[1], k[2]);
          return true;
        },
        TraversalWindow{skip, std::numeric_limits<double>::infinity()});
    ++rays;
    // The skipped walk is a suffix of the full walk (up to rounding ties at the skip point).
    ASSERT_FALSE(skipped.empty());
    if (skipped.size() <= full.size() &&
        std::equal(skipped.begin(), skipped.end(), full.end() - static_cast<std::ptrdiff_t>(skipped.size())))
      ++identical;
  }
  EXPECT_GE(identical, rays - 2);
}

}  // namespace
}  // namespace speleo::occupancy
