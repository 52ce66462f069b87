#include "speleo/io/lzf.hpp"

#include <gtest/gtest.h>
#include <pcl/io/lzf.h>

#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace speleo::io {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes bytes_of(const std::string& s) {
  return {s.begin(), s.end()};
}

std::string error_of(const Bytes& in, std::size_t out_size) {
  try {
    (void)lzf_decompress(in, out_size);
  } catch (const LzfError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not an LzfError: ") + e.what();
  }
  return "no exception";
}

::testing::AssertionResult refused_with(const Bytes& in, std::size_t out_size, const std::string& fragment) {
  const std::string msg = error_of(in, out_size);
  if (msg.find(fragment) == std::string::npos) {
    return ::testing::AssertionFailure() << "message lacks '" << fragment << "': " << msg;
  }
  return ::testing::AssertionSuccess();
}

/// PCL's LZF compressor (liblzf's, inside pcl_io): the independent encoder the decoder must invert.
Bytes pcl_compress(const Bytes& raw) {
  Bytes out(raw.size() * 2 + 64);
  const unsigned n = pcl::lzfCompress(raw.data(), static_cast<unsigned>(raw.size()), out.data(),
                                      static_cast<unsigned>(out.size()));
  if (n == 0 && !raw.empty()) throw std::runtime_error("pcl::lzfCompress failed");
  out.resize(n);
  return out;
}

/// Half random bytes, half runs and repeats of earlier spans, so that the compressor emits back-references
/// of every length and distance.
Bytes compressible(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  Bytes out;
  while (out.size() < n) {
    if (out.size() < 16 || rng() % 2 == 0) {
      for (int i = 0; i < 1 + static_cast<int>(rng() % 40); ++i)
        out.push_back(static_cast<std::uint8_t>(rng()));
    } else {
      const std::size_t back = 1 + rng() % std::min<std::size_t>(out.size(), 9000);
      const std::size_t len = 1 + rng() % 300;
      std::size_t from = out.size() - back;
      for (std::size_t i = 0; i < len; ++i) out.push_back(out[from++]);
    }
  }
  out.resize(n);
  return out;
}

TEST(Lzf, LiteralRunsAndBackReferencesDecodeAsTheFormatSays) {
  // "abc", then a reference 3 back of length 1 + 2: "abcabc".
  EXPECT_EQ(lzf_decompress(Bytes{0x02, 'a', 'b', 'c', 0x20, 0x02}, 6), bytes_of("abcabc"));
  // A reference 1 back longer than the output so far repeats its own bytes: 'a' + 7 + 3 + 2 = 12 more.
  EXPECT_EQ(lzf_decompress(Bytes{0x00, 'a', 0xE0, 0x03, 0x00}, 13), bytes_of(std::string(13, 'a')));
  // The 13-bit distance: high bits from the control byte, low bits from the next one (0x101 + 1 = 258).
  Bytes in{0x1F};
  Bytes want;
  for (int block = 0; block < 9; ++block) {
    if (block > 0) in.push_back(0x1F);
    for (int i = 0; i < 32; ++i) {
      const auto b = static_cast<std::uint8_t>(block * 32 + i);
      in.push_back(b);
      want.push_back(b);
    }
  }
  in.insert(in.end(), {0x41, 0x01});  // length 2 + 2, 258 back
  for (int i = 0; i < 4; ++i) want.push_back(want[want.size() - 258]);
  EXPECT_EQ(lzf_decompress(in, want.size()), want);
  EXPECT_TRUE(lzf_decompress(Bytes{}, 0).empty());
}

TEST(Lzf, WhatPclCompressesDecodesToTheOriginalBytes) {
  for (const std::size_t n : {1, 2, 3, 31, 32, 33, 264, 265, 4096, 65537, 300000}) {
    for (std::uint32_t seed = 1; seed <= 3; ++seed) {
      const Bytes raw = compressible(n, seed * 7919 + static_cast<std::uint32_t>(n));
      const Bytes packed = pcl_compress(raw);
      ASSERT_EQ(lzf_decompress(packed, raw.size()), raw) << n << " bytes, seed " << seed;
    }
  }
  const Bytes zeros(1 << 20, 0);
  const Bytes packed = pcl_compress(zeros);
  EXPECT_LT(packed.size() * 80, zeros.size()) << "runs of zeros should come close to the maximum expansion";
  EXPECT_EQ(lzf_decompress(packed, zeros.size()), zeros);
}

