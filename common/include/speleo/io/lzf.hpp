#pragma once
/// @file lzf.hpp
/// @brief Decompression of LZF streams (the codec of PCL's `DATA binary_compressed` PCD bodies), written
/// for untrusted input: every read and write is bounds-checked and nothing is allocated beyond what the
/// input could possibly expand to.
///
/// The format: a control byte c < 32 is followed by a literal run of c + 1 bytes; any other control byte
/// is a back-reference that copies (c >> 5) + 2 bytes (when c >> 5 is 7, the next byte adds to the length)
/// from ((c & 31) << 8) + next byte + 1 bytes behind the end of the output so far (copies may overlap
/// what they write).

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

namespace speleo::io {

/// An LZF stream that does not decode to the size it is said to have; what() names the stream offset.
class LzfError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The most output bytes one input byte can produce: a 3-byte back-reference copies 7 + 255 + 2 = 264.
inline constexpr std::uint64_t kLzfMaxExpansion = 88;

/// Decodes @p in, which must expand to exactly @p out_size bytes.
/// @throws LzfError when @p out_size exceeds what in.size() bytes can expand to (checked before anything
///         is allocated), a literal run or a back-reference is cut off by the end of the input, a
///         back-reference points before the start of the output, the output would grow past @p out_size,
///         or the input ends before @p out_size bytes are produced.
[[nodiscard]] std::vector<std::uint8_t> lzf_decompress(std::span<const std::uint8_t> in,
                                                       std::size_t out_size);

}  // namespace speleo::io
