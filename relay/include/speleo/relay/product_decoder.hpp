#pragma once
/// @file product_decoder.hpp
/// @brief What the Earth station makes of a reassembled GMM product's bytes.
///
/// - `keyframe`: speleo::gmm's compact form (`SGMC`, 68 + 17 K bytes), as the mothership offers each fused
///   keyframe (mission frame).
/// - `map_summary`: the mothership's whole-map form, map.sgmm (`SGMP`): header 16 bytes (magic "SGMP",
///   uint8 version 1, uint8 flags 0, uint16 0, uint32 block count B, uint32 total components), then B blocks
///   of float32 block weight, uint32 byte count n and n bytes of a compact keyframe (identity pose); the
///   components' weights are scaled by their block's weight and the whole renormalised. The layout is the
///   mothership's (mothership/include/speleo/mothership/map_codec.hpp); the relay reads it without linking
///   the mothership (services meet only on DDS), and tests/relay checks this decoder against the
///   mothership's own. A summary that starts with `SGMC` (the scripted load's stand-in) is one compact
///   keyframe.
///
/// Never throws, never reads out of bounds.

#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "speleo/gmm/keyframe.hpp"
#include "speleo/relay/relay_config.hpp"

namespace speleo::relay {

struct ProductDecodeResult {
  std::optional<gmm::KeyframeGmm> value;
  std::string error;
  [[nodiscard]] explicit operator bool() const { return value.has_value(); }
};

/// Decodes map.sgmm bytes (`SGMP`).
[[nodiscard]] ProductDecodeResult decode_map_summary(std::span<const std::uint8_t> bytes);
/// Decodes a product of class @p c (keyframe or map_summary; any other class is an error).
[[nodiscard]] ProductDecodeResult decode_gmm_product(DataClass c, std::span<const std::uint8_t> bytes);

}  // namespace speleo::relay
