#pragma once
/// @file stall_watch.hpp
/// @brief A watch over a keyframe reader (issue 9, a link outage), for the mothership (over every robot) and
/// for each robot (over its peers): a StallDetector fed from DDS threads — the sources' statuses
/// (keyframes_published) and the samples taken — and checked from the owner's loop, which recreates its
/// reader when a source is stalled. qos/stall_detector.hpp tells the Fast DDS 2.9 story (the asymmetric
/// re-match after an outage longer than the discovery-server lease).
///
/// Backing off: a recreated reader is served every writer's whole transient-local history again, through
/// the writer's link budget and behind whatever that writer sends its other readers first (the mothership's
/// backlog after an outage, another recreated reader's history). A new reader can then wait longer than
/// the timeout for its first sample without being stuck, and recreating it once more would only queue one
/// more history. So recreations in a row wait longer each time: the n-th after the first waits
/// timeout x 2^n (at most 4 x timeout) after the previous one; once no peer is behind, the next waits one
/// timeout again. (Seen in the outage test: without it the robot's and the mothership's watches recreated
/// their readers in turn, 2 and 6 times, while robot 1 served both backlogs over its 25 KB/s budget.)

#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>

#include "speleo/qos/stall_detector.hpp"

namespace speleo::qos {

/// @brief Thread-safe StallDetector with back-off. Every method may be called from any thread.
class StallWatch {
 public:
  using Clock = qos::StallDetector::Clock;

  /// @p noun names a source in take_stalled()'s answer ("peer", "robot").
  /// @throws std::invalid_argument unless options' durations are > 0.
  explicit StallWatch(qos::StallOptions options, std::string noun = "peer");

  /// A source's status said it published @p published keyframes.
  void on_status(std::uint32_t peer, std::uint64_t published, Clock::time_point now);
  /// A sample of @p peer was taken (a duplicate too); @p held = distinct keyframes accounted for from it.
  void on_samples(std::uint32_t peer, std::uint64_t held, Clock::time_point now);
  /// When a peer is stalled at @p now (and the back-off since the last recreation is over): the wait of
  /// every peer starts again (the caller recreates the reader) and the answer names each stalled peer
  /// ("peer 2 (reports 30 published, 12 held)"); else nullopt.
  [[nodiscard]] std::optional<std::string> take_stalled(Clock::time_point now);

 private:
  [[nodiscard]] bool any_behind() const;

  std::mutex mutex_;
  std::string noun_;
  std::chrono::milliseconds timeout_;
  qos::StallDetector detector_;
  int in_a_row_ = 0;                 ///< recreations since no peer was last behind
  Clock::time_point quiet_until_{};  ///< no recreation before this (the back-off)
};

}  // namespace speleo::qos
