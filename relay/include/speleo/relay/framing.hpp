#pragma once
/// @file framing.hpp
/// @brief Per-packet framing overhead of a hop, modelled on the real framing of each link.
///
/// | preset          | header B | max payload B | what it is |
/// |-----------------|----------|---------------|-------------------------------------------------------------|
/// | `rtps_udp_ipv4` | 96       | 1404          | DDS over UDP on a 1500 B MTU: IPv4 20 + UDP 8 + RTPS header
/// | |                 |          |               | 20 + INFO_TS 12 + DATA_FRAG submessage 36 | |
/// `ccsds_prox1`   | 18       | 2033          | CCSDS Proximity-1 (211.0-B) surface <-> orbiter: ASM 3 +    |
/// |                 |          |               | transfer frame header 5 + CRC-32 4 + space packet header 6,
/// | |                 |          |               | frames of at most 2048 B | | `ccsds_tm_rs`   | 176      |
/// 1103          | CCSDS TM (132.0-B) orbiter -> Earth: 1115 B frames with     | |                 | | |
/// Reed-Solomon (255,223) interleave 5 (160 B parity), ASM 4,  | |                 |          | | frame
/// header 6, space packet header 6                       | | `none`          | 0        | 2^31          | no
/// framing (the paper's raw-bytes arithmetic)               |
///
/// A product of P bytes becomes ceil(P / max_payload) packets (at least one); each costs header bytes more.
/// The last packet is not padded (no idle fill is counted).

#include <cstdint>
#include <optional>
#include <string_view>

#include "speleo/relay/relay_config.hpp"

namespace speleo::relay {

/// @returns the preset named @p name, or nullopt.
[[nodiscard]] std::optional<Framing> framing_preset(std::string_view name);

/// Packets a payload of @p payload_bytes needs under @p f (at least one).
[[nodiscard]] inline std::uint64_t packet_count(const Framing& f, std::uint64_t payload_bytes) {
  if (payload_bytes == 0) return 1;
  return (payload_bytes + f.max_payload_bytes - 1) / f.max_payload_bytes;
}
/// Bytes on the wire for @p payload_bytes of product: payload + packets * header.
[[nodiscard]] inline std::uint64_t wire_bytes(const Framing& f, std::uint64_t payload_bytes) {
  return payload_bytes + packet_count(f, payload_bytes) * f.header_bytes;
}

}  // namespace speleo::relay
