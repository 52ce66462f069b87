#pragma once
/// @file stall_detector.hpp
/// @brief Notices a reliable, transient-local reader that stopped delivering one writer's samples while that
/// writer's own status says it published more, so that the reader can be recreated.
///
/// Why: with a discovery server, Fast DDS 2.9 clients learn of each other's departure only from the server.
/// When a robot's link goes down for longer than the lease, the server drops the robot and tells the
/// mothership, which drops the robot's writer; the robot cannot hear that the mothership dropped anything
/// and keeps its old proxy of the mothership's reader, with every sample acknowledged before the outage
/// erased from it. After the link comes back the mothership matches the writer afresh and, when a periodic
/// HEARTBEAT beats its initial ACKNACK (sent only before the first heartbeat), asks for those samples again;
/// the writer's old proxy ignores requests below its low mark (ReaderProxy::requested_changes_set), so the
/// reader waits forever for samples it will never get, and delivers none of the later ones it does get.
/// What breaks the loop: a new DataReader (a new GUID), which every writer matches with a fresh proxy and
/// serves its whole transient-local history; the receiver drops what it already has by sequence number.
///
/// The detector is pure bookkeeping (no DDS): a source is stalled when all of these hold —
///  - its latest status says it published more than the receiver holds (distinct samples),
///  - that status is fresh (arrived within options.status_fresh: the source's link is up now),
///  - no sample from it arrived (duplicates count) for options.timeout since the latest of its last sample,
///    the moment it fell behind, the moment its status became fresh again after a stale spell (its link
///    came back) and the last reset().
/// A writer that is merely slow (a link budget's backlog) keeps delivering and is never stalled.
#include <chrono>
#include <cstdint>
#include <map>
#include <vector>

namespace speleo::qos {

struct StallOptions {
  std::chrono::milliseconds timeout{10'000};      ///< no sample this long while behind: stalled
  std::chrono::milliseconds status_fresh{3'000};  ///< a status older than this says nothing of the link
};

class StallDetector {
 public:
  using Clock = std::chrono::steady_clock;

  /// @throws std::invalid_argument unless timeout and status_fresh are > 0.
  explicit StallDetector(StallOptions options);

  /// The source's own count of what it published (a RobotStatus's keyframes_published), arriving now.
  void on_status(std::uint32_t source, std::uint64_t published, Clock::time_point now);
  /// Samples from the source arrived now (duplicates too); @p held = distinct samples held from it.
  void on_samples(std::uint32_t source, std::uint64_t held, Clock::time_point now);
  /// Sources stalled at @p now (see the file comment), ascending.
  [[nodiscard]] std::vector<std::uint32_t> stalled(Clock::time_point now) const;
  /// The reader was recreated at @p now: every source's wait starts again.
  void reset(Clock::time_point now);

  /// What is known of one source (for reports and tests).
  struct Source {
    std::uint64_t published = 0;  ///< from its latest status
    std::uint64_t held = 0;       ///< distinct samples held
    bool has_status = false;
    Clock::time_point status_at{};
    Clock::time_point progress_at{};  ///< last sample, fall behind, link back or reset
  };
  [[nodiscard]] const std::map<std::uint32_t, Source>& sources() const { return sources_; }

 private:
  [[nodiscard]] static bool behind(const Source& s) { return s.has_status && s.published > s.held; }

  StallOptions options_;
  std::map<std::uint32_t, Source> sources_;
};

}  // namespace speleo::qos
