#pragma once
/// @file keyframe_outbox.hpp
/// @brief A robot's durable outbox of keyframes (DIR/robots/<id>/outbox.sgo, issue 9 "kill -9 a robot and
/// restart it"): every keyframe message is appended (and fdatasync'd) here *before* it is handed to DDS, so
/// a robot killed at any moment can, once restarted, publish again every keyframe the mothership may not
/// have acknowledged, and continue the sequence numbers where it stopped (the mothership drops the
/// re-published ones it holds already by (robot_id, sequence_number), fusion_core.hpp).
///
/// Layout (little-endian). File header, 16 bytes: magic "SPLO", uint32 version = 1, uint32 robot_id,
/// uint32 reserved = 0. Then records, each: uint32 payload length L (1 .. 1 MiB), uint32 CRC-32 (zlib's) of
/// the payload, then L payload bytes: the speleo::Keyframe message as DDS serializes it (CDR with its
/// 4-byte encapsulation header), so a replayed sample is the very sample first published (same sequence
/// number, stamp and mixture).
///
/// Reading back: records are read in order; the first one that is short (torn by the kill), fails its CRC,
/// does not deserialize, or names another robot ends the read: it and everything after it are reported
/// and cut off (the file truncated and synced). Such a record was never handed to DDS (append returns
/// before publish), so cutting it loses nothing published. A header that is not an outbox's, or another
/// robot's outbox, is refused naming the file.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "speleo/idl/speleo.h"

namespace speleo::robot_agent {

/// @brief What opening an outbox found.
struct OutboxReadReport {
  std::uint64_t records = 0;        ///< good records read back
  std::uint64_t good_bytes = 0;     ///< file length kept
  std::uint64_t dropped_bytes = 0;  ///< torn / corrupt tail cut off
  std::string tail_problem;         ///< empty when the file ended cleanly
};

/// @brief An open outbox: read back at open, appended to after. Not thread-safe (one publishing thread).
class KeyframeOutbox {
 public:
  /// Opens (creating it with its header when absent) @p path for robot @p robot_id and reads every good
  /// record back (replayed()). @p sync: fdatasync after every append (off only for benchmarks).
  /// @throws std::runtime_error naming the file when it cannot be opened, read, truncated or its header is
  /// wrong (not an outbox, another version, another robot's).
  KeyframeOutbox(std::filesystem::path path, std::uint32_t robot_id, bool sync = true);
  ~KeyframeOutbox();
  KeyframeOutbox(const KeyframeOutbox&) = delete;
  KeyframeOutbox& operator=(const KeyframeOutbox&) = delete;

  /// Appends @p msg (and syncs). false with @p error set (file, step, strerror) when that fails; the file is
  /// then cut back to its length before the call.
  [[nodiscard]] bool append(const speleo::Keyframe& msg, std::string& error);

  /// The records read back at open, in file order.
  [[nodiscard]] const std::vector<speleo::Keyframe>& replayed() const { return replayed_; }
  /// Frees the records read back (after they were published again).
  void release_replayed() { replayed_ = {}; }
  /// The highest sequence number in the file (read back or appended since), if any.
  [[nodiscard]] std::optional<std::uint64_t> last_sequence() const { return last_sequence_; }
  [[nodiscard]] const OutboxReadReport& read_report() const { return report_; }
  /// Records in the file now (read back + appended).
  [[nodiscard]] std::uint64_t records() const { return records_; }
  [[nodiscard]] std::uint64_t size_bytes() const { return size_; }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  void read_back();
  void write_header();
  /// @throws std::runtime_error naming the field that is not this robot's outbox's.
  void check_header(std::uint64_t file_size) const;
  /// The record at @p offset into @p msg and its @p length (header included); "" or what is wrong with it.
  [[nodiscard]] std::string read_record(std::uint64_t offset, speleo::Keyframe& msg,
                                        std::uint64_t& length) const;

  std::filesystem::path path_;
  std::uint32_t robot_id_;
  bool sync_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
  std::uint64_t records_ = 0;
  std::optional<std::uint64_t> last_sequence_;
  std::vector<speleo::Keyframe> replayed_;
  OutboxReadReport report_;
};

/// The good records of the outbox at @p path, in order (tests, tools). Opens it as a robot would: a torn
/// tail is cut off, so call it only when no robot writes the file. @throws std::runtime_error as the
/// constructor does, and when the file does not exist.
[[nodiscard]] std::vector<speleo::Keyframe> read_outbox(const std::filesystem::path& path,
                                                        std::uint32_t robot_id,
                                                        OutboxReadReport* report = nullptr);

}  // namespace speleo::robot_agent
