#include "speleo/planning/mcts_planner.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "planning_test_grids.hpp"
#include "speleo/planning/speed_policy.hpp"

namespace speleo::planning {
namespace {

/// A closed room |x|, |y| < 3.5, |z| < 1.2 m (saturated walls), saturated free inside, except an unknown
/// region on the side @p side (+1: x > 1.5, -1: x < -1.5).
occupancy::OccupancyGrid room_with_unknown_side(int side) {
  occupancy::OccupancyGrid grid = test::make_grid({80, 80, 30}, 0.1);
  const float free = grid.clamp_min_log_odds(), wall = grid.clamp_max_log_odds();
  test::fill(grid, wall, [](const Eigen::Vector3d&) { return true; });
  test::fill(grid, free, [](const Eigen::Vector3d& c) {
    return std::abs(c.x()) < 3.5 && std::abs(c.y()) < 3.5 && std::abs(c.z()) < 1.2;
  });
  test::fill(grid, 0.0f, [side](const Eigen::Vector3d& c) { return side * c.x() > 1.5; });
  return grid;
}

/// Every sampled state of the plan and its stopping primitive clear by brute force.
void expect_plan_clear(const occupancy::OccupancyGrid& grid, const Plan& plan, const CollisionOptions& o) {
  for (const MotionPrimitive& p : plan.primitives) {
    for (const FlatState& s : p.samples())
      ASSERT_TRUE(test::brute_free(grid, s.position, o)) << s.position.transpose();
  }
  for (const FlatState& s : plan.stopping.samples()) ASSERT_TRUE(test::brute_free(grid, s.position, o));
}

TEST(MctsPlanner, HeadsTowardTheUnknownRegion) {
  MctsPlanner planner;
  for (int side : {1, -1}) {
    const occupancy::OccupancyGrid grid = room_with_unknown_side(side);
    FlatState start;
    start.yaw = M_PI / 2;  // facing +y: nothing unknown in view
    const Plan plan = planner.plan(grid, start, 0, 42);
    ASSERT_TRUE(plan.safe);
    EXPECT_GT(plan.reward, 1.0);
    const FlatState end = plan.primitives.back().end();
    // Turned and/or moved toward the unknown side.
    const double toward = side * (end.position.x() - start.position.x()) + side * std::cos(end.yaw);
    EXPECT_GT(toward, 0.3) << "side " << side << " end " << end.position.transpose() << " yaw " << end.yaw;
    const FlatState first = plan.primitives.front().end();
    EXPECT_GT(side * (first.position.x() + std::cos(first.yaw)), 0.0) << "first primitive, side " << side;
    expect_plan_clear(grid, plan, planner.options().collision);
  }
}

TEST(MctsPlanner, NeverReturnsACollidingPlan) {
  PlannerOptions options;
  options.budget = 60;
  MctsPlanner planner(options);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int plans = 0;
  std::size_t rejected = 0;
  for (int trial = 0; trial < 12; ++trial) {
    // Known free space with random saturated boulders and unknown patches.
    occupancy::OccupancyGrid grid = test::make_grid({70, 70, 24}, 0.1);
    test::fill(grid, grid.clamp_min_log_odds(), [](const Eigen::Vector3d&) { return true; });
    for (int b = 0; b < 25; ++b) {
      const Eigen::Vector3d c(3.0 * u(rng), 3.0 * u(rng), 0.8 * u(rng));
      const double r = 0.2 + 0.3 * std::abs(u(rng));
      const float value = b % 3 == 0 ? 0.0f : grid.clamp_max_log_odds();
      test::fill(grid, value, [&](const Eigen::Vector3d& x) { return (x - c).norm() < r; });
    }
    FlatState start;
    start.position = Eigen::Vector3d(0.5 * u(rng), 0.5 * u(rng), 0.0);
    start.yaw = M_PI * u(rng);
    start.velocity = Eigen::Vector3d(0.5 * u(rng), 0.5 * u(rng), 0.0);
    if (!test::brute_free(grid, start.position, options.collision)) continue;
    const Plan plan = planner.plan(grid, start, 0, trial);
    if (!plan.safe) continue;
    ++plans;
    expect_plan_clear(grid, plan, options.collision);
    for (const MotionPrimitive& p : plan.primitives) {
      EXPECT_TRUE(respects_unknown_limit(grid, p, options.limits, options.library.unknown_lookahead));
    }
    rejected += plan.stats.rejected_collision;
  }
  EXPECT_GE(plans, 6);
  EXPECT_GT(rejected, 0u);  // the boulders did constrain the search
}

TEST(MctsPlanner, BoxedInGivesNoSafePlan) {
  occupancy::OccupancyGrid grid = test::make_grid({40, 40, 20}, 0.1);
  test::fill(grid, grid.clamp_max_log_odds(), [](const Eigen::Vector3d&) { return true; });
  test::fill(grid, grid.clamp_min_log_odds(),
             [](const Eigen::Vector3d& c) { return c.norm() < 0.45; });  // the start itself collides
  MctsPlanner planner;
  const Plan plan = planner.plan(grid, FlatState{}, 30, 1);
  EXPECT_FALSE(plan.safe);
  EXPECT_TRUE(plan.primitives.empty());
  EXPECT_TRUE(plan.stopping.is_stopping());
}

TEST(MctsPlanner, SameSeedSamePlan) {
  const occupancy::OccupancyGrid grid = room_with_unknown_side(1);
  MctsPlanner a, b;
  FlatState start;
  start.yaw = 0.3;
  const Plan p1 = a.plan(grid, start, 80, 5);
  const Plan p2 = b.plan(grid, start, 80, 5);
  const Plan p3 = a.plan(grid, start, 80, 5);  // reuse of the planner's scratch changes nothing
  EXPECT_EQ(p1.actions, p2.actions);
  EXPECT_EQ(p1.actions, p3.actions);
  EXPECT_EQ(p1.reward, p2.reward);
  EXPECT_EQ(p1.reward, p3.reward);
  EXPECT_EQ(p1.stats.nodes, p2.stats.nodes);
}

TEST(MctsPlanner, ExhaustiveSearchAgreesWithMctsOnATinyTree) {
  PlannerOptions options;
  options.library.speeds_xy = {0.0, 1.0};
  options.library.speeds_z = {0.0};
  options.library.yaw_rates = {-0.5, 0.5};
  options.horizon = 4.0;  // depth 2: at most 4 + 16 nodes
  MctsPlanner planner(options);
  ASSERT_EQ(planner.library().size(), 4u);
  for (int side : {1, -1}) {
    const occupancy::OccupancyGrid grid = room_with_unknown_side(side);
    FlatState start;
    start.position = Eigen::Vector3d(0.0, 0.3 * side, 0.0);
    start.yaw = 1.2;
    const Plan best = planner.exhaustive_plan(grid, start);
    ASSERT_TRUE(best.safe);
    EXPECT_LE(best.stats.nodes, 20u);
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      const Plan mcts = planner.plan(grid, start, 40, seed);  // enough to expand the whole tree
      EXPECT_EQ(mcts.stats.nodes, best.stats.nodes);
      EXPECT_EQ(mcts.actions, best.actions) << "seed " << seed;
      EXPECT_EQ(mcts.reward, best.reward);
      const Plan small = planner.plan(grid, start, 3, seed);  // a partial tree never beats the optimum
      EXPECT_LE(small.reward, best.reward);
    }
  }
}

TEST(MctsPlanner, ReplanningAtOneHertzKeepsClearAndFollowsThePlans) {
  const occupancy::OccupancyGrid grid = room_with_unknown_side(1);
  PlannerOptions options;
  options.budget = 60;
  MctsPlanner planner(options);
  FlatState state;
  state.yaw = M_PI / 2;
  for (int cycle = 0; cycle < 6; ++cycle) {
    const Plan plan = planner.plan(grid, state, 0, 100 + cycle);
    ASSERT_TRUE(plan.safe) << "cycle " << cycle;
    expect_plan_clear(grid, plan, options.collision);
    const FlatState next = plan.state_at(options.replan_period);
    EXPECT_NEAR(next.time - state.time, options.replan_period, 1e-9);
    state = next;
  }
  // The unknown side (x > 1.5) drew it: it faces or moved that way.
  EXPECT_GT(state.position.x() + std::cos(state.yaw), 0.5)
      << state.position.transpose() << " yaw " << state.yaw;
}

TEST(MctsPlanner, InvalidOptionsNameTheField) {
  PlannerOptions o;
  o.horizon = 1.0;
  try {
    MctsPlanner p(o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("horizon"), std::string::npos);
  }
  o = {};
  o.replan_period = 3.0;
  EXPECT_THROW(MctsPlanner{o}, std::invalid_argument);
}

}  // namespace
}  // namespace speleo::planning
