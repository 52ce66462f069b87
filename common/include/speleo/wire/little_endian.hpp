#pragma once
/// @file little_endian.hpp
/// @brief Little-endian byte writing and reading for Speleo's own wire forms (header-only).
///
/// Readers do no bounds checking: every decoder checks the length first and then reads inside it.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace speleo::wire {

/// Appends the low @p bytes bytes of @p v, least significant first.
inline void put_uint(std::vector<std::uint8_t>& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
inline void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  put_uint(out, v, 4);
}
inline void put_u64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  put_uint(out, v, 8);
}
inline void put_f32(std::vector<std::uint8_t>& out, float v) {
  put_u32(out, std::bit_cast<std::uint32_t>(v));
}
/// Writes @p v at @p p (4 bytes, least significant first).
inline void store_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

/// Reads @p bytes bytes at @p p.
[[nodiscard]] inline std::uint64_t load_uint(const std::uint8_t* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}
[[nodiscard]] inline std::uint32_t load_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(load_uint(p, 4));
}

/// Reads @p bytes bytes at @p at. The caller guarantees at + bytes <= data.size().
[[nodiscard]] inline std::uint64_t get_uint(std::span<const std::uint8_t> data, std::size_t at, int bytes) {
  return load_uint(data.data() + at, bytes);
}
[[nodiscard]] inline std::uint32_t get_u32(std::span<const std::uint8_t> data, std::size_t at) {
  return static_cast<std::uint32_t>(get_uint(data, at, 4));
}
[[nodiscard]] inline float get_f32(std::span<const std::uint8_t> data, std::size_t at) {
  return std::bit_cast<float>(get_u32(data, at));
}

}  // namespace speleo::wire
