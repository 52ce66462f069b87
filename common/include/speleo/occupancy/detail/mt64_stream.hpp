#pragma once
/// @file mt64_stream.hpp
/// @brief A std::mt19937_64's stream of numbers continued bit for bit by a faster twist (AVX2 where the CPU
/// has it, about five times cheaper than libstdc++'s scalar loop), for loops that draw many numbers
/// (GmmSampler::sample).
///
/// The engine's state is read by drawing n = 312 numbers from a copy of it and inverting the tempering;
/// those numbers are the stream's next ones and are served first. When the stream is destroyed the engine is
/// advanced by exactly the numbers served: by discard() while they fit in that first block, else through
/// seed(q), which the standard defines as setting the state words X(-n) .. X(-1) from q.generate's 32-bit
/// words ([rand.eng.mers]), so a sequence that generates the last n state words makes the engine continue
/// where the stream stopped.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>

namespace speleo::occupancy::detail {

class Mt64Stream {
 public:
  using result_type = std::uint64_t;
  static constexpr std::size_t kN = 312;

  explicit Mt64Stream(std::mt19937_64& engine);
  /// Hands the engine back, advanced by the numbers served.
  ~Mt64Stream();
  Mt64Stream(const Mt64Stream&) = delete;
  Mt64Stream& operator=(const Mt64Stream&) = delete;

  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return std::numeric_limits<result_type>::max(); }
  result_type operator()() {
    if (p_ == kN) next_block();
    return temper(block_[p_++]);
  }
  /// Numbers served so far.
  [[nodiscard]] std::size_t served() const { return blocks_ * kN + p_; }

  [[nodiscard]] static result_type temper(result_type z) {
    z ^= (z >> 29) & 0x5555555555555555ull;
    z ^= (z << 17) & 0x71D67FFFEDA60000ull;
    z ^= (z << 37) & 0xFFF7EEE000000000ull;
    return z ^ (z >> 43);
  }
  [[nodiscard]] static result_type untemper(result_type z);

 private:
  void next_block();

  std::mt19937_64& engine_;
  result_type words_[2][kN];        // the previous and the current block of state words
  result_type* block_ = words_[0];  // the current block
  std::size_t p_ = 0;               // next word of the current block
  std::size_t blocks_ = 0;          // blocks twisted after the first
};

}  // namespace speleo::occupancy::detail
