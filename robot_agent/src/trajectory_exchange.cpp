/// @file trajectory_exchange.cpp
/// @brief Trajectories out, peers' trajectories and odometry in (into this robot's map frame).

#include "speleo/robot_agent/trajectory_exchange.hpp"

#include "speleo/robot_agent/trajectory_wire.hpp"

#include <cmath>
#include <stdexcept>

namespace speleo::robot_agent {

TrajectoryExchange::TrajectoryExchange(qos::Participant& participant, std::uint32_t own_id,
                                       std::map<std::uint32_t, ExchangePeer> peers,
                                       std::shared_ptr<const MotionTimeline> motion, TeamClock clock)
    : own_id_(own_id), peers_(std::move(peers)), motion_(std::move(motion)), clock_(clock) {
  writer_ =
      std::make_unique<qos::TopicWriter<speleo::PlannedTrajectory, speleo::PlannedTrajectoryPubSubType>>(
          participant, idl::kTrajectories);
  reader_ =
      std::make_unique<qos::TopicReader<speleo::PlannedTrajectory, speleo::PlannedTrajectoryPubSubType>>(
          participant, idl::kTrajectories, [this](const speleo::PlannedTrajectory& m) { on_trajectory(m); });
  odometry_ = std::make_unique<qos::TopicReader<speleo::Odometry, speleo::OdometryPubSubType>>(
      participant, idl::kOdometry, [this](const speleo::Odometry& m) { on_odometry(m); });
}

TrajectoryExchange::~TrajectoryExchange() {
  odometry_.reset();  // readers first: no callback may reach a half-destroyed object
  reader_.reset();
  writer_.reset();
}

bool TrajectoryExchange::publish(const std::vector<planning::FlatState>& states) {
  const std::lock_guard publishing(publish_mutex_);
  const speleo::PlannedTrajectory msg = trajectory_to_wire(states, own_id_, sequence_, clock_);
  const bool ok = writer_->write(msg);  // not under mutex_ (see the header)
  if (ok) ++sequence_;
  const std::lock_guard lock(mutex_);
  ++(ok ? stats_.published : stats_.write_failures);
  return ok;
}

void TrajectoryExchange::on_trajectory(const speleo::PlannedTrajectory& msg) {
  if (msg.robot_id() == own_id_) return;
  const auto peer = peers_.find(msg.robot_id());
  std::optional<std::vector<planning::TimedPosition>> trajectory;
  if (peer != peers_.end()) trajectory = trajectory_from_wire(msg, peer->second.to_own_frame, clock_);
  const std::lock_guard lock(mutex_);
  if (!trajectory) {
    ++stats_.rejected;
    return;
  }
  ++stats_.received;
  ++stats_.received_by_peer[msg.robot_id()];
  if (!trajectory->empty()) stats_.latency_s.push_back(clock_.now() - trajectory->front().time);
  tracks_[msg.robot_id()].trajectory = std::move(*trajectory);
}

void TrajectoryExchange::on_odometry(const speleo::Odometry& msg) {
  if (msg.robot_id() == own_id_) return;
  const auto peer = peers_.find(msg.robot_id());
  if (peer == peers_.end() || !finite_wire_pose(msg.pose())) return;
  const Eigen::Vector3d p =
      peer->second.to_own_frame.apply(geometry::Pose::from_wire(msg.pose()).translation());
  const double d = (motion_->state_at(clock_.from_unix_ns(msg.stamp_ns())).position - p).norm();
  const std::lock_guard lock(mutex_);
  ++stats_.odometry_received;
  stats_.min_peer_distance_m = std::min(stats_.min_peer_distance_m, d);
  tracks_[msg.robot_id()].position = p;
}

std::vector<planning::PeerTrajectory> TrajectoryExchange::peers() const {
  const std::lock_guard lock(mutex_);
  std::vector<planning::PeerTrajectory> out;
  for (const auto& [id, track] : tracks_) {
    planning::PeerTrajectory p;
    p.rank = peers_.at(id).rank;
    p.latest_position = track.position;
    p.trajectory = track.trajectory;
    // No plan shared yet (hovering at its start): it stays where its odometry puts it.
    if (p.trajectory.empty() && track.position) p.trajectory.push_back({clock_.now(), *track.position});
    out.push_back(std::move(p));
  }
  return out;
}

std::vector<double> TrajectoryExchange::plan_ages(double now) const {
  const std::lock_guard lock(mutex_);
  std::vector<double> ages;
  for (const auto& [id, track] : tracks_)
    if (!track.trajectory.empty()) ages.push_back(now - track.trajectory.front().time);
  return ages;
}

TrajectoryExchangeStats TrajectoryExchange::stats() const {
  const std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace speleo::robot_agent
