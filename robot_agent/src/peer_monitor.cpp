/// @file peer_monitor.cpp
/// @brief Per-peer liveliness and odometry deadlines from the odometry and status readers.

#include "speleo/robot_agent/peer_monitor.hpp"

#include <stdexcept>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "speleo/idl/speleoPubSubTypes.h"
#include "speleo/idl/topics.hpp"

namespace speleo::robot_agent {

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

[[nodiscard]] std::array<std::uint8_t, 16> key_of(const InstanceHandle_t& h) {
  std::array<std::uint8_t, 16> k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = h.value[static_cast<unsigned>(i)];
  return k;
}

[[nodiscard]] std::int64_t unix_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

const char* to_string(PeerChange change) {
  switch (change) {
    case PeerChange::kAlive:
      return "alive";
    case PeerChange::kLost:
      return "lost";
    case PeerChange::kLeft:
      return "left";
  }
  return "unknown";
}

PeerMonitor::PeerMonitor(qos::Participant& participant, std::uint32_t own_id,
                         const std::vector<std::uint32_t>& peer_ids, StatusHandler on_status,
                         ChangeHandler on_change)
    : own_id_(own_id),
      participant_(participant),
      on_status_(std::move(on_status)),
      on_change_(std::move(on_change)) {
  for (std::uint32_t id : peer_ids) peers_[id] = PeerLiveness{};
  auto& dp = participant_.get();
  Topic& odometry =
      participant_.topic(std::string(idl::kOdometry.topic), TypeSupport(new speleo::OdometryPubSubType()));
  Topic& status = participant_.topic(std::string(idl::kRobotStatus.topic),
                                     TypeSupport(new speleo::RobotStatusPubSubType()));
  subscriber_ = dp.create_subscriber(participant_.subscriber_qos(idl::kOdometry.topic));
  if (subscriber_ == nullptr) throw std::runtime_error("peer monitor: could not create the subscriber");
  odometry_reader_ = subscriber_->create_datareader(
      &odometry, qos::reader_qos(*subscriber_, idl::kOdometry.reader_profile), &odometry_listener_);
  status_reader_ = subscriber_->create_datareader(
      &status, qos::reader_qos(*subscriber_, idl::kRobotStatus.reader_profile), &status_listener_);
  if (odometry_reader_ == nullptr || status_reader_ == nullptr) {
    subscriber_->delete_contained_entities();
    dp.delete_subscriber(subscriber_);
    throw std::runtime_error("peer monitor: could not create the odometry or status reader");
  }
  watchdog_ = std::thread([this] { watchdog(); });
}

void PeerMonitor::watchdog() {
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    stop_cv_.wait_for(lock, std::chrono::milliseconds(50));
    const auto now = std::chrono::steady_clock::now();
    std::vector<std::uint32_t> lost;
    for (auto& [id, p] : peers_) {
      const auto it = last_odometry_.find(id);
      if (p.alive && it != last_odometry_.end() && now - it->second > lease_ && mark_lost(p))
        lost.push_back(id);
    }
    if (lost.empty()) continue;
    lock.unlock();
    for (std::uint32_t id : lost) change(id, PeerChange::kLost);
    lock.lock();
  }
}

bool PeerMonitor::mark_lost(PeerLiveness& p) {
  if (!p.alive) return false;
  p.alive = false;
  p.lost = true;
  p.left = false;
  ++p.times_lost;
  p.lost_at_unix_ms = unix_ms();
  ++peers_lost_;
  return true;
}

PeerMonitor::~PeerMonitor() {
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  stop_cv_.notify_all();
  watchdog_.join();
  subscriber_->delete_contained_entities();
  participant_.get().delete_subscriber(subscriber_);
}

std::map<std::uint32_t, PeerLiveness> PeerMonitor::peers() const {
  const std::lock_guard lock(mutex_);
  return peers_;
}

PeerLiveness PeerMonitor::peer(std::uint32_t id) const {
  const std::lock_guard lock(mutex_);
  const auto it = peers_.find(id);
  return it == peers_.end() ? PeerLiveness{} : it->second;
}

std::uint64_t PeerMonitor::peers_lost() const {
  const std::lock_guard lock(mutex_);
  return peers_lost_;
}

std::uint64_t PeerMonitor::deadline_misses() const {
  const std::lock_guard lock(mutex_);
  std::uint64_t n = 0;
  for (const auto& [id, p] : peers_) n += p.deadline_misses;
  return n;
}

