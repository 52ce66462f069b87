#include "speleo/planning/motion_primitive.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "planning_test_grids.hpp"
#include "speleo/planning/primitive_library.hpp"
#include "speleo/planning/speed_policy.hpp"

namespace speleo::planning {
namespace {

constexpr double kTol = 1e-9;

/// A random state within the default limits.
FlatState random_state(std::mt19937& rng, const MotionLimits& limits) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  FlatState s;
  s.position = Eigen::Vector3d(u(rng), u(rng), 0.3 * u(rng));
  const double speed = limits.max_speed_xy * std::abs(u(rng));
  const double dir = M_PI * u(rng);
  s.velocity = Eigen::Vector3d(speed * std::cos(dir), speed * std::sin(dir), limits.max_speed_z * u(rng));
  s.yaw = M_PI * u(rng);
  s.yaw_rate = limits.max_yaw_rate * u(rng);
  return s;
}

void expect_within_limits(const FlatState& s, const MotionLimits& limits) {
  EXPECT_LE(s.speed_xy(), limits.max_speed_xy + kTol);
  EXPECT_LE(std::abs(s.velocity.z()), limits.max_speed_z + kTol);
  EXPECT_LE(std::abs(s.yaw_rate), limits.max_yaw_rate + kTol);
}

Eigen::Vector3d body_velocity(const FlatState& s) {
  const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
  return {c * s.velocity.x() + sn * s.velocity.y(), -sn * s.velocity.x() + c * s.velocity.y(),
          s.velocity.z()};
}

TEST(MotionPrimitive, EverySampledStateOfEveryLibraryPrimitiveIsWithinTheLimits) {
  const PrimitiveLibrary library;
  const MotionLimits& limits = library.limits();
  EXPECT_EQ(library.size(), 27u);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    const FlatState start = random_state(rng, limits);
    for (const Action& a : library.actions()) {
      ASSERT_TRUE(a.within(limits));
      for (const MotionPrimitive& p : {library.unchecked(start, a), library.stopping(start)}) {
        ASSERT_GE(p.samples().size(), 2u);
        EXPECT_NEAR(p.end().time - p.start().time, p.duration(), kTol);
        for (std::size_t i = 0; i < p.samples().size(); ++i) {
          const FlatState& s = p.samples()[i];
          expect_within_limits(s, limits);
          if (i == 0) continue;
          // Ramp rates (finite differences of the body-frame velocity and the yaw rate).
          const FlatState& prev = p.samples()[i - 1];
          const double dt = s.time - prev.time;
          ASSERT_GT(dt, 0.0);
          EXPECT_LE((body_velocity(s) - body_velocity(prev)).norm() / dt, limits.max_acceleration + 1e-6);
          EXPECT_LE(std::abs(s.yaw_rate - prev.yaw_rate) / dt, limits.max_yaw_acceleration + 1e-6);
        }
      }
    }
  }
}

TEST(MotionPrimitive, SteadyArcMatchesClosedForm) {
  // Start already at the target (no ramp): forward speed v at yaw rate w traces a circle of radius v / w.
  const MotionLimits limits;
  const double v = 1.5, w = 0.4, vz = 0.2, yaw0 = 0.7;
  FlatState start;
  start.position = Eigen::Vector3d(1.0, -2.0, 0.5);
  start.yaw = yaw0;
  start.yaw_rate = w;
  start.velocity = Eigen::Vector3d(v * std::cos(yaw0), v * std::sin(yaw0), vz);
  Action a;
  a.body_velocity = Eigen::Vector3d(v, 0.0, vz);
  a.yaw_rate = w;
  const MotionPrimitive p = MotionPrimitive::make(start, a, limits, PrimitiveTiming{});
  for (const FlatState& s : p.samples()) {
    const double t = s.time;
    const double yaw = yaw0 + w * t;
    const Eigen::Vector3d expected =
        start.position + Eigen::Vector3d((v / w) * (std::sin(yaw) - std::sin(yaw0)),
                                         (v / w) * (std::cos(yaw0) - std::cos(yaw)), vz * t);
    EXPECT_NEAR((s.position - expected).norm(), 0.0, 1e-6) << "t = " << t;
    EXPECT_NEAR(s.yaw, yaw, 1e-12);
    EXPECT_NEAR(s.speed_xy(), v, 1e-12);
  }
  // state_at between samples agrees with the closed form too.
  const FlatState mid = p.state_at(1.234);
  const double yaw = yaw0 + w * 1.234;
  EXPECT_NEAR(mid.position.x(), start.position.x() + (v / w) * (std::sin(yaw) - std::sin(yaw0)), 1e-6);
}

