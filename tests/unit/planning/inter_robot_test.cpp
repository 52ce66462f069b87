#include "speleo/planning/inter_robot.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "planning_test_grids.hpp"
#include "speleo/planning/mcts_planner.hpp"
#include "speleo/planning/primitive_library.hpp"

namespace speleo::planning {
namespace {

/// Position at time t: linear between samples, held before the first and after the last.
Eigen::Vector3d position_at(const std::vector<TimedPosition>& tr, double t) {
  if (t <= tr.front().time) return tr.front().position;
  if (t >= tr.back().time) return tr.back().position;
  const auto it =
      std::upper_bound(tr.begin(), tr.end(), t, [](double v, const TimedPosition& p) { return v < p.time; });
  const TimedPosition& b = *it;
  const TimedPosition& a = *(it - 1);
  const double f = (t - a.time) / (b.time - a.time);
  return a.position + f * (b.position - a.position);
}

/// Brute force of the exact model: every 2 ms over both trajectories' times (and a second beyond).
bool brute_collide(const std::vector<TimedPosition>& a, const std::vector<TimedPosition>& b,
                   const InterRobotOptions& o) {
  const double t0 = std::min(a.front().time, b.front().time) - 1.0;
  const double t1 = std::max(a.back().time, b.back().time) + 1.0;
  for (double t = t0; t <= t1; t += 0.002) {
    const Eigen::Vector3d d = position_at(a, t) - position_at(b, t);
    if (d.head<2>().norm() < 2.0 * o.robot_radius && std::abs(d.z()) < o.robot_height) return true;
  }
  return false;
}

std::vector<TimedPosition> random_trajectory(std::mt19937& rng, const PrimitiveLibrary& library,
                                             double spread, double t_start) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  FlatState s;
  s.position = Eigen::Vector3d(spread * u(rng), spread * u(rng), 0.3 * u(rng));
  s.yaw = M_PI * u(rng);
  s.velocity = Eigen::Vector3d(u(rng), u(rng), 0.1 * u(rng));
  s.time = t_start;
  const std::size_t a = std::uniform_int_distribution<std::size_t>(0, library.size() - 1)(rng);
  const MotionPrimitive p = library.unchecked(s, library.actions()[a]);
  return timed_positions(p, library.stopping(p.end()));
}

TEST(InterRobot, CylindersHoldEverySampleOverItsTime) {
  const PrimitiveLibrary library;
  std::mt19937 rng(1);
  for (std::size_t cap : {1u, 3u, 8u, 100u}) {
    InterRobotOptions o;
    o.max_cylinders = cap;
    for (int trial = 0; trial < 50; ++trial) {
      const auto tr = random_trajectory(rng, library, 3.0, 0.0);
      const auto cyl = cover_with_cylinders(tr, o);
      ASSERT_LE(cyl.size(), cap);
      ASSERT_GE(cyl.size(), 1u);
      for (const TimedPosition& s : tr) {
        bool held = false;
        for (const TimedCylinder& c : cyl) {
          const Eigen::Vector3d d = s.position - c.centre;
          held = held || (s.time >= c.t0 && s.time <= c.t1 &&
                          d.head<2>().norm() <= c.radius - o.robot_radius + 1e-12 &&
                          std::abs(d.z()) <= c.half_height - 0.5 * o.robot_height + 1e-12);
        }
        EXPECT_TRUE(held) << "cap " << cap << " t " << s.time;
      }
    }
  }
}

TEST(InterRobot, NoCollisionOfTheExactModelIsMissed) {
  const PrimitiveLibrary library;
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int collisions = 0, free = 0, false_alarms_uncapped = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const auto own = random_trajectory(rng, library, 3.0, 0.0);
    const auto peer = random_trajectory(rng, library, 3.0, 0.5 * u(rng));
    for (std::size_t cap : {1u, 2u, 4u, 8u, 1000u}) {
      InterRobotOptions o;
      o.max_cylinders = cap;
      PeerTrajectory p;
      p.rank = {0, 1};
      p.trajectory = peer;
      InterRobotChecker checker(o, RobotRank{1, 2}, own.front().position, {p});
      ASSERT_EQ(checker.active_peers(), 1u);
      const bool brute = brute_collide(own, peer, o);
      const bool fast_free = checker.trajectory_free(own);
      if (brute) {
        EXPECT_FALSE(fast_free) << "missed a collision, trial " << trial << " cap " << cap;
      }
      if (cap == 1000u) {
        (brute ? collisions : free)++;
        false_alarms_uncapped += !brute && !fast_free;
      }
    }
  }
  EXPECT_GT(collisions, 20);
  EXPECT_GT(free, 20);
  // Uncapped, a cylinder spans one 0.1 s sample interval: false alarms stay rare.
  EXPECT_LT(false_alarms_uncapped, free / 5);
}

/// A straight flight at constant velocity, sampled every 0.1 s.
std::vector<TimedPosition> straight(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double t0,
                                    double t1) {
  std::vector<TimedPosition> out;
  const int n = static_cast<int>(std::lround((t1 - t0) / 0.1));
  for (int i = 0; i <= n; ++i)
    out.push_back({t0 + 0.1 * i, from + (to - from) * (static_cast<double>(i) / n)});
  return out;
}

