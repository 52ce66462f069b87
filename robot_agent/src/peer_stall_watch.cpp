/// @file peer_stall_watch.cpp
/// @brief PeerStallWatch: a StallDetector behind a mutex.

#include "speleo/robot_agent/peer_stall_watch.hpp"

#include <algorithm>
#include <sstream>
#include <vector>

namespace speleo::robot_agent {

namespace {
constexpr int kMaxBackoffDoublings = 2;  // at most 4 x the timeout between recreations
}  // namespace

PeerStallWatch::PeerStallWatch(qos::StallOptions options) : timeout_(options.timeout), detector_(options) {}

bool PeerStallWatch::any_behind() const {
  for (const auto& [id, s] : detector_.sources()) {
    if (s.has_status && s.published > s.held) return true;
  }
  return false;
}

void PeerStallWatch::on_status(std::uint32_t peer, std::uint64_t published, Clock::time_point now) {
  const std::lock_guard lock(mutex_);
  detector_.on_status(peer, published, now);
}

void PeerStallWatch::on_samples(std::uint32_t peer, std::uint64_t held, Clock::time_point now) {
  const std::lock_guard lock(mutex_);
  detector_.on_samples(peer, held, now);
}

std::optional<std::string> PeerStallWatch::take_stalled(Clock::time_point now) {
  const std::lock_guard lock(mutex_);
  if (!any_behind()) {  // every peer caught up: the back-off is over
    in_a_row_ = 0;
    quiet_until_ = {};
  }
  if (now < quiet_until_) return std::nullopt;
  const std::vector<std::uint32_t> stalled = detector_.stalled(now);
  if (stalled.empty()) return std::nullopt;
  std::ostringstream why;
  for (const std::uint32_t id : stalled) {
    const qos::StallDetector::Source& s = detector_.sources().at(id);
    why << (id == stalled.front() ? "" : ", ") << "peer " << id << " (reports " << s.published
        << " published, " << s.held << " held)";
  }
  detector_.reset(now);
  ++in_a_row_;
  quiet_until_ = now + timeout_ * (1 << std::min(in_a_row_, kMaxBackoffDoublings));
  return why.str();
}

}  // namespace speleo::robot_agent
