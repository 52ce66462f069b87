#include "speleo/planning/explorer.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "planning_test_grids.hpp"

namespace speleo::planning {
namespace {

/// A closed room |x|, |y| < 3.5, |z| < 1.2 m, known free inside, unknown beyond x > 1.5.
occupancy::OccupancyGrid room() {
  occupancy::OccupancyGrid grid = test::make_grid({80, 80, 30}, 0.1);
  const float free = grid.clamp_min_log_odds(), wall = grid.clamp_max_log_odds();
  test::fill(grid, wall, [](const Eigen::Vector3d&) { return true; });
  test::fill(grid, free, [](const Eigen::Vector3d& c) {
    return std::abs(c.x()) < 3.5 && std::abs(c.y()) < 3.5 && std::abs(c.z()) < 1.2;
  });
  test::fill(grid, 0.0f, [](const Eigen::Vector3d& c) { return c.x() > 1.5; });
  return grid;
}

ExplorerOptions small_budget() {
  ExplorerOptions o;
  o.planner.budget = 40;
  return o;
}

TEST(Explorer, FollowsEachAdoptedPlanAndReplansAtOneHertz) {
  const occupancy::OccupancyGrid grid = room();
  FlatState start;
  start.yaw = M_PI / 2;
  start.time = 10.0;  // the team clock need not start at 0
  Explorer explorer(start, small_budget());
  const double dt = 0.1;
  for (int step = 0; step < 60; ++step) {
    if (explorer.replan_due()) {
      const ExplorerCycle& cycle = explorer.replan(grid, {}, 7 + step);
      ASSERT_TRUE(cycle.adopted) << "t " << explorer.time();
      // Oracle: the plan's own first primitive, 0.5 s on, is where the explorer will be.
      const FlatState expected = cycle.plan.primitives.front().state_at(0.5);
      const FlatState before = explorer.state();
      for (int k = 0; k < 5; ++k) {
        const FlatState& s = explorer.advance(dt);
        ASSERT_LE((s.position - before.position).norm(), 2.0 * 0.1 * (k + 1) + 1e-9);
        ASSERT_TRUE(test::brute_free(grid, s.position, explorer.options().planner.collision));
      }
      step += 4;
      EXPECT_NEAR((explorer.state().position - expected.position).norm(), 0.0, 1e-9);
      EXPECT_NEAR(explorer.state().yaw, expected.yaw, 1e-9);
      continue;
    }
    const FlatState& s = explorer.advance(dt);
    ASSERT_TRUE(test::brute_free(grid, s.position, explorer.options().planner.collision));
  }
  EXPECT_NEAR(explorer.time(), 16.0, 1e-9);
  EXPECT_EQ(explorer.stats().cycles, 6u);  // t = 10, 11, ..., 15
  EXPECT_EQ(explorer.stats().fallbacks, 0u);
  EXPECT_GT(explorer.stats().distance_m, 0.5);
}

TEST(Explorer, BoxedInFallsBackAndHovers) {
  occupancy::OccupancyGrid grid = test::make_grid({40, 40, 20}, 0.1);
  test::fill(grid, grid.clamp_max_log_odds(), [](const Eigen::Vector3d& c) { return c.norm() > 0.35; });
  test::fill(grid, grid.clamp_min_log_odds(), [](const Eigen::Vector3d& c) { return c.norm() <= 0.35; });
  // The robot's 0.5 m sphere already touches the walls: every primitive (turning in place too) collides.
  Explorer explorer(FlatState{}, small_budget());
  for (int i = 0; i < 30; ++i) {
    if (explorer.replan_due()) {
      EXPECT_FALSE(explorer.replan(grid, {}, i).adopted);
    }
    (void)explorer.advance(0.1);
  }
  EXPECT_EQ(explorer.stats().fallbacks, 3u);
  EXPECT_EQ(explorer.stats().adopted, 0u);
  EXPECT_NEAR(explorer.state().position.norm(), 0.0, 1e-12);
  EXPECT_EQ(explorer.shared_trajectory().size(), 1u);  // hovering: one point, held forever
}

/// The robot flies off in the room; then its grid boxes it in (every plan and its stop collide) while it
/// is moving. Without emergency_stop it flies on along the committed motion; with it, it brakes now, along
/// the stop from where it is, and comes to rest at that stop's end: nearer than the committed motion's.
TEST(Explorer, BoxedInWhileMovingStopsNowRatherThanFlyingOnIntoTheWalls) {
  const occupancy::OccupancyGrid open = room();
  const auto rest_after_box = [&](bool emergency, std::size_t& emergencies, Eigen::Vector3d& boxed_at,
                                  Eigen::Vector3d& stop_end) {
    ExplorerOptions o = small_budget();
    o.emergency_stop = emergency;
    Explorer explorer(FlatState{}, o);
    EXPECT_TRUE(explorer.replan(open, {}, 3).adopted);
    for (int i = 0; i < 5; ++i) (void)explorer.advance(0.1);
    EXPECT_GT(explorer.state().velocity.norm(), 0.2);  // moving when the walls close in
    boxed_at = explorer.state().position;
    occupancy::OccupancyGrid boxed = test::make_grid({80, 80, 30}, 0.1);
    test::fill(boxed, boxed.clamp_max_log_odds(),
               [&](const Eigen::Vector3d& c) { return (c - boxed_at).norm() > 0.35; });
    test::fill(boxed, boxed.clamp_min_log_odds(),
               [&](const Eigen::Vector3d& c) { return (c - boxed_at).norm() <= 0.35; });
    for (int i = 0; i < 5; ++i) (void)explorer.advance(0.1);  // to the next replan
    EXPECT_TRUE(explorer.replan_due());
    boxed_at = explorer.state().position;
    const ExplorerCycle& c = explorer.replan(boxed, {}, 4);
    EXPECT_FALSE(c.adopted);
    stop_end = c.plan.stopping.end().position;
    for (int i = 0; i < 60; ++i) (void)explorer.advance(0.1);
    emergencies = explorer.stats().emergency_stops;
    return explorer.state().position;
  };
  std::size_t with_count = 0, without_count = 0;
  Eigen::Vector3d at_with, at_without, stop_with, stop_without;
  const Eigen::Vector3d rest_with = rest_after_box(true, with_count, at_with, stop_with);
  const Eigen::Vector3d rest_without = rest_after_box(false, without_count, at_without, stop_without);
  EXPECT_NEAR((at_with - at_without).norm(), 0.0, 1e-12);  // the same flight up to the box
  EXPECT_EQ(with_count, 1u);
  EXPECT_EQ(without_count, 0u);
  EXPECT_NEAR((rest_with - stop_with).norm(), 0.0, 1e-9);  // came to rest where the stop ends
  EXPECT_LT((rest_with - at_with).norm() + 0.05, (rest_without - at_without).norm());
}

TEST(Explorer, SharedTrajectoryStartsNowAndMatchesTheMotionFollowed) {
  const occupancy::OccupancyGrid grid = room();
  FlatState start;
  start.yaw = 0.0;
  Explorer explorer(start, small_budget());
  ASSERT_TRUE(explorer.replan(grid, {}, 3).adopted);
  (void)explorer.advance(0.35);
  const std::vector<TimedPosition> shared = explorer.shared_trajectory();
  ASSERT_GE(shared.size(), 2u);
  EXPECT_DOUBLE_EQ(shared.front().time, explorer.time());
  for (std::size_t i = 1; i < shared.size(); ++i) ASSERT_GT(shared[i].time, shared[i - 1].time);
  // Advancing along the shared samples reproduces them (the explorer follows what it shares).
  for (std::size_t i = 1; i < shared.size(); ++i) {
    (void)explorer.advance(shared[i].time - explorer.time());
    ASSERT_NEAR((explorer.state().position - shared[i].position).norm(), 0.0, 1e-9) << i;
  }
}

TEST(Explorer, LowerRankedRobotKeepsClearOfAParkedHigherRankedPeer) {
  const occupancy::OccupancyGrid grid = room();
  ExplorerOptions o = small_budget();
  o.rank = {0, 2};
  FlatState start;
  start.yaw = 0.0;
  Explorer explorer(start, o);
  PeerTrajectory peer;
  peer.rank = {0, 1};
  peer.latest_position = Eigen::Vector3d(1.6, 0.0, 0.0);
  peer.trajectory = {{0.0, *peer.latest_position}};
  std::size_t conflicts = 0;
  for (int step = 0; step < 80; ++step) {
    if (explorer.replan_due()) conflicts += explorer.replan(grid, {peer}, 11 + step).inter_robot.conflicts;
    const FlatState& s = explorer.advance(0.1);
    const Eigen::Vector3d d = s.position - *peer.latest_position;
    const bool apart =
        d.head<2>().norm() >= 2 * o.inter_robot.robot_radius || std::abs(d.z()) >= o.inter_robot.robot_height;
    ASSERT_TRUE(apart) << "t " << explorer.time() << " at " << s.position.transpose();
  }
  EXPECT_GT(conflicts, 0u);  // the peer sat where the unknown side drew it
  EXPECT_EQ(explorer.stats().inter_robot_rejected, conflicts);
}

/// A straight corridor along x (free |y| < 0.8, |z| < 0.7 for -7.5 < x < 7.5, walls around), known up to
/// x = 3.3 and unknown beyond: with a 0.5 m collision radius the only way on is straight ahead.
occupancy::OccupancyGrid corridor() {
  occupancy::OccupancyGrid grid = test::make_grid({160, 30, 20}, 0.1);
  test::fill(grid, grid.clamp_max_log_odds(), [](const Eigen::Vector3d&) { return true; });
  test::fill(grid, grid.clamp_min_log_odds(), [](const Eigen::Vector3d& c) {
    return std::abs(c.x()) < 7.5 && std::abs(c.y()) < 0.8 && std::abs(c.z()) < 0.7;
  });
  test::fill(grid, 0.0f, [](const Eigen::Vector3d& c) {
    return c.x() > 3.3 && std::abs(c.x()) < 7.5 && std::abs(c.y()) < 0.8 && std::abs(c.z()) < 0.7;
  });
  return grid;
}

/// Two real explorers: the higher-ranked one (id 1) starts at the corridor's origin facing its unknown
/// end; the lower-ranked one (id 2) sits in the corridor at (2.5, 0, 0), boxed in on its own grid so it
/// never has a safe plan. Both replan at 1 Hz in rank order, sharing odometry and committed motions, for
/// 8 s. Returns the cycles in which the parked robot had no plan and the first time the two cylinders
/// overlapped (negative: never).
struct ParkedRun {
  std::size_t parked_fallbacks = 0;
  std::size_t higher_rejected = 0;  ///< the higher-ranked robot's candidates refused by the peer check
  double first_contact = -1.0;
};

ParkedRun run_into_parked_lower_ranked(bool fixed) {
  const occupancy::OccupancyGrid grid = corridor();
  const Eigen::Vector3d parked_at(2.5, 0.0, 0.0);
  occupancy::OccupancyGrid boxed = test::make_grid({40, 40, 20}, 0.1, parked_at);
  test::fill(boxed, boxed.clamp_max_log_odds(),
             [&](const Eigen::Vector3d& c) { return (c - parked_at).norm() > 0.35; });
  test::fill(boxed, boxed.clamp_min_log_odds(),
             [&](const Eigen::Vector3d& c) { return (c - parked_at).norm() <= 0.35; });
  ExplorerOptions o = small_budget();
  o.inter_robot.avoid_lower_ranked = fixed;
  o.stop_without_plan = fixed;
  o.planner.sensor.max_range = 2.5;  // the unknown end is out of sight from the start: it must fly there
  ExplorerOptions high = o, low = o;
  high.rank = {0, 1};
  low.rank = {0, 2};
  FlatState a, b;
  b.position = parked_at;
  Explorer first(a, high), second(b, low);
  ParkedRun run;
  for (int step = 0; step < 80 && run.first_contact < 0.0; ++step) {
    if (first.replan_due()) {
      (void)first.replan(grid, {{second.rank(), second.state().position, second.shared_trajectory()}},
                         11 + step);
    }
    if (second.replan_due()) {
      const ExplorerCycle& c =
          second.replan(boxed, {{first.rank(), first.state().position, first.shared_trajectory()}}, 5 + step);
      run.parked_fallbacks += c.adopted ? 0 : 1;
    }
    (void)first.advance(0.1);
    (void)second.advance(0.1);
    const Eigen::Vector3d d = first.state().position - second.state().position;
    const bool apart =
        d.head<2>().norm() >= 2 * o.inter_robot.robot_radius || std::abs(d.z()) >= o.inter_robot.robot_height;
    if (!apart) run.first_contact = first.time();
    std::fprintf(stderr, "%d t %.1f %.2f %.2f %.2f adopted %d\n", (int)fixed, first.time(),
                 first.state().position.x(), first.state().position.y(), first.state().position.z(),
                 (int)first.last_cycle().adopted);
  }
  run.higher_rejected = first.stats().inter_robot_rejected;
  return run;
}

TEST(Explorer, HigherRankedRobotKeepsClearOfALowerRankedOneWithoutAPlan) {
  // The oracle: the same run under the pure priority rule (the higher-ranked robot ignores the lower one,
  // which keeps its old motion) ends in contact, as it did in the harness sweeps.
  const ParkedRun unfixed = run_into_parked_lower_ranked(false);
  ASSERT_GE(unfixed.first_contact, 0.0) << "the scenario no longer reproduces the contact";
  const ParkedRun fixed = run_into_parked_lower_ranked(true);
  EXPECT_LT(fixed.first_contact, 0.0) << "contact at t " << fixed.first_contact;
  EXPECT_EQ(unfixed.higher_rejected, 0u);  // under the pure rule it never looked
  EXPECT_GT(fixed.higher_rejected, 0u);    // the parked robot's cylinders are what held it back
  EXPECT_EQ(fixed.parked_fallbacks, 8u);   // the parked robot never had a plan, at 1 Hz for 8 s
}

TEST(Explorer, NeverDescendsIntoSpaceItHasNotSeen) {
  // Known free everywhere in the room except below z = -0.55 (never seen): the column a descent would
  // need (radius 0.5 m + one voxel) reaches into it from the start height, so no state may move down.
  occupancy::OccupancyGrid grid = test::make_grid({80, 80, 40}, 0.1);
  test::fill(grid, grid.clamp_max_log_odds(), [](const Eigen::Vector3d&) { return true; });
  test::fill(grid, grid.clamp_min_log_odds(), [](const Eigen::Vector3d& c) {
    return std::abs(c.x()) < 3.5 && std::abs(c.y()) < 3.5 && std::abs(c.z()) < 1.9;
  });
  test::fill(grid, 0.0f, [](const Eigen::Vector3d& c) { return c.z() < -0.55; });
  Explorer explorer(FlatState{}, small_budget());
  for (int step = 0; step < 100; ++step) {
    if (explorer.replan_due()) (void)explorer.replan(grid, {}, 21 + step);
    const FlatState& s = explorer.advance(0.1);
    ASSERT_GE(s.velocity.z(), -0.01) << "t " << explorer.time();
    ASSERT_GE(s.position.z(), -1e-9);
  }
  EXPECT_GT(explorer.stats().vertical_rejected, 0u);  // descending actions were candidates, and refused
}

// Slots on the team clock at a phase: the cycles fall at phase + k period whatever the start, with a
// unix-sized clock as the robots' (oracle: the closed form, each cycle's time against it).
TEST(Explorer, PlansAtItsPhaseOfTheTeamClockWhenGivenOne) {
  const occupancy::OccupancyGrid grid = room();
  for (const double base : {0.0, 1.8e9}) {
    for (const double phase : {0.0, 0.25, 0.5, 0.999}) {
      ExplorerOptions o = small_budget();
      o.replan_phase = phase;
      FlatState start;
      start.time = base + 10.4;
      Explorer explorer(start, o);
      const double dt = 0.05;
      std::vector<double> cycles;
      for (int step = 0; step < 80; ++step) {
        if (explorer.replan_due()) cycles.push_back(explorer.replan(grid, {}, step).time);
        (void)explorer.advance(dt);
      }
      // First slot at or after 10.4: 10 + phase when phase >= 0.4, else 11 + phase; then one a second.
      const double first = base + (phase >= 0.4 - 1e-12 ? 10.0 : 11.0) + phase;
      ASSERT_GE(cycles.size(), 3u) << phase;
      for (std::size_t k = 0; k < cycles.size(); ++k) {
        const double slot = first + static_cast<double>(k);
        // Each cycle runs on the first step at or after its slot (0.05 s steps; float time at 1.8e9 s).
        EXPECT_GE(cycles[k], slot - 1e-6) << "phase " << phase << " cycle " << k;
        EXPECT_LT(cycles[k], slot + dt + 1e-6) << "phase " << phase << " cycle " << k;
      }
    }
  }
  // Without a phase the first cycle is the start itself.
  FlatState start;
  start.time = 10.4;
  Explorer plain(start, small_budget());
  EXPECT_TRUE(plain.replan_due());
  EXPECT_EQ(plain.next_replan_time(), 10.4);
}

TEST(Explorer, StaggeredPhasesFollowTheRankOrder) {
  // Ranks: priority first, then id. Oracle: the team sorted by hand.
  const std::vector<RobotRank> team = {{0, 3}, {-1, 7}, {0, 1}};  // order: 7, 1, 3
  EXPECT_DOUBLE_EQ(staggered_phase({-1, 7}, team, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(staggered_phase({0, 1}, team, 1.0), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(staggered_phase({0, 3}, team, 1.0), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(staggered_phase({0, 1}, {{0, 1}}, 1.0), 0.0);  // alone
  EXPECT_DOUBLE_EQ(staggered_phase({0, 2}, {{0, 1}, {0, 2}}, 0.5), 0.25);
  EXPECT_THROW((void)staggered_phase({0, 9}, team, 1.0), std::invalid_argument);
  EXPECT_THROW((void)staggered_phase({0, 1}, {{0, 1}, {0, 1}}, 1.0), std::invalid_argument);
  EXPECT_THROW((void)staggered_phase({0, 1}, team, 0.0), std::invalid_argument);
}

TEST(Explorer, RejectsBadInput) {
  FlatState bad;
  bad.position.x() = std::nan("");
  EXPECT_THROW(Explorer(bad, {}), std::invalid_argument);
  ExplorerOptions o;
  o.inter_robot.robot_radius = -1.0;
  EXPECT_THROW(Explorer(FlatState{}, o), std::invalid_argument);
  for (const double phase : {-0.1, 1.0, std::nan("")}) {
    ExplorerOptions p;
    p.replan_phase = phase;  // must be in [0, replan_period = 1 s)
    EXPECT_THROW(Explorer(FlatState{}, p), std::invalid_argument) << phase;
  }
  Explorer ok(FlatState{}, {});
  EXPECT_THROW((void)ok.advance(-0.1), std::invalid_argument);
}

}  // namespace
}  // namespace speleo::planning
