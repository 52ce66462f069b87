#pragma once
/// @file inter_robot.hpp
/// @brief Priority-based inter-robot collision checks with a cylindrical robot model (§2.2 of the paper,
/// after Cai et al. 2007), with the paper's three optimisations.
///
/// Model. A robot is a vertical cylinder of radius `robot_radius` and height `robot_height` centred on
/// its position. Two robots collide at time t when their horizontal distance is below twice the radius and
/// their vertical distance below the height. A trajectory is a list of timed positions, linear in between;
/// before its first and after its last sample the robot is taken to hover where it was (so a robot that
/// parks in another's path is in its way).
///
/// Priorities. Each robot has a rank (priority, then robot id; lower first). A robot checks its candidate
/// trajectories against the shared trajectories of every higher-ranked peer (their whole plans, the
/// paper's scheme). With `avoid_lower_ranked` (the default) it also keeps clear of every lower-ranked
/// peer's shared trajectory, which is that peer's committed motion (the rest of its current primitive,
/// its stopping primitive, then hover: explorer.hpp), and of a lower-ranked peer that shares no
/// trajectory, around its latest position. Without it the higher-ranked robot never looks at a
/// lower-ranked one, and flies into it whenever the lower one has no safe plan and stays on a motion
/// checked only against the higher one's older plan (it did, in 5 of 16 harness trials).
///
/// The three optimisations:
///  1. A peer is checked only while it is within `activation_radius` of the robot (their latest
///     positions, from odometry shared at 10 Hz, far more often than the 1 Hz plans).
///  2. A trajectory is covered by at most `max_cylinders` cylinders: consecutive samples are grouped,
///     each group bounded by one cylinder over its time span whose radius and height are enlarged to hold
///     every sample of the group (and so, by convexity, the segments between them). Two trajectories
///     conflict when a pair of their cylinders overlaps both in time and in space. This is conservative:
///     every collision of the exact model is found; false alarms grow with the group's extent, bounded by
///     max speed x group duration (at most 2 m/s x 3.5 s / max_cylinders for a 2 s primitive and its stop).
///  3. The planner applies the check only at the first depth of its tree (the candidate primitive and its
///     stopping primitive: FirstDepthFilter in mcts_planner.hpp), since each depth lasts 2 s against the
///     1 s planning period.

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "speleo/planning/motion_primitive.hpp"

namespace speleo::planning {

struct InterRobotOptions {
  double robot_radius = 0.5;        ///< metres
  double robot_height = 0.6;        ///< metres
  double activation_radius = 12.0;  ///< metres between latest positions
  std::size_t max_cylinders = 8;    ///< per trajectory
  bool avoid_lower_ranked = true;   ///< also keep clear of lower-ranked peers' committed motions
  /// @throws std::invalid_argument naming the bad field.
  void validate() const;
};

struct TimedPosition {
  double time = 0.0;  ///< seconds, the team's common clock
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

/// A robot's rank: lower priority value first, ties by robot id.
struct RobotRank {
  int priority = 0;
  std::uint32_t robot_id = 0;
  friend bool operator<(const RobotRank& a, const RobotRank& b) {
    return a.priority != b.priority ? a.priority < b.priority : a.robot_id < b.robot_id;
  }
};

/// What a peer shares: its rank, its latest odometry position (nothing: unknown, always active) and its
/// planned trajectory (timed positions, ascending times).
struct PeerTrajectory {
  RobotRank rank;
  std::optional<Eigen::Vector3d> latest_position;
  std::vector<TimedPosition> trajectory;
};

/// One bounding cylinder over a time span.
struct TimedCylinder {
  double t0 = 0.0, t1 = 0.0;  ///< time span (may be infinite at the trajectory's ends)
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0.0;       ///< horizontal
  double half_height = 0.0;  ///< vertical
};

/// Cylinders covering @p trajectory with at most @p max_cylinders cylinders (the first reaches back to
/// -infinity, the last on to +infinity); empty for an empty trajectory.
[[nodiscard]] std::vector<TimedCylinder> cover_with_cylinders(const std::vector<TimedPosition>& trajectory,
                                                              const InterRobotOptions& options);
/// Whether two cylinders overlap in time and in space (touching counts as free).
[[nodiscard]] bool cylinders_overlap(const TimedCylinder& a, const TimedCylinder& b);
/// The timed samples of a primitive followed by those of its stopping primitive.
[[nodiscard]] std::vector<TimedPosition> timed_positions(const MotionPrimitive& primitive,
                                                         const MotionPrimitive& stopping);

struct InterRobotStats {
  std::size_t peers_active = 0;     ///< peers checked (within the activation radius)
  std::size_t lower_active = 0;     ///< of those, lower-ranked peers (avoid_lower_ranked)
  std::size_t peers_ignored = 0;    ///< lower-ranked (without avoid_lower_ranked), or out of range
  std::size_t candidates = 0;       ///< candidates checked
  std::size_t cylinder_checks = 0;  ///< cylinder pairs tested
  std::size_t conflicts = 0;        ///< candidates rejected
};

/// @brief One robot's checker for one planning cycle: built from its rank, position and the peers' shares.
class InterRobotChecker {
 public:
  /// @throws std::invalid_argument when the options are invalid.
  InterRobotChecker(const InterRobotOptions& options, const RobotRank& own,
                    const Eigen::Vector3d& own_position, const std::vector<PeerTrajectory>& peers);

  /// Whether the candidate (a primitive and its stopping primitive) conflicts with no active peer.
  [[nodiscard]] bool candidate_free(const MotionPrimitive& primitive, const MotionPrimitive& stopping);
  /// Whether an arbitrary trajectory conflicts with no active peer.
  [[nodiscard]] bool trajectory_free(const std::vector<TimedPosition>& trajectory);

  [[nodiscard]] const InterRobotStats& stats() const { return stats_; }
  [[nodiscard]] std::size_t active_peers() const { return peers_.size(); }

 private:
  InterRobotOptions options_;
  std::vector<std::vector<TimedCylinder>> peers_;  // cylinders of each active peer
  InterRobotStats stats_;
};

}  // namespace speleo::planning
