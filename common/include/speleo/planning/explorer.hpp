#pragma once
/// @file explorer.hpp
/// @brief One exploring robot's loop (§2.2 of the paper): plan from its local grid and pose at 1 Hz, follow
/// the plan in between, fall back to the checked stopping motion when no valid plan exists. DDS-free, so
/// the robot agent (robot_agent/) and the discrete-event team harness (speleo/explore/) run the same code.
///
/// Committed motion. At every moment the robot follows a committed motion: a primitive started at a known
/// time followed by its stopping primitive, then hover where that stops. Both were collision-checked on
/// the grid (and against the peers' shared trajectories: inter_robot.hpp) when they were committed. At the
/// start the committed motion is the stopping primitive from the start state.
///
/// Replanning. replan() plans from the state the robot is in now (state()), with the team clock as the
/// state's time, so the plan's primitives and the shared trajectory carry team-clock times. When the plan
/// is safe its first primitive and stopping primitive become the committed motion. Otherwise, with
/// `stop_without_plan` (the default), the robot stops now: the stopping primitive from the current state
/// becomes the committed motion (then hover) when it is collision-free on the grid, passes the vertical
/// rule and keeps clear of the peers as they are now; failing that (or without the option) the committed
/// motion is kept (the robot finishes the primitive it is on and stops, as the paper's safety rule) while
/// it is still collision-free on the current grid; when the grid now blocks it, with `emergency_stop`
/// (the default) the robot stops now anyway: braking along a stop not shown free beats flying on into what
/// the map now holds (the 700 s sweeps' cave contacts, docs/evaluation.md). A
/// caller replans whenever replan_due() says so (every PlannerOptions::replan_period seconds of its clock).
///
/// Planning slots. By default the first slot is the start and the next ones follow every replan_period.
/// With `replan_phase` the slots sit on the team clock instead, at replan_phase + k replan_period (k an
/// integer; the first at or after the start): robots that share trajectories over a link with latency
/// plan in turn rather than at once, so each plans against its peers' newest plans (robot_agent staggers
/// a team's phases by rank: planner `stagger`).
///
/// The caller owns the clock (advance()) and the grid. The grid must hold the robot's position well inside
/// its window (the collision checker treats space outside the window as blocking): recentre it before
/// replanning.

#include <cstdint>
#include <optional>
#include <vector>

#include "speleo/occupancy/occupancy_grid.hpp"
#include "speleo/planning/flat_state.hpp"
#include "speleo/planning/inter_robot.hpp"
#include "speleo/planning/mcts_planner.hpp"
#include "speleo/planning/motion_primitive.hpp"

