#pragma once
/// @file rtps_datagram.hpp
/// @brief What one outgoing RTPS datagram carries of one writer: which sample fragments (DATA, DATA_FRAG)
/// for which reader, and which heartbeats. The link shaper reads it to keep at most one copy of each
/// fragment and one heartbeat per reader waiting (shaper_queue.hpp).
///
/// Layouts (RTPS 2.3, section 9.4): a 20-byte header ("RTPS", version, vendor, GUID prefix), then
/// submessages: id, flags (bit 0: little endian), octetsToNextHeader (0 on the last one: to the end).
/// INFO_DST (12-byte GUID prefix) names the participant the following submessages are for; DATA and
/// DATA_FRAG hold extraFlags, octetsToInlineQos, reader id, writer id, sequence number (high int32, low
/// uint32), and DATA_FRAG then its first fragment's number; HEARTBEAT holds reader id, writer id, first and
/// last sequence numbers, count.

#include <array>
#include <compare>
#include <cstdint>
#include <vector>

namespace speleo::qos {

using EntityIdBytes = std::array<std::uint8_t, 4>;
using GuidPrefixBytes = std::array<std::uint8_t, 12>;

/// @brief One DATA or DATA_FRAG submessage: for whom (INFO_DST's prefix, zero when none; the reader id,
/// zero for every reader) and which part of which sample (sequence number, first fragment; 0 for DATA).
struct SampleRef {
  GuidPrefixBytes destination{};
  EntityIdBytes reader{};
  std::int64_t sequence = 0;
  std::uint32_t first_fragment = 0;
  auto operator<=>(const SampleRef&) const = default;
};

/// @brief One HEARTBEAT (or HEARTBEAT_FRAG) submessage: for whom, and its flags (final, liveliness).
struct HeartbeatRef {
  GuidPrefixBytes destination{};
  EntityIdBytes reader{};
  std::uint8_t submessage_id = 0;
  std::uint8_t flags = 0;  // without the endianness bit
  auto operator<=>(const HeartbeatRef&) const = default;
};

/// @brief What parse_writer_datagram() found.
struct WriterDatagram {
  bool malformed = false;       ///< not RTPS, or a submessage runs past the end / is too short for its fields
  bool carries_writer = false;  ///< a DATA, DATA_FRAG, HEARTBEAT, HEARTBEAT_FRAG or GAP of the writer
  /// Anything else: a GAP, another writer's or a reader's submessage, a DATA_FRAG of more than one
  /// fragment, an id this parser does not know.
  /// INFO_TS, INFO_DST, PAD and vendor-specific submessages (ids 0x80-0xff) are not counted.
  bool other = false;
  std::vector<SampleRef> samples;
  std::vector<HeartbeatRef> heartbeats;
};

/// @brief Reads the datagram @p data of @p size bytes for the submessages of writer @p writer (its entity
/// id as on the wire).
[[nodiscard]] WriterDatagram parse_writer_datagram(const std::uint8_t* data, std::uint32_t size,
                                                   const EntityIdBytes& writer);

}  // namespace speleo::qos