TEST(MotionPrimitive, RampReachesTargetAndPositionIsTheIntegralOfVelocity) {
  const MotionLimits limits;
  FlatState start;
  start.yaw = -0.3;
  Action a;
  a.body_velocity = Eigen::Vector3d(2.0, 0.0, -0.25);
  a.yaw_rate = 0.5;
  const MotionPrimitive p = MotionPrimitive::make(start, a, limits, PrimitiveTiming{});
  EXPECT_LE(p.ramp_time(), p.duration());
  EXPECT_NEAR((body_velocity(p.end()) - a.body_velocity).norm(), 0.0, 1e-12);
  EXPECT_NEAR(p.end().yaw_rate, 0.5, 1e-12);
  // Independent integration: forward Euler on state_at's velocity with a fine step.
  Eigen::Vector3d pos = start.position;
  const int n = 20000;
  const double h = p.duration() / n;
  for (int i = 0; i < n; ++i) pos += h * p.state_at((i + 0.5) * h).velocity;
  EXPECT_NEAR((pos - p.end().position).norm(), 0.0, 1e-5);
}

TEST(MotionPrimitive, StoppingPrimitiveEndsAtHover) {
  const PrimitiveLibrary library;
  std::mt19937 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    const FlatState start = random_state(rng, library.limits());
    const MotionPrimitive stop = library.stopping(start);
    EXPECT_TRUE(stop.is_stopping());
    EXPECT_NEAR(stop.duration(), stop.ramp_time(), kTol);
    EXPECT_NEAR(stop.end().velocity.norm(), 0.0, 1e-12);
    EXPECT_NEAR(stop.end().yaw_rate, 0.0, 1e-12);
    // The stop never speeds up.
    for (std::size_t i = 1; i < stop.samples().size(); ++i) {
      EXPECT_LE(stop.samples()[i].velocity.norm(), stop.samples()[i - 1].velocity.norm() + 1e-12);
    }
  }
}

TEST(MotionPrimitive, InvalidOptionsAreRejectedNamingTheField) {
  PrimitiveLibraryOptions o;
  o.speeds_xy = {0.0, 2.5};
  try {
    PrimitiveLibrary lib(o);
    FAIL() << "accepted a speed above the limit";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("speeds_xy"), std::string::npos) << e.what();
  }
  o = {};
  o.timing.duration = 0.0;
  EXPECT_THROW(PrimitiveLibrary{o}, std::invalid_argument);
  MotionLimits l;
  l.max_speed_unknown = 3.0;
  EXPECT_THROW(PrimitiveLibrary({}, l), std::invalid_argument);
}

