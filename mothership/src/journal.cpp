/// @file journal.cpp
/// @brief Journal records, CRC-32, replay with tail truncation, fsync'd appends.

#include "speleo/mothership/journal.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "speleo/gmm/wire_size.hpp"
#include "speleo/io/atomic_file.hpp"
#include "speleo/io/crc32.hpp"
#include "speleo/io/posix_file.hpp"
#include "speleo/wire/little_endian.hpp"

namespace speleo::mothership {
namespace {

constexpr std::array<std::uint8_t, 4> kMagic = {'S', 'P', 'L', 'J'};
constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kHeaderBytes = 16;
constexpr std::size_t kRecordHeaderBytes = 8;
constexpr std::size_t kPayloadFixedBytes = 4 + 8 + 8 + 8;

using wire::load_uint;
using wire::put_u32;
using wire::put_u64;

using io::sys_error;
using io::write_all;

}  // namespace

std::vector<std::uint8_t> encode_record_payload(const JournalRecord& r) {
  return encode_record_payload(r, gmm::encode_paper(r.keyframe));
}

std::vector<std::uint8_t> encode_record_payload(const JournalRecord& r, std::span<const std::uint8_t> paper) {
  std::vector<std::uint8_t> out;
  out.reserve(kPayloadFixedBytes + paper.size());
  put_u32(out, r.robot_id);
  put_u64(out, r.sequence_number);
  put_u64(out, r.stamp_ns);
  put_u64(out, r.bytes_received);
  out.insert(out.end(), paper.begin(), paper.end());
  return out;
}

Journal::Journal(const std::filesystem::path& path, bool sync, const Replay& replay)
    : path_(path), sync_(sync) {
  std::string bytes;
  const bool exists = std::filesystem::exists(path);
  if (exists) bytes = io::read_file(path);
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(sys_error(path, "open"));
  const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
  if (bytes.size() < kHeaderBytes) {
    // New (or torn while its header was written): start afresh with a header.
    if (!bytes.empty()) {
      report_.dropped_bytes = bytes.size();
      report_.tail_problem = "journal header torn (" + std::to_string(bytes.size()) + " bytes)";
      if (::ftruncate(fd_, 0) != 0) throw std::runtime_error(sys_error(path, "truncate"));
    }
    std::vector<std::uint8_t> header(kMagic.begin(), kMagic.end());
    put_u32(header, kVersion);
    put_u64(header, 0);
    if (!write_all(fd_, header.data(), header.size()) || ::fsync(fd_) != 0)
      throw std::runtime_error(sys_error(path, "write header"));
    size_ = kHeaderBytes;
    report_.good_bytes = size_;
    return;
  }
  if (std::memcmp(data, kMagic.data(), 4) != 0 || load_uint(data + 4, 4) != kVersion) {
    ::close(fd_);
    throw std::runtime_error(path.string() + ": not a speleo mothership journal (bad magic or version)");
  }
  std::size_t at = kHeaderBytes;
  while (at < bytes.size()) {
    const std::string where = "record " + std::to_string(report_.records) + " at byte " + std::to_string(at);
    if (bytes.size() - at < kRecordHeaderBytes) {
      report_.tail_problem = where + ": torn record header";
      break;
    }
    const std::uint64_t len = load_uint(data + at, 4);
    const auto crc = static_cast<std::uint32_t>(load_uint(data + at + 4, 4));
    if (len > bytes.size() - at - kRecordHeaderBytes) {
      report_.tail_problem = where + ": torn payload (" + std::to_string(len) + " bytes announced)";
      break;
    }
    const std::span<const std::uint8_t> payload(data + at + kRecordHeaderBytes, len);
    if (io::crc32(payload) != crc) {
      report_.tail_problem = where + ": CRC mismatch";
      break;
    }
    if (len < kPayloadFixedBytes) {
      report_.tail_problem = where + ": payload too short";
      break;
    }
    gmm::DecodeResult kf = gmm::decode_paper(payload.subspan(kPayloadFixedBytes));
    if (!kf) {
      report_.tail_problem = where + ": keyframe does not decode: " + kf.error;
      break;
    }
    JournalRecord rec;
    rec.robot_id = static_cast<std::uint32_t>(load_uint(payload.data(), 4));
    rec.sequence_number = load_uint(payload.data() + 4, 8);
    rec.stamp_ns = load_uint(payload.data() + 12, 8);
    rec.bytes_received = load_uint(payload.data() + 20, 8);
    rec.keyframe = std::move(*kf.value);
    if (replay) replay(rec);
    ++report_.records;
    at += kRecordHeaderBytes + len;
  }
  size_ = at;
  report_.good_bytes = at;
  report_.dropped_bytes = bytes.size() - at;
  if (report_.dropped_bytes > 0) {
    if (::ftruncate(fd_, static_cast<off_t>(at)) != 0 || ::fsync(fd_) != 0)
      throw std::runtime_error(sys_error(path, "truncate the bad tail"));
  }
}

Journal::~Journal() {
  if (fd_ >= 0) ::close(fd_);
}

bool Journal::append(const JournalRecord& record, std::string& error) {
  std::vector<std::uint8_t> payload;
  try {
    payload = encode_record_payload(record);
  } catch (const std::exception& e) {
    error = path_.string() + ": cannot encode the record: " + e.what();
    return false;
  }
  return append_batch(std::span<const std::vector<std::uint8_t>>(&payload, 1), error);
}

bool Journal::append_batch(std::span<const std::vector<std::uint8_t>> payloads, std::string& error) {
  if (payloads.empty()) return true;
  std::size_t total = 0;
  for (const auto& p : payloads) total += kRecordHeaderBytes + p.size();
  std::vector<std::uint8_t> out;
  out.reserve(total);
  for (const auto& p : payloads) {
    put_u32(out, static_cast<std::uint32_t>(p.size()));
    put_u32(out, io::crc32(p));
    out.insert(out.end(), p.begin(), p.end());
  }
  const auto cut_back = [&](const char* step) {
    error = sys_error(path_, step);
    // Cut the partly written (or not durable) batch off, so the next append starts at a record boundary and
    // a replay never fuses a keyframe that was reported as not fused.
    if (::ftruncate(fd_, static_cast<off_t>(size_)) != 0) error += " (and truncating it back failed)";
    return false;
  };
  if (!write_all(fd_, out.data(), out.size())) return cut_back("append");
  if (sync_) {
    ++syncs_;
    if (::fdatasync(fd_) != 0) return cut_back("fdatasync");
  }
  size_ += out.size();
  return true;
}

}  // namespace speleo::mothership
