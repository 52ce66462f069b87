/// @file stall_detector.cpp
/// @brief StallDetector's bookkeeping (see stall_detector.hpp).

#include "speleo/qos/stall_detector.hpp"

#include <stdexcept>

namespace speleo::qos {

StallDetector::StallDetector(StallOptions options) : options_(options) {
  if (options_.timeout.count() <= 0) throw std::invalid_argument("stall timeout: must be > 0");
  if (options_.status_fresh.count() <= 0) throw std::invalid_argument("stall status_fresh: must be > 0");
}

void StallDetector::on_status(std::uint32_t source, std::uint64_t published, Clock::time_point now) {
  Source& s = sources_[source];
  const bool was_behind = behind(s);
  const bool was_stale = !s.has_status || now - s.status_at > options_.status_fresh;
  s.published = published;
  s.has_status = true;
  s.status_at = now;
  // The wait starts when the source falls behind, and again when its link comes back (a fresh status after
  // a stale spell): its backlog needs time to start draining.
  if (behind(s) && (!was_behind || was_stale)) s.progress_at = now;
}

void StallDetector::on_samples(std::uint32_t source, std::uint64_t held, Clock::time_point now) {
  Source& s = sources_[source];
  s.held = held;
  s.progress_at = now;
}

std::vector<std::uint32_t> StallDetector::stalled(Clock::time_point now) const {
  std::vector<std::uint32_t> out;
  for (const auto& [id, s] : sources_) {
    if (!behind(s)) continue;
    if (now - s.status_at > options_.status_fresh) continue;
    if (now - s.progress_at >= options_.timeout) out.push_back(id);
  }
  return out;
}

void StallDetector::reset(Clock::time_point now) {
  for (auto& [id, s] : sources_) s.progress_at = now;
}

}  // namespace speleo::qos