std::uint64_t PeerMonitor::odometry_received() const {
  const std::lock_guard lock(mutex_);
  std::uint64_t n = 0;
  for (const auto& [id, p] : peers_) n += p.odometry_received;
  return n;
}

void PeerMonitor::change(std::uint32_t id, PeerChange what) {
  if (on_change_) on_change_(id, what);
}

void PeerMonitor::OdometryListener::on_data_available(DataReader* reader) {
  speleo::Odometry msg;
  SampleInfo info;
  std::vector<std::uint32_t> revived;
  while (reader->take_next_sample(&msg, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data || !owner_.participant_.accepts(idl::kOdometry.topic, info, msg.robot_id()))
      continue;
    const std::uint32_t id = msg.robot_id();
    const std::lock_guard lock(owner_.mutex_);
    owner_.writer_robot_[key_of(info.publication_handle)] = id;
    owner_.instance_robot_[key_of(info.instance_handle)] = id;
    if (id == owner_.own_id_) continue;
    PeerLiveness& p = owner_.peers_[id];
    owner_.last_odometry_[id] = std::chrono::steady_clock::now();
    ++p.odometry_received;
    if (!p.alive) revived.push_back(id);  // first sample, or back after a loss
    p.seen = p.alive = true;
    p.lost = p.left = false;
  }
  for (std::uint32_t id : revived) owner_.change(id, PeerChange::kAlive);
}

void PeerMonitor::OdometryListener::on_requested_deadline_missed(
    DataReader* reader, const RequestedDeadlineMissedStatus& status) {
  {
    const std::lock_guard lock(owner_.mutex_);
    const auto it = owner_.instance_robot_.find(key_of(status.last_instance_handle));
    if (it != owner_.instance_robot_.end() && it->second != owner_.own_id_) {
      PeerLiveness& p = owner_.peers_[it->second];
      ++(p.alive ? p.deadline_misses : p.deadline_misses_after_gone);
    }
  }
  CountingReaderListener::on_requested_deadline_missed(reader, status);
}

void PeerMonitor::OdometryListener::on_liveliness_changed(DataReader* reader,
                                                          const LivelinessChangedStatus& status) {
  std::optional<std::pair<std::uint32_t, PeerChange>> event;
  {
    const std::lock_guard lock(owner_.mutex_);
    const auto it = owner_.writer_robot_.find(key_of(status.last_publication_handle));
    if (it != owner_.writer_robot_.end() && it->second != owner_.own_id_) {
      PeerLiveness& p = owner_.peers_[it->second];
      if (status.not_alive_count_change > 0 && p.alive) {
        // The lease expired: the writer did not leave, it fell silent.
        owner_.mark_lost(p);
        event = {it->second, PeerChange::kLost};
      } else if (status.alive_count_change < 0 && status.not_alive_count_change == 0 && p.alive) {
        p.alive = false;  // removed while alive: a clean exit (writer deleted)
        p.left = true;
        event = {it->second, PeerChange::kLeft};
      } else if (status.alive_count_change > 0 && p.seen && !p.alive) {
        p.alive = true;
        p.lost = p.left = false;
        event = {it->second, PeerChange::kAlive};
      }
    }
  }
  CountingReaderListener::on_liveliness_changed(reader, status);
  if (event) owner_.change(event->first, event->second);
}

void PeerMonitor::OdometryListener::on_subscription_matched(DataReader* reader,
                                                            const SubscriptionMatchedStatus& info) {
  std::optional<std::uint32_t> left;
  if (info.current_count_change < 0) {
    const std::lock_guard lock(owner_.mutex_);
    const auto it = owner_.writer_robot_.find(key_of(info.last_publication_handle));
    if (it != owner_.writer_robot_.end() && it->second != owner_.own_id_) {
      PeerLiveness& p = owner_.peers_[it->second];
      if (p.alive) {
        p.alive = false;
        p.left = true;
        left = it->second;
      }
    }
  }
  CountingReaderListener::on_subscription_matched(reader, info);
  if (left) owner_.change(*left, PeerChange::kLeft);
}

void PeerMonitor::StatusListener::on_data_available(DataReader* reader) {
  speleo::RobotStatus msg;
  SampleInfo info;
  while (reader->take_next_sample(&msg, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data || msg.robot_id() == owner_.own_id_ ||
        !owner_.participant_.accepts(idl::kRobotStatus.topic, info, msg.robot_id()))
      continue;
    {
      const std::lock_guard lock(owner_.mutex_);
      owner_.peers_[msg.robot_id()].seen = true;
    }
    if (owner_.on_status_) owner_.on_status_(msg);
  }
}

}  // namespace speleo::robot_agent
