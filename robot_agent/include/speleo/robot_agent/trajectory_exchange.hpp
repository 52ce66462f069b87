#pragma once
/// @file trajectory_exchange.hpp
/// @brief An exploring robot's side of the inter-robot check (§2.2): it publishes its committed motion on
/// speleo/trajectories at every planning cycle, and keeps every peer's latest trajectory and latest
/// odometry position, moved into its own map frame with T_ij (as keyframes are), for the planner's
/// priority-based first-depth check (speleo/planning/inter_robot.hpp).
///
/// Wire form of a trajectory (speleo::PlannedTrajectory): `stamp_ns` is the unix time of the first
/// waypoint, each waypoint's `time_from_start_s` the wall seconds after it, `pose` the body pose in the
/// publisher's map frame. Times convert to the team clock with TeamClock (team_clock.hpp).
///
/// A sample is rejected (and counted) when it comes from a robot not in the mission, is empty, has a
/// non-finite pose or time, or times that go backwards. Received odometry also gives the closest approach:
/// the distance between the peer's reported position and this robot's own position at the same instant.

#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include "speleo/geometry/pose.hpp"
#include "speleo/idl/speleo.h"
#include "speleo/idl/speleoPubSubTypes.h"
#include "speleo/planning/inter_robot.hpp"
#include "speleo/qos/participant.hpp"
#include "speleo/qos/topic_endpoints.hpp"
#include "speleo/robot_agent/motion_timeline.hpp"
#include "speleo/robot_agent/team_clock.hpp"

namespace speleo::robot_agent {

/// One peer as the exchange knows it.
struct ExchangePeer {
  planning::RobotRank rank;
  geometry::Pose to_own_frame;  ///< T_ij
};

/// Counters (a snapshot).
struct TrajectoryExchangeStats {
  std::uint64_t published = 0;
  std::uint64_t write_failures = 0;
  std::uint64_t received = 0;  ///< valid trajectories from peers
  std::uint64_t rejected = 0;  ///< invalid or from unknown robots
  std::uint64_t odometry_received = 0;
  std::map<std::uint32_t, std::uint64_t> received_by_peer;
  /// Team seconds from each valid peer trajectory's first sample (its plan's publication) to its arrival.
  std::vector<double> latency_s;
  /// Smallest distance between a peer's odometry position and this robot's position at its stamp.
  double min_peer_distance_m = std::numeric_limits<double>::infinity();
};

class TrajectoryExchange {
 public:
  /// @p motion: this robot's own motion (for the closest approach), in its map frame.
  /// @throws std::runtime_error when DDS refuses an entity.
  TrajectoryExchange(qos::Participant& participant, std::uint32_t own_id,
                     std::map<std::uint32_t, ExchangePeer> peers,
                     std::shared_ptr<const MotionTimeline> motion, TeamClock clock);
  ~TrajectoryExchange();
  TrajectoryExchange(const TrajectoryExchange&) = delete;
  TrajectoryExchange& operator=(const TrajectoryExchange&) = delete;

  /// Publishes @p states (team-clock times ascending, own map frame) as this robot's trajectory.
  [[nodiscard]] bool publish(const std::vector<planning::FlatState>& states);
  /// Every peer with a trajectory or an odometry position, for the inter-robot check.
  [[nodiscard]] std::vector<planning::PeerTrajectory> peers() const;
  /// For every peer whose trajectory has arrived, the team seconds from its first sample (when the peer
  /// published that plan) to @p now: how old the newest plan this robot knows of that peer is.
  [[nodiscard]] std::vector<double> plan_ages(double now) const;
  [[nodiscard]] TrajectoryExchangeStats stats() const;

 private:
  struct Track {
    std::optional<Eigen::Vector3d> position;
    std::vector<planning::TimedPosition> trajectory;
  };
  void on_trajectory(const speleo::PlannedTrajectory& msg);
  void on_odometry(const speleo::Odometry& msg);

  std::uint32_t own_id_;
  std::map<std::uint32_t, ExchangePeer> peers_;
  std::shared_ptr<const MotionTimeline> motion_;
  TeamClock clock_;
  // publish() is serialised by publish_mutex_ (sequence_ is under it) and never holds mutex_ across the DDS
  // write: the write delivers to this participant's own reader of the topic, which needs the reader's
  // internal lock, while a DDS thread delivering a peer's trajectory holds that lock and waits for mutex_ in
  // on_trajectory (a lock-order inversion that froze a robot's planner and main loop, 2 runs in 20).
  std::mutex publish_mutex_;
  std::uint64_t sequence_ = 0;
  mutable std::mutex mutex_;  // tracks_, stats_
  std::map<std::uint32_t, Track> tracks_;
  TrajectoryExchangeStats stats_;
  std::unique_ptr<qos::TopicWriter<speleo::PlannedTrajectory, speleo::PlannedTrajectoryPubSubType>> writer_;
  std::unique_ptr<qos::TopicReader<speleo::PlannedTrajectory, speleo::PlannedTrajectoryPubSubType>> reader_;
  std::unique_ptr<qos::TopicReader<speleo::Odometry, speleo::OdometryPubSubType>> odometry_;
};

}  // namespace speleo::robot_agent
