#pragma once
/// @file rtps_bytes.hpp
/// @brief RTPS datagrams built byte by byte from the RTPS 2.3 layouts, for the qos tests of what the link
/// shaper reads (header 20 B; submessage id, flags with the endianness bit, octetsToNextHeader; DATA /
/// DATA_FRAG carry the writer id after extraFlags, octetsToInlineQos and the reader id, then the sequence
/// number; HEARTBEAT / GAP / ACKNACK the reader id, then the writer id).

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace speleo::qos::test {

using Bytes = std::vector<std::uint8_t>;
using EntityId = std::array<std::uint8_t, 4>;

inline const EntityId kWriter = {0x00, 0x00, 0x01, 0x02};  // a user writer with key
inline const EntityId kOther = {0x00, 0x00, 0x02, 0x02};
inline const EntityId kReader = {0x00, 0x00, 0x01, 0x07};

inline constexpr std::uint8_t kAckNack = 0x06, kHeartbeat = 0x07, kGap = 0x08, kInfoTs = 0x09;
inline constexpr std::uint8_t kData = 0x15, kDataFrag = 0x16;

[[nodiscard]] inline Bytes header() {
  Bytes b = {'R', 'T', 'P', 'S', 2, 3, 0x01, 0x0f};
  for (int i = 0; i < 12; ++i) b.push_back(static_cast<std::uint8_t>(0xa0 + i));  // GUID prefix
  return b;
}

inline void put(Bytes& b, const EntityId& e) {
  for (const std::uint8_t x : e) b.push_back(x);  // (insert() draws a false GCC 12 -Warray-bounds)
}
inline void zeros(Bytes& b, std::size_t n) {
  b.insert(b.end(), n, 0);
}

/// A submessage: id, flags (bit 0 = little endian), length in that endianness, then @p body.
inline void submessage(Bytes& b, std::uint8_t id, const Bytes& body, bool little = true,
                       std::optional<std::uint16_t> length = std::nullopt) {
  const std::uint16_t n = length.value_or(static_cast<std::uint16_t>(body.size()));
  b.push_back(id);
  b.push_back(little ? 0x01 : 0x00);
  if (little) {
    b.push_back(static_cast<std::uint8_t>(n & 0xff));
    b.push_back(static_cast<std::uint8_t>(n >> 8));
  } else {
    b.push_back(static_cast<std::uint8_t>(n >> 8));
    b.push_back(static_cast<std::uint8_t>(n & 0xff));
  }
  b.insert(b.end(), body.begin(), body.end());
}

/// A 32-bit value in the given endianness.
inline void put_u32(Bytes& b, std::uint32_t v, bool little = true) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (little ? 8 * i : 24 - 8 * i)));
}

/// A 16-bit value in the given endianness.
inline void put_u16(Bytes& b, std::uint16_t v, bool little = true) {
  b.push_back(static_cast<std::uint8_t>(little ? v : v >> 8));
  b.push_back(static_cast<std::uint8_t>(little ? v >> 8 : v));
}

/// DATA body: extraFlags, octetsToInlineQos = 16, reader id, writer id, sequence number (@p high, @p sn),
/// @p payload bytes.
[[nodiscard]] inline Bytes data_body(const EntityId& writer, std::size_t payload, std::uint32_t sn = 0,
                                     bool little = true, const EntityId& reader = kReader,
                                     std::uint32_t high = 0) {
  Bytes b = {0, 0};
  put_u16(b, 16, little);
  put(b, reader);
  put(b, writer);
  put_u32(b, high, little);
  put_u32(b, sn, little);
  zeros(b, payload);
  return b;
}

/// DATA_FRAG body: ... sequence number @p sn, fragmentStartingNum @p first, fragmentsInSubmessage
/// @p count, fragmentSize, sampleSize, then the fragment.
[[nodiscard]] inline Bytes data_frag_body(const EntityId& writer, std::size_t fragment, std::uint32_t sn = 0,
                                          std::uint32_t first = 1, bool little = true,
                                          std::uint16_t count = 1) {
  Bytes b = {0, 0};
  put_u16(b, 28, little);
  put(b, kReader);
  put(b, writer);
  put_u32(b, 0, little);
  put_u32(b, sn, little);
  put_u32(b, first, little);
  put_u16(b, count, little);
  zeros(b, 2 + 4 + fragment);
  return b;
}

/// HEARTBEAT / GAP / ACKNACK bodies start with the reader id, then the writer id.
[[nodiscard]] inline Bytes endpoint_body(const EntityId& writer, std::size_t rest) {
  Bytes b;
  put(b, kReader);
  put(b, writer);
  zeros(b, rest);
  return b;
}

}  // namespace speleo::qos::test
