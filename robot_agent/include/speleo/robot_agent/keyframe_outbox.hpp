#pragma once
/// @file keyframe_outbox.hpp
/// @brief A robot's durable outbox of keyframes (DIR/robots/<id>/outbox.sgo, issue 9 "kill -9 a robot and
/// restart it"): every keyframe message is appended (and fdatasync'd) here *before* it is handed to DDS, so
/// a robot killed at any moment can, once restarted, publish again every keyframe the mothership may not
/// have acknowledged, and continue the sequence numbers where it stopped (the mothership drops the
/// re-published ones it holds already by (robot_id, sequence_number), fusion_core.hpp).
///
/// Sequence numbers are never used twice, whatever fails. A keyframe is handed to DDS only once its number
/// is durable: its record appended and synced, or, when that fails (a full disk, an I/O error), its number
/// *claimed* in one of two fixed slots of the header, overwritten in place (no new blocks, so a full disk
/// still takes it) and synced. Reopened, the outbox numbers on after the highest of its records and claims.
/// When neither can be made durable (a read-only file system), make_durable() says so and the caller must
/// hold the keyframe back. The two slots are written in turn, each with its CRC: a write torn by a crash
/// (never acknowledged, so its keyframe was never sent) spoils one slot and leaves the other's older claim.
///
/// Layout (little-endian). File header, 48 bytes: magic "SPLO", uint32 version = 2, uint32 robot_id,
/// uint32 reserved = 0, then two claim slots of 16 bytes, each: uint64 claimed sequence number, uint32
/// CRC-32 of those 8 bytes, uint32 1 when the slot holds a claim (0 when never written). Then records, each:
/// uint32 payload length L (1 .. 1 MiB), uint32 CRC-32 (zlib's) of the payload, then L payload bytes: the
/// speleo::Keyframe message as DDS serializes it (CDR with its 4-byte encapsulation header), so a replayed
/// sample is the very sample first published (same sequence number, stamp and mixture).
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
  /// record back (replayed()) and the claims. @p sync: fdatasync after every append and claim (off only for
  /// benchmarks and tests of the read).
  /// @throws std::runtime_error naming the file when it cannot be opened, read, truncated or its header is
  /// wrong (not an outbox, another version, another robot's).
  KeyframeOutbox(std::filesystem::path path, std::uint32_t robot_id, bool sync = true);
  ~KeyframeOutbox();
  KeyframeOutbox(const KeyframeOutbox&) = delete;
  KeyframeOutbox& operator=(const KeyframeOutbox&) = delete;

  /// Appends @p msg (and syncs). false with @p error set (file, step, strerror) when that fails; the file is
  /// then cut back to its length before the call.
  [[nodiscard]] bool append(const speleo::Keyframe& msg, std::string& error);
  /// Claims @p sequence durably without a record (the older header slot overwritten in place and synced):
  /// reopened, the outbox numbers on after it. false with @p error set when the slot could not be written.
  [[nodiscard]] bool claim(std::uint64_t sequence, std::string& error);

  /// What make_durable() achieved for a keyframe's sequence number.
  enum class Durability {
    kRecorded,  ///< the record was appended: it is replayed after a restart
    kClaimed,   ///< the append failed, the number was claimed: never reused, but not replayed
    kNone,      ///< neither: the number may be used again after a restart; do not hand the keyframe out
  };
  /// append(), and claim() when that fails. @p error: what failed (empty when recorded).
  [[nodiscard]] Durability make_durable(const speleo::Keyframe& msg, std::string& error);

  /// The records read back at open, in file order.
  [[nodiscard]] const std::vector<speleo::Keyframe>& replayed() const { return replayed_; }
  /// Frees the records read back (after they were published again).
  void release_replayed() { replayed_ = {}; }
  /// The highest sequence number the file holds, in a record or a claim (read back or written since), if
  /// any: the next keyframe must be numbered after it.
  [[nodiscard]] std::optional<std::uint64_t> last_sequence() const { return last_sequence_; }
  /// The highest claim in the header (read back or claimed since), if any.
  [[nodiscard]] std::optional<std::uint64_t> last_claim() const { return last_claim_; }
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
  void read_claims();  ///< the valid slots into last_claim_ / next_slot_
  void note_used(std::uint64_t sequence);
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
  std::optional<std::uint64_t> last_claim_;
  int next_slot_ = 0;  // the slot the next claim overwrites (the one not holding the highest claim)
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