/// Brute force: every voxel of the segment's bounding box that the segment passes through (slab test,
/// entry distance), in order of entry; the first non-free one decides.
bool brute_heads_into_unknown(const occupancy::OccupancyGrid& grid, const FlatState& s, double lookahead) {
  const Eigen::Vector3d dir = s.velocity.normalized();
  const Eigen::Vector3d a = s.position, b = s.position + lookahead * dir;
  const occupancy::Lattice& lattice = grid.lattice();
  const occupancy::VoxelKey lo = lattice.key(Eigen::Vector3d(a.cwiseMin(b))) - occupancy::VoxelKey::Ones();
  const occupancy::VoxelKey hi = lattice.key(Eigen::Vector3d(a.cwiseMax(b))) + occupancy::VoxelKey::Ones();
  std::vector<std::pair<double, occupancy::VoxelKey>> met;
  for (int z = lo.z(); z <= hi.z(); ++z) {
    for (int y = lo.y(); y <= hi.y(); ++y) {
      for (int x = lo.x(); x <= hi.x(); ++x) {
        const occupancy::VoxelKey k(x, y, z);
        const Eigen::Vector3d bmin = lattice.corner(k);
        const Eigen::Vector3d bmax = bmin + Eigen::Vector3d::Constant(lattice.resolution());
        double t0 = 0.0, t1 = lookahead;
        for (int i = 0; i < 3; ++i) {
          if (dir[i] == 0.0) {
            if (a[i] < bmin[i] || a[i] >= bmax[i]) t0 = t1 + 1.0;
            continue;
          }
          double u0 = (bmin[i] - a[i]) / dir[i], u1 = (bmax[i] - a[i]) / dir[i];
          if (u0 > u1) std::swap(u0, u1);
          t0 = std::max(t0, u0);
          t1 = std::min(t1, u1);
        }
        if (t0 < t1) met.emplace_back(t0, k);
      }
    }
  }
  std::sort(met.begin(), met.end(), [](const auto& l, const auto& r) { return l.first < r.first; });
  for (const auto& [t, k] : met) {
    const auto index = grid.index_of_key(k);
    if (!index) return true;
    const occupancy::Occupancy o = grid.occupancy(*index);
    if (o == occupancy::Occupancy::occupied) return false;
    if (o == occupancy::Occupancy::unknown) return true;
  }
  return false;
}

TEST(SpeedPolicy, PrimitivesHeadIntoUnknownSpaceAtNoMoreThanTheUnknownLimit) {
  // Known free space for x < 2, unknown beyond, a wall at y = 3.
  occupancy::OccupancyGrid grid = test::make_grid({120, 80, 30}, 0.1, Eigen::Vector3d(1.0, 0.0, 0.0));
  test::fill(grid, test::kFree, [](const Eigen::Vector3d& c) { return c.x() < 2.0; });
  test::fill(grid, test::kOccupied, [](const Eigen::Vector3d& c) { return c.y() > 3.0; });
  const PrimitiveLibrary library;
  const MotionLimits& limits = library.limits();
  std::mt19937 rng(3);
  std::size_t fast_samples = 0, available = 0, slowed = 0;
  for (int trial = 0; trial < 30; ++trial) {
    FlatState start = random_state(rng, limits);
    start.position.x() -= 2.5;
    for (std::size_t a = 0; a < library.size(); ++a) {
      const auto p = library.primitive(start, a, grid);
      if (!p) continue;
      ++available;
      slowed += p->target().body_velocity.head<2>().norm() <
                library.actions()[a].body_velocity.head<2>().norm() - 1e-9;
      for (const FlatState& s : p->samples()) {
        if (s.speed_xy() <= limits.max_speed_unknown + 1e-9) continue;
        ++fast_samples;
        EXPECT_FALSE(brute_heads_into_unknown(grid, s, library.options().unknown_lookahead))
            << "fast toward unknown at " << s.position.transpose() << " v " << s.velocity.transpose();
      }
    }
  }
  // The check is not vacuous: some states move fast (in the known part), some primitives were slowed.
  EXPECT_GT(fast_samples, 100u);
  EXPECT_GT(slowed, 10u);
  EXPECT_GT(available, 300u);
}

TEST(SpeedPolicy, HeadsIntoUnknownAgreesWithBruteForceOnRandomGrids) {
  occupancy::OccupancyGrid grid = test::make_grid({40, 40, 20}, 0.1);
  test::randomise(grid, 0.93, 0.02, 8);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int unknown = 0, known = 0;
  for (int i = 0; i < 2000; ++i) {
    FlatState s;
    s.position = Eigen::Vector3d(1.5 * u(rng), 1.5 * u(rng), 0.6 * u(rng));
    s.velocity = Eigen::Vector3d(u(rng), u(rng), 0.3 * u(rng));
    const bool fast = heads_into_unknown(grid, s.position, s.velocity, 1.0);
    const bool brute = brute_heads_into_unknown(grid, s, 1.0);
    EXPECT_EQ(fast, brute) << s.position.transpose() << " dir " << s.velocity.transpose();
    (fast ? unknown : known)++;
  }
  EXPECT_GT(unknown, 200);
  EXPECT_GT(known, 200);
}

}  // namespace
}  // namespace speleo::planning