TEST(Lzf, ALiteralRunCutOffByTheEndIsRefused) {
  EXPECT_TRUE(refused_with(Bytes{0x05, 'a', 'b'}, 6, "LZF byte 0 of 3: a literal run of 6 bytes is cut off"));
}

TEST(Lzf, ABackReferenceCutOffByTheEndIsRefused) {
  EXPECT_TRUE(refused_with(Bytes{0x00, 'a', 0x20}, 4, "LZF byte 2 of 3: cut off by the end of the stream"));
  EXPECT_TRUE(refused_with(Bytes{0x00, 'a', 0xE0}, 12, "LZF byte 2 of 3: cut off"));
  EXPECT_TRUE(refused_with(Bytes{0x00, 'a', 0xE0, 0x01}, 12, "LZF byte 2 of 4: cut off"));
}

TEST(Lzf, ABackReferenceBeforeTheStartIsRefused) {
  EXPECT_TRUE(refused_with(Bytes{0x20, 0x00, 0x20, 0x00}, 6,
                           "LZF byte 0 of 4: a back-reference 1 bytes back "
                           "from output byte 0 points before the start"));
  EXPECT_TRUE(refused_with(Bytes{0x01, 'a', 'b', 0x20, 0x02, 0x00}, 5, "3 bytes back from output byte 2"));
}

TEST(Lzf, OutputBeyondTheDeclaredSizeIsRefused) {
  EXPECT_TRUE(refused_with(Bytes{0x03, 'a', 'b', 'c', 'd'}, 3, "4 more bytes would pass the 3-byte output"));
  EXPECT_TRUE(
      refused_with(Bytes{0x00, 'a', 0x20, 0x00}, 3, "3 more bytes would pass the 3-byte output (at 1)"));
}

TEST(Lzf, AStreamThatEndsShortOfTheDeclaredSizeIsRefused) {
  EXPECT_TRUE(refused_with(Bytes{0x01, 'a', 'b'}, 5, "the stream ends after 2 of the 5 bytes"));
  EXPECT_TRUE(refused_with(Bytes{}, 1, "cannot expand to 1"));
}

TEST(Lzf, ASizeTheInputCannotExpandToIsRefusedBeforeAllocating) {
  // Were the output reserved first, these would throw std::length_error or std::bad_alloc instead.
  EXPECT_TRUE(
      refused_with(Bytes(10, 0xE0), std::numeric_limits<std::size_t>::max() / 2, "10 bytes cannot expand"));
  EXPECT_TRUE(refused_with(Bytes(10, 0xE0), 881, "at most 88 times their size"));
  // 'a' then long references of 264 bytes each: the densest a stream can be, under the bound.
  Bytes dense{0x00, 'a'};
  for (int i = 0; i < 100; ++i) dense.insert(dense.end(), {0xE0, 0xFF, 0x00});
  EXPECT_EQ(lzf_decompress(dense, 1 + 100 * 264), Bytes(1 + 100 * 264, 'a'));
}

TEST(Lzf, EveryTruncationAndEveryByteFlipOfARealStreamIsRefusedOrDecodesToTheDeclaredSize) {
  const Bytes raw = compressible(3000, 42);
  const Bytes packed = pcl_compress(raw);
  for (std::size_t keep = 0; keep < packed.size(); ++keep) {
    const Bytes cut(packed.begin(), packed.begin() + static_cast<std::ptrdiff_t>(keep));
    ASSERT_NE(error_of(cut, raw.size()).find("LZF"), std::string::npos) << "kept " << keep;
  }
  std::size_t refused = 0;
  for (std::size_t i = 0; i < packed.size(); ++i) {
    for (const std::uint8_t mask : {0x01, 0x20, 0x80, 0xFF}) {
      Bytes bad = packed;
      bad[i] ^= mask;
      try {
        ASSERT_EQ(lzf_decompress(bad, raw.size()).size(), raw.size());
      } catch (const LzfError&) {
        ++refused;
      }
    }
  }
  EXPECT_GT(refused, packed.size()) << "most flips should break the stream";
}

}  // namespace
}  // namespace speleo::io
