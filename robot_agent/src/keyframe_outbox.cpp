/// @file keyframe_outbox.cpp
/// @brief The outbox file: header check, read back with tail truncation, fdatasync'd appends, claims.

#include "speleo/robot_agent/keyframe_outbox.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "speleo/idl/speleoPubSubTypes.h"
#include "speleo/io/crc32.hpp"
#include "speleo/io/posix_file.hpp"
#include "speleo/wire/little_endian.hpp"

namespace speleo::robot_agent {
namespace {

constexpr std::array<std::uint8_t, 4> kMagic = {'S', 'P', 'L', 'O'};
constexpr std::uint32_t kVersion = 2;
constexpr std::size_t kSlotOffset = 16;  // two claim slots follow the 16 bytes of magic, version, robot id
constexpr std::size_t kSlotBytes = 16;
constexpr std::size_t kHeaderBytes = kSlotOffset + 2 * kSlotBytes;
constexpr std::size_t kRecordHeaderBytes = 8;
constexpr std::uint32_t kMaxPayloadBytes = 1u << 20;  // a keyframe is < 64 KB (speleo.idl bounds)

using wire::load_u32;
using wire::load_uint;
using wire::store_u32;

using io::sys_error;
using io::write_all;

/// Reads up to @p n bytes at @p offset; the count read (short at the end of the file), or -1.
[[nodiscard]] ssize_t read_at(int fd, std::uint8_t* data, std::size_t n, std::uint64_t offset) {
  std::size_t done = 0;
  while (done < n) {
    const ssize_t r = ::pread(fd, data + done, n - done, static_cast<off_t>(offset + done));
    if (r < 0) {
      if (errno == EINTR) continue;
      return -1;
    }
    if (r == 0) break;
    done += static_cast<std::size_t>(r);
  }
  return static_cast<ssize_t>(done);
}

/// A claim slot: uint64 sequence number, uint32 CRC-32 of those 8 bytes, uint32 1 (a claim is there).
[[nodiscard]] std::array<std::uint8_t, kSlotBytes> encode_slot(std::uint64_t sequence) {
  std::array<std::uint8_t, kSlotBytes> slot{};
  store_u32(slot.data(), static_cast<std::uint32_t>(sequence));
  store_u32(slot.data() + 4, static_cast<std::uint32_t>(sequence >> 32));
  store_u32(slot.data() + 8, io::crc32({slot.data(), 8}));
  store_u32(slot.data() + 12, 1);
  return slot;
}

/// The claim in @p slot, or none when it was never written or its write was torn (CRC mismatch).
[[nodiscard]] std::optional<std::uint64_t> decode_slot(const std::array<std::uint8_t, kSlotBytes>& slot) {
  if (load_u32(slot.data() + 12) != 1 || io::crc32({slot.data(), 8}) != load_u32(slot.data() + 8))
    return std::nullopt;
  return load_uint(slot.data(), 8);
}

[[nodiscard]] std::vector<std::uint8_t> serialize(const speleo::Keyframe& msg) {
  speleo::KeyframePubSubType type;
  auto* data = const_cast<speleo::Keyframe*>(&msg);  // serialize() does not modify the sample
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(data)());
  if (!type.serialize(data, &payload))
    throw std::runtime_error("keyframe outbox: cannot serialize a keyframe");
  return {payload.data, payload.data + payload.length};
}

[[nodiscard]] bool deserialize(const std::vector<std::uint8_t>& bytes, speleo::Keyframe& msg) {
  speleo::KeyframePubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<std::uint32_t>(bytes.size());
  try {
    return type.deserialize(&payload, &msg);
  } catch (...) {  // Fast CDR throws on malformed input
    return false;
  }
}

}  // namespace

KeyframeOutbox::KeyframeOutbox(std::filesystem::path path, std::uint32_t robot_id, bool sync)
    : path_(std::move(path)), robot_id_(robot_id), sync_(sync) {
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(sys_error(path_, "open"));
  try {
    read_back();
  } catch (...) {
    ::close(fd_);
    throw;
  }
}

