#pragma once
/// @file mcts_planner.hpp
/// @brief Receding-horizon exploration planning (§2.2 of the paper, after Goel et al. 2019): Monte Carlo
/// tree search (UCT) over sequences of motion primitives up to a time horizon, reward = the CSQMI gathered
/// along the sequence, every node collision-checked together with its stopping primitive.
///
/// Tree. The root is the current state; a node's children are the library's actions from the node's end
/// state, each made into a primitive (primitive_library.hpp). A child exists only when it is valid: the
/// action is available there (the unknown-space speed limit), its primitive is collision-free and so is
/// its stopping primitive (collision_checker.hpp); at the first depth it must also pass the optional
/// first-depth filter (the inter-robot check, inter_robot.hpp). The depth is floor(horizon / duration).
///
/// Reward. A node's reward is the CSQMI along its primitive (information_reward.hpp) with the voxels
/// counted by its ancestors treated as counted (redundant beams skipped), so it depends on the path only.
/// A path's return is the sum of its nodes' rewards.
///
/// Search. Each iteration selects by UCT (mean return / best return so far + c sqrt(ln N / n)) down to a
/// node with untried actions, expands one valid child (trying actions in a seeded random order), plays a
/// rollout of random valid actions to the horizon (not added to the tree; `rollout` off: none) and backs
/// the path's return up. The plan is the tree path of highest return (ties: the one found first), so with
/// a budget that expands the whole tree the search is exhaustive (exhaustive_plan() is that oracle).
///
/// Replanning: the robot runs a plan's first primitive for `replan_period` (1 s; primitives last 2 s) and
/// plans again from the state it will then be in (Plan::state_at); the first primitive's stopping
/// primitive, checked safe, is the fallback while no newer plan exists.

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "speleo/occupancy/occupancy_grid.hpp"
#include "speleo/planning/collision_checker.hpp"
#include "speleo/planning/information_reward.hpp"
#include "speleo/planning/motion_primitive.hpp"
#include "speleo/planning/primitive_library.hpp"

namespace speleo::planning {

struct PlannerOptions {
  MotionLimits limits;
  PrimitiveLibraryOptions library;
  CollisionOptions collision;
  DepthSensorModel sensor;
  InformationOptions information;
  double horizon = 6.0;        ///< seconds: three 2 s primitives deep
  std::size_t budget = 200;    ///< default iterations per planning cycle (see docs/benchmarks.md)
  double exploration = 0.7;    ///< UCT constant c
  bool rollout = true;         ///< random rollouts to the horizon
  double replan_period = 1.0;  ///< seconds between plans (1 Hz)

  /// @throws std::invalid_argument naming the first bad field.
  void validate() const;
  /// Tree depth: floor(horizon / primitive duration), at least 1.
  [[nodiscard]] int depth() const;
};

/// Accepts or rejects a first-depth candidate (its primitive and its stopping primitive).
using FirstDepthFilter =
    std::function<bool(const MotionPrimitive& primitive, const MotionPrimitive& stopping)>;

struct PlanStats {
  std::size_t iterations = 0;
  std::size_t nodes = 0;                 ///< tree nodes (root excluded)
  std::size_t rejected_unavailable = 0;  ///< actions unavailable (unknown-space limit)
  std::size_t rejected_collision = 0;    ///< primitive or stopping primitive collides
  std::size_t rejected_filter = 0;       ///< first-depth filter (inter-robot) said no
  std::size_t rollout_steps = 0;
  InformationStats information;
};

struct Plan {
  /// Whether a valid first primitive exists; when false `primitives` is empty and `stopping` is the
  /// stopping primitive from the current state (checked or not: see `stopping_safe`).
  bool safe = false;
  std::vector<std::size_t> actions;         ///< library action indices
  std::vector<MotionPrimitive> primitives;  ///< the sequence, each starting where the last ended
  MotionPrimitive stopping;                 ///< from the end of the first primitive
  bool stopping_safe = false;
  double reward = 0.0;  ///< the path's return (nats)
  PlanStats stats;

  /// The state @p t seconds into the plan (along the primitives; past the end: the last state).
  [[nodiscard]] FlatState state_at(double t) const;
};

class MctsPlanner {
 public:
  /// @throws std::invalid_argument when the options are invalid.
  explicit MctsPlanner(const PlannerOptions& options = {});

  [[nodiscard]] const PlannerOptions& options() const { return options_; }
  [[nodiscard]] const PrimitiveLibrary& library() const { return library_; }

  /// One planning cycle on @p grid from @p current: @p budget iterations (0: options().budget), random
  /// choices from @p seed (the same inputs give the same plan).
  [[nodiscard]] Plan plan(const occupancy::OccupancyGrid& grid, const FlatState& current, std::size_t budget,
                          std::uint64_t seed, const FirstDepthFilter& first_depth = {});

  /// The oracle: every valid sequence of the tree to @p depth (0: options().depth()) evaluated, the best
  /// returned (ties: lowest action indices in order). Exponential: tiny libraries only.
  [[nodiscard]] Plan exhaustive_plan(const occupancy::OccupancyGrid& grid, const FlatState& current,
                                     int depth = 0, const FirstDepthFilter& first_depth = {});

 private:
  PlannerOptions options_;
  PrimitiveLibrary library_;
  CountedCells counted_;
};

}  // namespace speleo::planning