TEST(InterRobot, CrossingAtDifferentTimesConflictsOnlyWhenTheCapMergesTime) {
  const auto a = straight({-3, 0, 0}, {3, 0, 0}, 0.0, 3.0);  // passes the origin at 1.5 s, parks at (3, 0)
  const auto b = straight({0, -3, 0}, {0, 3, 0}, 5.0, 8.0);  // passes the origin at 6.5 s
  InterRobotOptions o;
  ASSERT_FALSE(brute_collide(a, b, o));
  PeerTrajectory peer{{0, 1}, std::nullopt, a};
  o.max_cylinders = 30;
  EXPECT_TRUE(InterRobotChecker(o, {1, 2}, b.front().position, {peer}).trajectory_free(b));
  o.max_cylinders = 1;  // one cylinder each over all time: the paths' overlap in space is a conflict
  EXPECT_FALSE(InterRobotChecker(o, {1, 2}, b.front().position, {peer}).trajectory_free(b));
}

TEST(InterRobot, PrioritiesAndActivationRadius) {
  const auto a = straight({-3, 0, 0}, {3, 0, 0}, 0.0, 3.0);
  const auto b = straight({0, -3, 0}, {0, 3, 0}, 0.0, 3.0);  // both at the origin at 1.5 s
  InterRobotOptions o;
  o.activation_radius = 10.0;
  ASSERT_TRUE(brute_collide(a, b, o));
  PeerTrajectory peer{{0, 7}, Eigen::Vector3d(-3, 0, 0), a};
  EXPECT_FALSE(
      InterRobotChecker(o, {1, 2}, b.front().position, {peer}).trajectory_free(b));  // higher: checked
  peer.rank = {2, 7};
  // Lower-ranked: by default its committed motion is kept clear of too; under the pure priority rule it
  // is the lower one's job alone.
  InterRobotChecker both(o, {1, 2}, b.front().position, {peer});
  EXPECT_EQ(both.stats().lower_active, 1u);
  EXPECT_FALSE(both.trajectory_free(b));
  o.avoid_lower_ranked = false;
  EXPECT_TRUE(InterRobotChecker(o, {1, 2}, b.front().position, {peer}).trajectory_free(b));
  o.avoid_lower_ranked = true;
  // A lower-ranked peer sharing no trajectory is held at its latest position.
  const PeerTrajectory parked{{2, 7}, Eigen::Vector3d(0, 1, 0), {}};
  EXPECT_FALSE(InterRobotChecker(o, {1, 2}, b.front().position, {parked}).trajectory_free(b));
  const PeerTrajectory aside{{2, 7}, Eigen::Vector3d(3, 3, 0), {}};  // 3 m off b's path: clear
  EXPECT_TRUE(InterRobotChecker(o, {1, 2}, b.front().position, {aside}).trajectory_free(b));
  peer.rank = {1, 1};
  EXPECT_FALSE(
      InterRobotChecker(o, {1, 2}, b.front().position, {peer}).trajectory_free(b));  // tie: lower id first
  peer.rank = {0, 7};
  peer.latest_position = Eigen::Vector3d(-30, 0, 0);  // odometry says it is far away
  InterRobotChecker far(o, {1, 2}, b.front().position, {peer});
  EXPECT_EQ(far.active_peers(), 0u);
  EXPECT_TRUE(far.trajectory_free(b));
  EXPECT_EQ(far.stats().cylinder_checks, 0u);
}

TEST(InterRobot, PlannerChecksOnlyTheFirstDepthAndAvoidsTheHigherRankedPeer) {
  // Open known space; a higher-ranked peer hovers 1.6 m ahead of the robot.
  occupancy::OccupancyGrid grid = test::make_grid({100, 100, 30}, 0.1);
  test::fill(grid, grid.clamp_min_log_odds(), [](const Eigen::Vector3d& c) { return c.x() < 0.5; });
  PeerTrajectory peer{{0, 1}, Eigen::Vector3d(1.6, 0, 0), straight({1.6, 0, 0}, {1.6, 0, 0}, 0.0, 2.0)};
  InterRobotOptions o;
  MctsPlanner planner;
  FlatState start;  // at the origin facing +x (toward the peer and the unknown space behind it)
  InterRobotChecker checker(o, {1, 2}, start.position, {peer});
  std::size_t calls = 0;
  const FirstDepthFilter filter = [&](const MotionPrimitive& p, const MotionPrimitive& s) {
    ++calls;
    return checker.candidate_free(p, s);
  };
  const Plan plan = planner.plan(grid, start, 150, 3, filter);
  ASSERT_TRUE(plan.safe);
  EXPECT_LE(calls, planner.library().size());  // first depth only: each root action at most once
  EXPECT_GT(checker.stats().conflicts, 0u);    // some candidates flew into the peer
  EXPECT_FALSE(brute_collide(timed_positions(plan.primitives.front(), plan.stopping), peer.trajectory, o));
  // Without the filter the planner would fly toward the unknown space through the peer.
  const Plan blind = planner.plan(grid, start, 150, 3);
  EXPECT_TRUE(brute_collide(timed_positions(blind.primitives.front(), blind.stopping), peer.trajectory, o));
}

}  // namespace
}  // namespace speleo::planning