KeyframeOutbox::~KeyframeOutbox() {
  if (fd_ >= 0) ::close(fd_);
}

void KeyframeOutbox::write_header() {
  std::array<std::uint8_t, kHeaderBytes> header{};
  std::copy(kMagic.begin(), kMagic.end(), header.begin());
  store_u32(header.data() + 4, kVersion);
  store_u32(header.data() + 8, robot_id_);
  if (!write_all(fd_, header.data(), header.size()))
    throw std::runtime_error(sys_error(path_, "write header"));
  if (sync_ && ::fdatasync(fd_) != 0) throw std::runtime_error(sys_error(path_, "fdatasync"));
  size_ = kHeaderBytes;
  report_.good_bytes = size_;
}

void KeyframeOutbox::note_used(std::uint64_t sequence) {
  last_sequence_ = last_sequence_ ? std::max(*last_sequence_, sequence) : sequence;
}

void KeyframeOutbox::read_claims() {
  for (int i = 0; i < 2; ++i) {
    std::array<std::uint8_t, kSlotBytes> slot{};
    const std::uint64_t at = kSlotOffset + static_cast<std::uint64_t>(i) * kSlotBytes;
    if (read_at(fd_, slot.data(), slot.size(), at) != static_cast<ssize_t>(kSlotBytes))
      throw std::runtime_error(sys_error(path_, "read claim slot"));
    const std::optional<std::uint64_t> claim = decode_slot(slot);
    if (claim && (!last_claim_ || *claim > *last_claim_)) {
      last_claim_ = claim;
      next_slot_ = 1 - i;  // keep the highest claim: overwrite the other slot next
    }
  }
  if (last_claim_) note_used(*last_claim_);
}

void KeyframeOutbox::check_header(std::uint64_t file_size) const {
  std::array<std::uint8_t, kSlotOffset> header{};
  if (file_size < kSlotOffset ||
      read_at(fd_, header.data(), header.size(), 0) != static_cast<ssize_t>(kSlotOffset) ||
      !std::equal(kMagic.begin(), kMagic.end(), header.begin()))
    throw std::runtime_error(path_.string() + ": header: not a keyframe outbox (magic SPLO)");
  if (load_u32(header.data() + 4) != kVersion)
    throw std::runtime_error(
        path_.string() + ": header.version: " + std::to_string(load_u32(header.data() + 4)) + ", expected " +
        std::to_string(kVersion) + " (an older robot's outbox: start the mission in a new folder)");
  if (load_u32(header.data() + 8) != robot_id_)
    throw std::runtime_error(path_.string() +
                             ": header.robot_id: " + std::to_string(load_u32(header.data() + 8)) +
                             ", this robot is " + std::to_string(robot_id_));
  if (file_size < kHeaderBytes)
    throw std::runtime_error(path_.string() + ": header: " + std::to_string(file_size) + " bytes, expected " +
                             std::to_string(kHeaderBytes));
}

std::string KeyframeOutbox::read_record(std::uint64_t offset, speleo::Keyframe& msg,
                                        std::uint64_t& length) const {
  std::array<std::uint8_t, kRecordHeaderBytes> rh{};
  if (read_at(fd_, rh.data(), rh.size(), offset) != static_cast<ssize_t>(kRecordHeaderBytes))
    return "torn record header";
  const std::uint32_t n = load_u32(rh.data());
  if (n == 0 || n > kMaxPayloadBytes) return "record length " + std::to_string(n) + " out of range";
  std::vector<std::uint8_t> payload(n);
  if (read_at(fd_, payload.data(), n, offset + kRecordHeaderBytes) != static_cast<ssize_t>(n))
    return "torn record";
  if (io::crc32({payload.data(), static_cast<std::size_t>(n)}) != load_u32(rh.data() + 4))
    return "CRC mismatch";
  if (!deserialize(payload, msg)) return "record does not deserialize";
  if (msg.robot_id() != robot_id_) return "record of robot " + std::to_string(msg.robot_id());
  length = kRecordHeaderBytes + n;
  return "";
}

