#pragma once
/// @file crc32.hpp
/// @brief CRC-32 as zlib's crc32 (reflected polynomial 0xEDB88320, initial and final xor 0xFFFFFFFF), eight
/// bytes per step: the checksum of the mothership's journal records and of the robots' outbox records.

#include <cstdint>
#include <span>

namespace speleo::io {

/// CRC-32 of @p bytes ("123456789" gives 0xCBF43926).
[[nodiscard]] std::uint32_t crc32(std::span<const std::uint8_t> bytes);

}  // namespace speleo::io
