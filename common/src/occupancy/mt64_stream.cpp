// detail::Mt64Stream: std::mt19937_64's recurrence (MT19937-64, Matsumoto and Nishimura) from one block of
// state words into the next, four words per AVX2 iteration or one at a time.
#include "speleo/occupancy/detail/mt64_stream.hpp"

#include <initializer_list>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define SPELEO_MT_HAS_AVX2 1
#else
#define SPELEO_MT_HAS_AVX2 0
#endif

namespace speleo::occupancy::detail {
namespace {

constexpr std::size_t kN = Mt64Stream::kN, kM = 156;
constexpr std::uint64_t kA = 0xB5026F5AA96619E9ull, kUpper = ~std::uint64_t{0} << 31,
                        kLower = (std::uint64_t{1} << 31) - 1;

/// next[k] from the words k and k + 1 of the sequence (prev ++ next) and the word k + m.
inline std::uint64_t twist(std::uint64_t xk, std::uint64_t xk1, std::uint64_t xkm) {
  const std::uint64_t y = (xk & kUpper) | (xk1 & kLower);
  return xkm ^ (y >> 1) ^ ((y & 1) ? kA : 0);
}

void next_scalar(const std::uint64_t* prev, std::uint64_t* next) {
  std::size_t k = 0;
  for (; k < kN - kM; ++k) next[k] = twist(prev[k], prev[k + 1], prev[k + kM]);
  for (; k < kN - 1; ++k) next[k] = twist(prev[k], prev[k + 1], next[k + kM - kN]);
  next[kN - 1] = twist(prev[kN - 1], next[0], next[kM - 1]);
}

#if SPELEO_MT_HAS_AVX2
__attribute__((target("avx2"))) inline void twist4(const std::uint64_t* xk, const std::uint64_t* xkm,
                                                   std::uint64_t* out) {
  const __m256i one = _mm256_set1_epi64x(1);
  const __m256i y =
      _mm256_or_si256(_mm256_and_si256(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(xk)),
                                       _mm256_set1_epi64x(static_cast<long long>(kUpper))),
                      _mm256_and_si256(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(xk + 1)),
                                       _mm256_set1_epi64x(static_cast<long long>(kLower))));
  const __m256i odd = _mm256_cmpeq_epi64(_mm256_and_si256(y, one), one);
  const __m256i r =
      _mm256_xor_si256(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(xkm)), _mm256_srli_epi64(y, 1));
  _mm256_storeu_si256(
      reinterpret_cast<__m256i*>(out),
      _mm256_xor_si256(r, _mm256_and_si256(odd, _mm256_set1_epi64x(static_cast<long long>(kA)))));
}

// Four words at a time while all their inputs are known: 0 .. 155 read prev only, 156 .. 307 read
// next[k - 156 .. k - 153], already written.
__attribute__((target("avx2"))) void next_avx2(const std::uint64_t* prev, std::uint64_t* next) {
  std::size_t k = 0;
  for (; k + 4 <= kN - kM; k += 4) twist4(prev + k, prev + k + kM, next + k);
  for (; k + 4 <= kN - 1; k += 4) twist4(prev + k, next + k + kM - kN, next + k);
  for (; k < kN - 1; ++k) next[k] = twist(prev[k], prev[k + 1], next[k + kM - kN]);
  next[kN - 1] = twist(prev[kN - 1], next[0], next[kM - 1]);
}
#endif

/// A seed sequence ([rand.req.seedseq]) whose generate() yields the given state words, low half first.
class StateWords {
 public:
  using result_type = std::uint_least32_t;
  StateWords() = default;
  template <class It>
  StateWords(It, It) {}
  StateWords(std::initializer_list<result_type>) {}
  StateWords(const std::uint64_t* older, std::size_t n_older, const std::uint64_t* newer)
      : older_(older), n_older_(n_older), newer_(newer) {}
  template <class It>
  void generate(It begin, It end) const {
    for (std::size_t i = 0; begin != end; ++i) {
      const std::uint64_t w = i / 2 < n_older_ ? older_[i / 2] : newer_[i / 2 - n_older_];
      *begin++ = static_cast<result_type>(i % 2 ? w >> 32 : w & 0xffffffffu);
    }
  }
  [[nodiscard]] std::size_t size() const { return 2 * kN; }
  template <class It>
  void param(It) const {}

 private:
  const std::uint64_t* older_ = nullptr;
  std::size_t n_older_ = 0;
  const std::uint64_t* newer_ = nullptr;
};

}  // namespace

std::uint64_t Mt64Stream::untemper(result_type z) {
  z ^= z >> 43;
  z ^= (z << 37) & 0xFFF7EEE000000000ull;
  std::uint64_t y = z;
  for (int i = 0; i < 4; ++i) y = z ^ ((y << 17) & 0x71D67FFFEDA60000ull);
  std::uint64_t x = y;
  for (int i = 0; i < 3; ++i) x = y ^ ((x >> 29) & 0x5555555555555555ull);
  return x;
}

Mt64Stream::Mt64Stream(std::mt19937_64& engine) : engine_(engine) {
  std::mt19937_64 copy = engine;
  for (std::size_t k = 0; k < kN; ++k) words_[0][k] = untemper(copy());
}

Mt64Stream::~Mt64Stream() {
  if (blocks_ == 0) {
    engine_.discard(p_);
    return;
  }
  // The last n state words: the previous block from p_ on, then the current block up to p_.
  const result_type* prev = block_ == words_[0] ? words_[1] : words_[0];
  StateWords words(prev + p_, kN - p_, block_);
  engine_.seed(words);
}

void Mt64Stream::next_block() {
  result_type* next = block_ == words_[0] ? words_[1] : words_[0];
#if SPELEO_MT_HAS_AVX2
  if (__builtin_cpu_supports("avx2")) {
    next_avx2(block_, next);
  } else {
    next_scalar(block_, next);
  }
#else
  next_scalar(block_, next);
#endif
  block_ = next;
  p_ = 0;
  ++blocks_;
}

}  // namespace speleo::occupancy::detail
