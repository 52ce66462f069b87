/// @file crc32.cpp
/// @brief Slice-by-8 CRC-32 (crc32.hpp).

#include "speleo/io/crc32.hpp"

#include <array>
#include <cstddef>

#include "speleo/wire/little_endian.hpp"

namespace speleo::io {
namespace {

using Tables = std::array<std::array<std::uint32_t, 256>, 8>;

[[nodiscard]] Tables make_tables() {
  Tables t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[0][i] = c;
  }
  for (std::size_t k = 1; k < 8; ++k) {
    for (std::size_t i = 0; i < 256; ++i) t[k][i] = (t[k - 1][i] >> 8) ^ t[0][t[k - 1][i] & 0xFFu];
  }
  return t;
}

using wire::load_u32;

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes) {
  static const Tables t = make_tables();
  std::uint32_t c = 0xFFFFFFFFu;
  const std::uint8_t* p = bytes.data();
  std::size_t n = bytes.size();
  for (; n >= 8; n -= 8, p += 8) {  // eight bytes per step (records are a few kB)
    const std::uint32_t lo = c ^ load_u32(p);
    const std::uint32_t hi = load_u32(p + 4);
    c = t[7][lo & 0xFFu] ^ t[6][(lo >> 8) & 0xFFu] ^ t[5][(lo >> 16) & 0xFFu] ^ t[4][lo >> 24] ^
        t[3][hi & 0xFFu] ^ t[2][(hi >> 8) & 0xFFu] ^ t[1][(hi >> 16) & 0xFFu] ^ t[0][hi >> 24];
  }
  for (; n > 0; --n, ++p) c = t[0][(c ^ *p) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

}  // namespace speleo::io
