/// @file rtps_datagram.cpp
/// @brief parse_writer_datagram: one writer's DATA, DATA_FRAG and HEARTBEAT submessages of a datagram.

#include "speleo/qos/rtps_datagram.hpp"

#include <algorithm>

namespace speleo::qos {
namespace {

constexpr std::uint32_t kRtpsHeader = 20;
constexpr std::uint8_t kPad = 0x01, kHeartbeat = 0x07, kGap = 0x08, kInfoTs = 0x09, kInfoDst = 0x0e;
constexpr std::uint8_t kHeartbeatFrag = 0x13, kData = 0x15, kDataFrag = 0x16;
/// 0x80-0xff: vendor-specific, ignored by other vendors' readers (Fast DDS appends its 56-byte statistics
/// submessage, 0x80, to every message when built with statistics, as Debian's is).
constexpr std::uint8_t kVendorSpecific = 0x80;

[[nodiscard]] std::uint32_t read_u32(const std::uint8_t* p, bool little) {
  return little ? static_cast<std::uint32_t>(p[0] | (p[1] << 8) | (p[2] << 16) | (std::uint32_t{p[3]} << 24))
                : static_cast<std::uint32_t>((std::uint32_t{p[0]} << 24) | (p[1] << 16) | (p[2] << 8) | p[3]);
}

[[nodiscard]] std::uint16_t read_u16(const std::uint8_t* p, bool little) {
  return little ? static_cast<std::uint16_t>(p[0] | (p[1] << 8))
                : static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}

/// RTPS SequenceNumber_t: high (int32) then low (uint32).
[[nodiscard]] std::int64_t read_sequence(const std::uint8_t* p, bool little) {
  const auto high = static_cast<std::int32_t>(read_u32(p, little));
  return static_cast<std::int64_t>(high) * (std::int64_t{1} << 32) + read_u32(p + 4, little);
}

template <std::size_t N>
[[nodiscard]] std::array<std::uint8_t, N> bytes_at(const std::uint8_t* p) {
  std::array<std::uint8_t, N> a{};
  std::copy(p, p + N, a.begin());
  return a;
}

}  // namespace

WriterDatagram parse_writer_datagram(const std::uint8_t* data, std::uint32_t size,
                                     const EntityIdBytes& writer) {
  WriterDatagram out;
  if (size < kRtpsHeader || data[0] != 'R' || data[1] != 'T' || data[2] != 'P' || data[3] != 'S') {
    out.malformed = true;
    return out;
  }
  const auto is_writer = [&](const std::uint8_t* id) { return std::equal(writer.begin(), writer.end(), id); };
  GuidPrefixBytes destination{};
  const std::uint8_t* p = data + kRtpsHeader;
  const std::uint8_t* end = data + size;
  while (p + 4 <= end) {
    const std::uint8_t id = p[0];
    const bool little = (p[1] & 0x01) != 0;
    std::uint32_t len = read_u16(p + 2, little);
    const std::uint8_t* body = p + 4;
    if (len == 0 && id != kPad && id != kInfoTs) len = static_cast<std::uint32_t>(end - body);
    if (len > static_cast<std::uint32_t>(end - body)) {
      out.malformed = true;
      return out;
    }
    const bool is_data = id == kData || id == kDataFrag;
    const bool is_heartbeat = id == kHeartbeat || id == kHeartbeatFrag;
    if (id == kInfoDst) {
      if (len < 12) {
        out.malformed = true;
        return out;
      }
      destination = bytes_at<12>(body);
    } else if (is_data) {
      if (len < (id == kData ? 20u : 26u)) {  // up to the sequence number; DATA_FRAG: its fragment count
        out.malformed = true;
        return out;
      }
      // A DATA_FRAG of several fragments is not a unit the shaper's queue keys on: counted as other.
      if (id == kDataFrag && read_u16(body + 24, little) != 1) out.other = true;
      if (is_writer(body + 8)) {
        out.carries_writer = true;
        out.samples.push_back({destination, bytes_at<4>(body + 4), read_sequence(body + 12, little),
                               id == kDataFrag ? read_u32(body + 20, little) : 0});
      } else {
        out.other = true;
      }
    } else if (is_heartbeat || id == kGap) {
      if (len < 8) {
        out.malformed = true;
        return out;
      }
      const bool ours = is_writer(body + 4);
      out.carries_writer = out.carries_writer || ours;
      if (ours && is_heartbeat) {
        out.heartbeats.push_back(
            {destination, bytes_at<4>(body), id, static_cast<std::uint8_t>(p[1] & 0xfe)});
      } else {
        out.other = true;
      }
    } else if (id != kPad && id != kInfoTs && id < kVendorSpecific) {
      out.other = true;
    }
    p = body + len;
  }
  return out;
}

}  // namespace speleo::qos
