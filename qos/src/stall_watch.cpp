/// @file stall_watch.cpp
/// @brief StallWatch: a StallDetector behind a mutex, with back-off.

#include "speleo/qos/stall_watch.hpp"

#include <algorithm>
#include <sstream>
#include <utility>
#include <vector>

namespace speleo::qos {

namespace {
constexpr int kMaxBackoffDoublings = 2;  // at most 4 x the timeout between recreations
}  // namespace

StallWatch::StallWatch(qos::StallOptions options, std::string noun)
    : noun_(std::move(noun)), timeout_(options.timeout), detector_(options) {}

bool StallWatch::any_behind() const {
  for (const auto& [id, s] : detector_.sources()) {
    if (s.has_status && s.published > s.held) return true;
  }
  return false;
}

void StallWatch::on_status(std::uint32_t peer, std::uint64_t published, Clock::time_point now) {
  const std::lock_guard lock(mutex_);
  detector_.on_status(peer, published, now);
}

void StallWatch::on_samples(std::uint32_t peer, std::uint64_t held, Clock::time_point now) {
  const std::lock_guard lock(mutex_);
  detector_.on_samples(peer, held, now);
}

std::optional<std::string> StallWatch::take_stalled(Clock::time_point now) {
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
    why << (id == stalled.front() ? "" : ", ") << noun_ << " " << id << " (reports " << s.published
        << " published, " << s.held << " held)";
  }
  detector_.reset(now);
  ++in_a_row_;
  quiet_until_ = now + timeout_ * (1 << std::min(in_a_row_, kMaxBackoffDoublings));
  return why.str();
}

}  // namespace speleo::qos
