#pragma once
/// @file fusion_core.hpp
/// @brief The mothership without DDS: per-robot validation and accounting, the journal, the global map.
/// The service hands it every keyframe sample (already checked by idl::from_message); it decides, journals,
/// fuses. Thread-safe: one mutex around everything (fusion is fast; exports work on a snapshot).
///
/// Decisions, in this order, for a sample from robot r with sequence number s:
///  1. r is not a known robot (the config's `robots`)            -> rejected, "unknown_robot"
///  2. the message failed idl::from_message (its reason, e.g. "non_finite", "not_positive_definite",
///     "bad_weights", "too_many_components" over keyframes.max_components) -> rejected
///  3. (r, s) was fused already (transient-local re-delivery, e.g. after a restart) -> duplicate, not fused
///  4. s is below r's last fused sequence number                 -> rejected, "sequence_back"
///  5. otherwise: moved into the mission frame with r's start transform (R mu + t, R Sigma R^T), journaled
///     (fsync'd), then fused.
///
/// Group commit and the durability contract. offer_batch() decides on every sample of a batch in order (a
/// sample sees the decisions on those before it: a twin later in the same batch is a duplicate), writes the
/// accepted ones to the journal with one write and one fdatasync, and only then fuses them and counts them as
/// fused. So whatever a snapshot (an export, summary.json, a product for the relay) shows as fused is on
/// disk: a kill -9 loses nothing that was acknowledged as fused. It can lose the batch in flight (taken from
/// the DDS reader, not yet synced): those were never reported fused, and the robots' transient-local,
/// keep-all writer history (speleo_keyframe_writer: the last 4,096 keyframes per robot) re-delivers them to
/// the restarted mothership, which fuses them then. When the journal write or sync fails, the whole batch is
/// cut off the journal and counted rejected ("journal_failed"); nothing of it is fused.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "speleo/gmm/keyframe.hpp"
#include "speleo/mothership/global_map.hpp"
#include "speleo/mothership/journal.hpp"
#include "speleo/mothership/mothership_options.hpp"

namespace speleo::mothership {

/// @brief One keyframe sample as received.
struct IncomingKeyframe {
  std::uint32_t robot_id = 0;
  std::uint64_t sequence_number = 0;
  std::uint64_t stamp_ns = 0;
  std::uint64_t bytes = 0;                   ///< serialized sample size
  std::optional<gmm::KeyframeGmm> keyframe;  ///< robot map frame; empty when the message was refused
  std::string rejection;                     ///< idl rejection reason when keyframe is empty
};

enum class Outcome { kFused, kDuplicate, kRejected, kJournalFailed };

/// @brief What offer() decided; the mission-frame keyframe when fused (for the relay).
struct OfferResult {
  Outcome outcome = Outcome::kRejected;
  std::string reason;  ///< rejection reason key, or the journal error
  std::optional<gmm::KeyframeGmm> mission_keyframe;
  FuseStats fuse;
};

/// @brief Per-robot counters (summary.json).
struct RobotCounters {
  std::uint64_t received = 0;  ///< samples (fused, duplicate or rejected)
  std::uint64_t fused = 0;
  std::uint64_t rejected = 0;
  std::uint64_t duplicates = 0;
  std::uint64_t bytes_received = 0;
  std::optional<std::uint64_t> last_sequence;  ///< highest fused
  std::map<std::string, std::uint64_t> rejected_by_reason;
};

/// @brief A consistent copy for exports.
struct CoreSnapshot {
  MapData map;
  std::map<std::uint32_t, RobotCounters> robots;
  std::uint64_t journal_bytes = 0;
  ReplayReport replay;
};

class FusionCore {
 public:
  /// Opens (and replays) the journal at @p journal_path (empty: no journal, for benchmarks).
  /// @throws std::runtime_error when the journal cannot be opened.
  FusionCore(const MothershipOptions& options, const std::filesystem::path& journal_path);

  /// Decides on @p kf (see the file comment), journals and fuses it when accepted: a batch of one.
  [[nodiscard]] OfferResult offer(const IncomingKeyframe& kf);
  /// Group commit of @p batch (see the file comment): one result per sample, in order.
  [[nodiscard]] std::vector<OfferResult> offer_batch(std::span<const IncomingKeyframe> batch);

  [[nodiscard]] CoreSnapshot snapshot() const;
  [[nodiscard]] std::size_t keyframe_count() const;
  /// Distinct keyframes of @p robot_id accounted for: journalled and fused (replayed ones included), or
  /// refused for good (invalid, unknown robot, sequence going back) — so that a robot that once sent a bad
  /// keyframe does not look forever behind its own count to the stall watch.
  [[nodiscard]] std::uint64_t held_keyframes(std::uint32_t robot_id) const;
  [[nodiscard]] std::size_t component_count() const;
  [[nodiscard]] std::size_t memory_bytes() const;
  [[nodiscard]] ReplayReport replay_report() const;
  /// Journal fdatasyncs so far (one per batch with an accepted keyframe); 0 without a journal.
  [[nodiscard]] std::uint64_t journal_syncs() const;

 private:
  void fuse_locked(const JournalRecord& rec);
  /// Appends the accepted records (their paper forms already made) as one batch; false with @p error set.
  [[nodiscard]] bool commit_locked(const std::vector<std::size_t>& accepted,
                                   const std::vector<JournalRecord>& recs,
                                   const std::vector<std::vector<std::uint8_t>>& papers, std::string& error);

  MothershipOptions options_;
  mutable std::mutex mutex_;
  GlobalMap map_;
  std::unique_ptr<Journal> journal_;
  std::map<std::uint32_t, RobotCounters> robots_;
  std::map<std::uint32_t, std::set<std::uint64_t>> fused_sequences_;
  std::map<std::uint32_t, std::set<std::uint64_t>> refused_sequences_;
};

/// @p kf moved from robot @p robot's map frame into the mission frame.
[[nodiscard]] gmm::KeyframeGmm to_mission_frame(const gmm::KeyframeGmm& kf, const KnownRobot& robot);

}  // namespace speleo::mothership
