#include "speleo/io/lzf.hpp"

#include <string>

namespace speleo::io {
namespace {

/// One pass over an LZF stream into an output of fixed capacity.
class LzfDecoder {
 public:
  LzfDecoder(std::span<const std::uint8_t> in, std::size_t out_size) : in_(in), capacity_(out_size) {
    out_.reserve(out_size);
  }

  [[nodiscard]] std::vector<std::uint8_t> run() {
    while (pos_ < in_.size()) {
      start_ = pos_;
      const unsigned control = next_byte();
      if (control < 32) {
        literal(control + 1);
      } else {
        back_reference(control);
      }
    }
    if (out_.size() != capacity_) {
      fail("the stream ends after " + std::to_string(out_.size()) + " of the " + std::to_string(capacity_) +
           " bytes it should expand to");
    }
    return std::move(out_);
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    throw LzfError("LZF byte " + std::to_string(start_) + " of " + std::to_string(in_.size()) + ": " + why);
  }

  unsigned next_byte() {
    if (pos_ >= in_.size()) fail("cut off by the end of the stream");
    return in_[pos_++];
  }

  void reserve_output(std::size_t n) const {
    if (n > capacity_ - out_.size()) {
      fail(std::to_string(n) + " more bytes would pass the " + std::to_string(capacity_) +
           "-byte output (at " + std::to_string(out_.size()) + ")");
    }
  }

  void literal(std::size_t n) {
    if (n > in_.size() - pos_) {
      fail("a literal run of " + std::to_string(n) + " bytes is cut off by the end of the stream");
    }
    reserve_output(n);
    out_.insert(out_.end(), in_.begin() + static_cast<std::ptrdiff_t>(pos_),
                in_.begin() + static_cast<std::ptrdiff_t>(pos_ + n));
    pos_ += n;
  }

  void back_reference(unsigned control) {
    std::size_t length = control >> 5;
    if (length == 7) length += next_byte();
    length += 2;
    const std::size_t distance = ((std::size_t{control} & 31U) << 8) + next_byte() + 1;
    if (distance > out_.size()) {
      fail("a back-reference " + std::to_string(distance) + " bytes back from output byte " +
           std::to_string(out_.size()) + " points before the start");
    }
    reserve_output(length);
    // Byte by byte: a reference closer than its length repeats what it has just written.
    std::size_t from = out_.size() - distance;
    for (std::size_t i = 0; i < length; ++i) out_.push_back(out_[from++]);
  }

  std::span<const std::uint8_t> in_;
  std::size_t capacity_;
  std::vector<std::uint8_t> out_;
  std::size_t pos_ = 0;    ///< next input byte
  std::size_t start_ = 0;  ///< first byte of the instruction being decoded
};

}  // namespace

std::vector<std::uint8_t> lzf_decompress(std::span<const std::uint8_t> in, std::size_t out_size) {
  // ceil(out_size / 88) > in.size(), i.e. out_size > 88 x in.size() without overflowing.
  if (out_size / kLzfMaxExpansion + (out_size % kLzfMaxExpansion != 0 ? 1 : 0) > in.size()) {
    throw LzfError("LZF: " + std::to_string(in.size()) + " bytes cannot expand to " +
                   std::to_string(out_size) + " (at most " + std::to_string(kLzfMaxExpansion) +
                   " times their size)");
  }
  return LzfDecoder(in, out_size).run();
}

}  // namespace speleo::io