namespace speleo::planning {

struct ExplorerOptions {
  PlannerOptions planner;  ///< planner.budget is the iterations per cycle
  InterRobotOptions inter_robot;
  RobotRank rank;  ///< this robot's priority and id (lower first)
  /// Refuse first-depth candidates that climb or descend into space the robot's grid has never seen:
  /// for every sampled state moving vertically (|vz| > 1 cm/s), the voxels straight above (climbing) or
  /// below (descending) it, out to the collision radius plus one voxel, must not be unknown. A forward
  /// camera never sees straight up or down, so without this the `free` unknown policy lets a robot sink
  /// into a floor it never saw (it did, in the first harness trials).
  bool known_vertical_motion = true;
  /// Without a safe plan, stop now along the checked stopping primitive from the current state instead
  /// of finishing a primitive that was checked only against the peers' older plans (see above).
  bool stop_without_plan = true;
  /// Without a safe plan or a safe stop, stop anyway when the committed motion is blocked on the grid.
  bool emergency_stop = true;
  /// Team-clock phase of the planning slots, in [0, replan_period) seconds (see above); none: the slots
  /// start at the start.
  std::optional<double> replan_phase;
  /// @throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// The staggered planning phase of the robot ranked @p own in a team of @p team (every robot's rank,
/// @p own among them): of N robots the i-th in rank order (0 first) plans at i x @p period / N.
/// @throws std::invalid_argument when @p own is not in @p team or @p period is not positive.
[[nodiscard]] double staggered_phase(const RobotRank& own, const std::vector<RobotRank>& team, double period);

/// What one replan() did.
struct ExplorerCycle {
  double time = 0.0;     ///< team clock at the cycle
  bool adopted = false;  ///< a safe plan became the committed motion
  Plan plan;             ///< the planner's answer (its stats included)
  InterRobotStats inter_robot;
};

/// Running totals.
struct ExplorerStats {
  std::size_t cycles = 0;
  std::size_t adopted = 0;
  std::size_t fallbacks = 0;        ///< cycles without a safe plan (stopped, or committed motion kept)
  std::size_t stopped = 0;          ///< of those, cycles that committed the stop from the current state
  std::size_t emergency_stops = 0;  ///< of those, stops not shown free (the committed motion was blocked)
  std::size_t inter_robot_rejected = 0;  ///< first-depth candidates the inter-robot check refused
  std::size_t vertical_rejected = 0;     ///< first-depth candidates moving vertically into unknown space
  double distance_m = 0.0;               ///< path length flown (sum over advance() steps)
};

class Explorer {
 public:
  /// @p start.time is the team clock at the start.
  /// @throws std::invalid_argument when the options are invalid or the start is not finite.
  Explorer(const FlatState& start, const ExplorerOptions& options = {});

  /// Whether a planning cycle is due (the first at once, then every replan_period).
  [[nodiscard]] bool replan_due() const { return time_ >= next_replan_ - 1e-9; }
  /// The oldest planning slot not yet served (start time + k replan_period; a replan serves every slot up
  /// to the clock).
  [[nodiscard]] double next_replan_time() const { return next_replan_; }
  /// One planning cycle at the current state on @p grid (the robot's local grid, same frame as the
  /// peers' trajectories), with the inter-robot check against @p peers; random choices from @p seed.
  const ExplorerCycle& replan(const occupancy::OccupancyGrid& grid, const std::vector<PeerTrajectory>& peers,
                              std::uint64_t seed);
  /// Moves the clock by @p dt seconds (>= 0) along the committed motion; returns the new state.
  const FlatState& advance(double dt);

  [[nodiscard]] const FlatState& state() const { return state_; }
  [[nodiscard]] double time() const { return time_; }
  /// The committed motion from now on as team-clock timed positions (the rest of the primitive, then its
  /// stopping primitive): what the robot shares with its peers.
  [[nodiscard]] std::vector<TimedPosition> shared_trajectory() const;
  [[nodiscard]] const MotionPrimitive& committed_primitive() const { return primitive_; }
  [[nodiscard]] const MotionPrimitive& committed_stopping() const { return stopping_; }
  [[nodiscard]] const ExplorerCycle& last_cycle() const { return cycle_; }
  [[nodiscard]] const ExplorerStats& stats() const { return stats_; }
  [[nodiscard]] const ExplorerOptions& options() const { return options_; }
  [[nodiscard]] const RobotRank& rank() const { return options_.rank; }

 private:
  /// The committed motion's state at team time @p t (hover after its end).
  [[nodiscard]] FlatState committed_state(double t) const;
  /// The committed primitive and its stopping primitive are collision-free on @p grid.
  [[nodiscard]] bool committed_free(const occupancy::OccupancyGrid& grid) const;
  /// The known_vertical_motion rule for one primitive (see ExplorerOptions).
  [[nodiscard]] bool vertical_known(const occupancy::OccupancyGrid& grid,
                                    const MotionPrimitive& primitive) const;

  ExplorerOptions options_;
  MctsPlanner planner_;
  MotionPrimitive primitive_;  // starts at primitive_.start().time
  MotionPrimitive stopping_;   // from primitive_.end()
  FlatState state_;
  double time_ = 0.0;
  double next_replan_ = 0.0;
  ExplorerCycle cycle_;
  ExplorerStats stats_;
};

}  // namespace speleo::planning
