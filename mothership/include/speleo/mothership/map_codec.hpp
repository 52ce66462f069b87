#pragma once
/// @file map_codec.hpp
/// @brief map.sgmm: the whole global map in speleo::gmm's compact form, in spatial blocks (one compact
/// keyframe holds at most 4096 components and the relay's chunks 60 KB).
///
/// Layout (little-endian): header 16 bytes: magic "SGMP", uint8 version = 1, uint8 flags = 0, uint16 0,
/// uint32 block count B, uint32 total components. Then B blocks, each: float32 block weight (its share of
/// the map's weight; blocks sum to 1), uint32 byte count n, then n bytes of speleo::gmm::encode_compact of
/// the block's components (identity sensor pose: mission frame; at most kMapBlockComponents components, so a
/// block is at most 68 + 17 * 3000 = 51,068 bytes). Blocks hold components sorted by 4 m spatial cell.
/// The relay's DATA_MAP_SUMMARY product is these bytes, split into 60,000-byte chunks.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "speleo/gmm/keyframe.hpp"

namespace speleo::mothership {

inline constexpr std::size_t kMapBlockComponents = 3000;

/// Encodes @p map (weights summing to 1, mission frame). @throws std::invalid_argument when a block
/// cannot be encoded.
[[nodiscard]] std::vector<std::uint8_t> encode_map_sgmm(const gmm::GaussianMixture& map);

/// @brief Decoded map.sgmm: the mixture, or why the bytes were refused.
struct MapDecodeResult {
  std::optional<gmm::GaussianMixture> value;
  std::string error;
  [[nodiscard]] bool ok() const { return value.has_value(); }
};

/// Decodes map.sgmm bytes; never throws, never reads out of bounds.
[[nodiscard]] MapDecodeResult decode_map_sgmm(std::span<const std::uint8_t> bytes);

}  // namespace speleo::mothership