void KeyframeOutbox::read_back() {
  struct stat st {};
  if (::fstat(fd_, &st) != 0) throw std::runtime_error(sys_error(path_, "fstat"));
  const auto file_size = static_cast<std::uint64_t>(st.st_size);
  if (file_size == 0) return write_header();  // new
  check_header(file_size);
  read_claims();
  std::uint64_t offset = kHeaderBytes;
  while (offset < file_size) {
    speleo::Keyframe msg;
    std::uint64_t length = 0;
    report_.tail_problem = read_record(offset, msg, length);
    if (!report_.tail_problem.empty()) break;
    note_used(msg.sequence_number());
    replayed_.push_back(std::move(msg));
    offset += length;
  }
  report_.records = replayed_.size();
  records_ = replayed_.size();
  report_.good_bytes = offset;
  report_.dropped_bytes = file_size - offset;
  size_ = offset;
  if (report_.dropped_bytes > 0) {  // the torn tail was never handed to DDS: cut it, durably
    if (::ftruncate(fd_, static_cast<off_t>(offset)) != 0)
      throw std::runtime_error(sys_error(path_, "ftruncate"));
    if (::fsync(fd_) != 0) throw std::runtime_error(sys_error(path_, "fsync"));
  }
}

bool KeyframeOutbox::append(const speleo::Keyframe& msg, std::string& error) {
  std::vector<std::uint8_t> record(kRecordHeaderBytes);
  const std::vector<std::uint8_t> payload = serialize(msg);
  store_u32(record.data(), static_cast<std::uint32_t>(payload.size()));
  store_u32(record.data() + 4, io::crc32(payload));
  record.insert(record.end(), payload.begin(), payload.end());
  const auto cut_back = [&](const std::string& step) {
    error = sys_error(path_, step);
    if (::ftruncate(fd_, static_cast<off_t>(size_)) != 0) error += "; and ftruncate failed";
    return false;
  };
  if (::lseek(fd_, static_cast<off_t>(size_), SEEK_SET) < 0) return cut_back("lseek");
  if (!write_all(fd_, record.data(), record.size())) return cut_back("write");
  if (sync_ && ::fdatasync(fd_) != 0) return cut_back("fdatasync");
  size_ += record.size();
  ++records_;
  note_used(msg.sequence_number());
  return true;
}

bool KeyframeOutbox::claim(std::uint64_t sequence, std::string& error) {
  const std::array<std::uint8_t, kSlotBytes> slot = encode_slot(sequence);
  const auto offset = static_cast<off_t>(kSlotOffset + static_cast<std::size_t>(next_slot_) * kSlotBytes);
  std::size_t done = 0;
  while (done < slot.size()) {  // pwrite: the records' file offset is left alone
    const ssize_t w =
        ::pwrite(fd_, slot.data() + done, slot.size() - done, offset + static_cast<off_t>(done));
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      error = sys_error(path_, "write claim");
      return false;
    }
    done += static_cast<std::size_t>(w);
  }
  if (sync_ && ::fdatasync(fd_) != 0) {
    error = sys_error(path_, "fdatasync claim");
    return false;
  }
  last_claim_ = last_claim_ ? std::max(*last_claim_, sequence) : sequence;
  next_slot_ = 1 - next_slot_;
  note_used(sequence);
  return true;
}

KeyframeOutbox::Durability KeyframeOutbox::make_durable(const speleo::Keyframe& msg, std::string& error) {
  error.clear();
  if (append(msg, error)) return Durability::kRecorded;
  std::string claim_error;
  if (claim(msg.sequence_number(), claim_error)) return Durability::kClaimed;
  error += "; and " + claim_error;
  return Durability::kNone;
}

std::vector<speleo::Keyframe> read_outbox(const std::filesystem::path& path, std::uint32_t robot_id,
                                          OutboxReadReport* report) {
  if (!std::filesystem::exists(path)) throw std::runtime_error(path.string() + ": no such outbox");
  KeyframeOutbox outbox(path, robot_id, false);
  if (report != nullptr) *report = outbox.read_report();
  return outbox.replayed();
}

}  // namespace speleo::robot_agent
