#pragma once
/// @file journal.hpp
/// @brief The append-only journal of accepted keyframes (DIR/mothership/journal.sgj), replayed on start so
/// that a restarted mothership (kill -9 included) rebuilds the very same map.
///
/// Layout (little-endian). File header, 16 bytes: magic "SPLJ", uint32 version = 1, uint64 reserved = 0.
/// Then records, each: uint32 payload length L, uint32 CRC-32 (IEEE 802.3, zlib's) of the payload, then
/// L payload bytes: uint32 robot_id, uint64 sequence_number, uint64 stamp_ns, uint64 bytes_received, then
/// the keyframe *in the mission frame* in the paper's form (speleo::gmm::encode_paper, 40 K + 28 bytes).
/// Group commit: the records of one batch (every keyframe the service took from its reader at once) are
/// written with one write() and, unless disabled, made durable with one fdatasync before any of them is
/// fused; a failed write or sync cuts the file back to the batch's start, so a record is replayed only when
/// its whole batch reached the disk.
///
/// Replay reads records in order; the first record that is short (torn by a crash), whose CRC does not match,
/// or whose keyframe does not decode ends the replay: it and everything after it are reported and the file is
/// truncated to the last good record (then fsync'd), so nothing corrupt is ever fused.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "speleo/gmm/keyframe.hpp"

namespace speleo::mothership {

/// @brief One journal record.
struct JournalRecord {
  std::uint32_t robot_id = 0;
  std::uint64_t sequence_number = 0;
  std::uint64_t stamp_ns = 0;
  std::uint64_t bytes_received = 0;
  gmm::KeyframeGmm keyframe;  ///< mission frame
};

/// Payload bytes of @p record (see the layout). @throws std::invalid_argument when the keyframe cannot be
/// encoded.
[[nodiscard]] std::vector<std::uint8_t> encode_record_payload(const JournalRecord& record);
/// Payload bytes of a record with @p record's robot, sequence, stamp and bytes and the keyframe already in
/// the paper form @p paper (record.keyframe is not read): saves encoding a keyframe twice.
[[nodiscard]] std::vector<std::uint8_t> encode_record_payload(const JournalRecord& record,
                                                              std::span<const std::uint8_t> paper);

/// @brief What replay found.
struct ReplayReport {
  std::uint64_t records = 0;        ///< good records replayed
  std::uint64_t good_bytes = 0;     ///< file length kept
  std::uint64_t dropped_bytes = 0;  ///< torn / corrupt tail removed
  std::string tail_problem;         ///< empty when the file ended cleanly
};

/// @brief An open journal file: replayed at open, appended to after.
class Journal {
 public:
  using Replay = std::function<void(const JournalRecord&)>;

  /// Opens (creating it with its header when absent) @p path, calls @p replay for every good record in
  /// order, truncates a bad tail. @throws std::runtime_error naming the file when it cannot be opened, its
  /// header is not a journal's, or truncation fails.
  Journal(const std::filesystem::path& path, bool sync, const Replay& replay);
  ~Journal();
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;

  /// Appends one record (and syncs). false with @p error set when writing fails (nothing to fuse then).
  [[nodiscard]] bool append(const JournalRecord& record, std::string& error);
  /// Group commit: appends one record per payload (encode_record_payload) with one write() and one
  /// fdatasync (unless sync is off). false with @p error set (the file, the step, strerror) when the write or
  /// the sync fails; the file is then cut back to its length before the call, so none of them is replayed.
  [[nodiscard]] bool append_batch(std::span<const std::vector<std::uint8_t>> payloads, std::string& error);
  /// fdatasync calls made by appends (one per batch).
  [[nodiscard]] std::uint64_t syncs() const { return syncs_; }

  [[nodiscard]] const ReplayReport& replay_report() const { return report_; }
  [[nodiscard]] std::uint64_t size_bytes() const { return size_; }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  bool sync_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
  std::uint64_t syncs_ = 0;
  ReplayReport report_;
};

}  // namespace speleo::mothership
