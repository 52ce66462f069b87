#include "speleo/occupancy/detail/batched_walk.hpp"

#include <algorithm>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define SPELEO_WALK_HAS_AVX2_KERNEL 1
#else
#define SPELEO_WALK_HAS_AVX2_KERNEL 0
#endif

namespace speleo::occupancy::detail {
namespace {

/// One ray, computeRayKeys' loop on linear indices (the window test is the caller's precondition).
void walk_one(const PreparedRay& r, std::uint8_t* marks, std::uint8_t value) {
  double t0 = r.t_max[0], t1 = r.t_max[1], t2 = r.t_max[2];
  const double dt0 = r.t_delta[0], dt1 = r.t_delta[1], dt2 = r.t_delta[2];
  const auto di0 = static_cast<std::uint32_t>(r.index_step[0]);
  const auto di1 = static_cast<std::uint32_t>(r.index_step[1]);
  const auto di2 = static_cast<std::uint32_t>(r.index_step[2]);
  auto idx = static_cast<std::uint32_t>(r.index);
  const auto end = static_cast<std::uint32_t>(r.end_index);
  const double length = r.length;
  marks[idx] = value;
  while (true) {
    // OctoMap: t0 < t1 ? (t0 < t2 ? 0 : 2) : (t1 < t2 ? 1 : 2).
    const bool c01 = t0 < t1, c02 = t0 < t2, c12 = t1 < t2;
    const bool s0 = c01 && c02;
    const bool s1 = !c01 && c12;
    if (s0) {
      t0 += dt0;
      idx += di0;
    } else if (s1) {
      t1 += dt1;
      idx += di1;
    } else {
      t2 += dt2;
      idx += di2;
    }
    if (idx == end) return;
    const double m01 = t0 < t1 ? t0 : t1;
    if ((m01 < t2 ? m01 : t2) > length) return;
    marks[idx] = value;
  }
}

void walk_scalar(std::span<const PreparedRay> rays, std::span<const std::uint32_t> order, std::uint8_t* marks,
                 std::uint8_t value) {
  for (const std::uint32_t i : order) walk_one(rays[i], marks, value);
}

#if SPELEO_WALK_HAS_AVX2_KERNEL

static_assert(sizeof(PreparedRay) == 12 * sizeof(double), "PreparedRay is read as three quads of doubles");

/// Four rays in the four 64-bit lanes: their walk state (t_max, index), their constants and which lanes
/// still hold a ray that has not ended. index, end and the index steps s* are int64 bits.
struct Group {
  __m256d t0, t1, t2, index;
  __m256d d0, d1, d2, s0, s1, s2, end, length;
  __m256d alive;
};

/// Columns of the 4x4 matrix whose rows are @p r0 .. @p r3.
__attribute__((target("avx2"))) inline void transpose(__m256d r0, __m256d r1, __m256d r2, __m256d r3,
                                                      __m256d& c0, __m256d& c1, __m256d& c2, __m256d& c3) {
  const __m256d a = _mm256_unpacklo_pd(r0, r1), b = _mm256_unpackhi_pd(r0, r1);
  const __m256d c = _mm256_unpacklo_pd(r2, r3), d = _mm256_unpackhi_pd(r2, r3);
  c0 = _mm256_permute2f128_pd(a, c, 0x20);
  c1 = _mm256_permute2f128_pd(b, d, 0x20);
  c2 = _mm256_permute2f128_pd(a, c, 0x31);
  c3 = _mm256_permute2f128_pd(b, d, 0x31);
}

/// Loads up to four rays (order[0 .. count)) into @p g and marks their origins' voxels; lanes without a ray
/// repeat the first one but are dead from the start.
__attribute__((target("avx2"))) inline void load_group(const PreparedRay* rays, const std::uint32_t* order,
                                                       std::size_t count, Group& g, std::uint8_t* marks,
                                                       std::uint8_t value) {
  const double* row[4];
  for (std::size_t l = 0; l < 4; ++l) {
    const PreparedRay& r = rays[order[l < count ? l : 0]];
    row[l] = &r.t_max[0];
    marks[r.index] = value;
  }
  __m256d q[4][3];
  for (int l = 0; l < 4; ++l) {
    for (int k = 0; k < 3; ++k) q[l][k] = _mm256_loadu_pd(row[l] + 4 * k);
  }
  transpose(q[0][0], q[1][0], q[2][0], q[3][0], g.t0, g.t1, g.t2, g.d0);
  transpose(q[0][1], q[1][1], q[2][1], q[3][1], g.d1, g.d2, g.s0, g.s1);
  transpose(q[0][2], q[1][2], q[2][2], q[3][2], g.s2, g.index, g.end, g.length);
  const __m256d lane = _mm256_set_pd(3.0, 2.0, 1.0, 0.0);
  g.alive = _mm256_cmp_pd(lane, _mm256_set1_pd(static_cast<double>(count)), _CMP_LT_OQ);
}

/// One step of the four rays of @p g (computeRayKeys' loop body): a lane whose ray ends dies (its new cell
/// is not visited), the others mark their new cell (in the window by the precondition); dead lanes write the
/// scratch byte. Returns the live lanes' mask.
__attribute__((target("avx2"))) inline int step_group(Group& g, __m256i scratch, std::uint8_t* marks,
                                                      std::uint8_t value) {
  const __m256d c01 = _mm256_cmp_pd(g.t0, g.t1, _CMP_LT_OQ);
  const __m256d c02 = _mm256_cmp_pd(g.t0, g.t2, _CMP_LT_OQ);
  const __m256d c12 = _mm256_cmp_pd(g.t1, g.t2, _CMP_LT_OQ);
  const __m256d m0 = _mm256_and_pd(c01, c02);
  const __m256d m1 = _mm256_andnot_pd(c01, c12);
  const __m256d m01 = _mm256_or_pd(m0, m1);
  // t += chosen ? t_delta : +0.0 (exact), as OctoMap's tMax[dim] += tDelta[dim].
  g.t0 = _mm256_add_pd(g.t0, _mm256_and_pd(m0, g.d0));
  g.t1 = _mm256_add_pd(g.t1, _mm256_and_pd(m1, g.d1));
  g.t2 = _mm256_add_pd(g.t2, _mm256_andnot_pd(m01, g.d2));
  const __m256d step = _mm256_blendv_pd(_mm256_blendv_pd(g.s2, g.s1, m1), g.s0, m0);
  const __m256i index = _mm256_add_epi64(_mm256_castpd_si256(g.index), _mm256_castpd_si256(step));
  g.index = _mm256_castsi256_pd(index);
  const __m256d nearest = _mm256_min_pd(_mm256_min_pd(g.t0, g.t1), g.t2);
  const __m256d done =
      _mm256_or_pd(_mm256_castsi256_pd(_mm256_cmpeq_epi64(index, _mm256_castpd_si256(g.end))),
                   _mm256_cmp_pd(nearest, g.length, _CMP_GT_OQ));
  g.alive = _mm256_andnot_pd(done, g.alive);
  alignas(32) std::int64_t cell[4];
  _mm256_store_si256(reinterpret_cast<__m256i*>(cell),
                     _mm256_castpd_si256(_mm256_blendv_pd(_mm256_castsi256_pd(scratch), g.index, g.alive)));
  marks[cell[0]] = value;
  marks[cell[1]] = value;
  marks[cell[2]] = value;
  marks[cell[3]] = value;
  return _mm256_movemask_pd(g.alive);
}

/// Loads the next (up to) four rays of @p order into @p g and advances @p next; returns whether there was
/// one (else all lanes of @p g are dead).
__attribute__((target("avx2"))) inline int take_group(std::span<const PreparedRay> rays,
                                                      std::span<const std::uint32_t> order, std::size_t& next,
                                                      Group& g, std::uint8_t* marks, std::uint8_t value) {
  const std::size_t count = std::min<std::size_t>(4, order.size() - next);
  if (count == 0) {
    g.alive = _mm256_setzero_pd();
    return 0;
  }
  load_group(rays.data(), order.data() + next, count, g, marks, value);
  next += count;
  return 1;
}

/// Two groups of four rays, stepped together so that their dependency chains overlap; a group steps until
/// all four of its rays have ended, then takes the next four (rays of similar length side by side in
/// @p order waste few steps).
__attribute__((target("avx2"))) void walk_avx2(std::span<const PreparedRay> rays,
                                               std::span<const std::uint32_t> order, std::uint8_t* marks,
                                               std::uint32_t window_size, std::uint8_t value) {
  const __m256i scratch = _mm256_set1_epi64x(window_size);
  const std::size_t n = order.size();
  std::size_t next = 0;
  const auto take = [&](Group& g) { return take_group(rays, order, next, g, marks, value); };
  Group a{}, b{};
  int live_a = take(a), live_b = take(b);
  while (next < n) {
    do {
      live_a = step_group(a, scratch, marks, value);
      live_b = step_group(b, scratch, marks, value);
    } while ((live_a != 0) & (live_b != 0));
    if (live_a == 0) live_a = take(a);
    if (live_b == 0) live_b = take(b);
  }
  // Out of rays: step both until both have ended (a group with none left steps in place on the scratch byte).
  while ((live_a | live_b) != 0) {
    live_a = step_group(a, scratch, marks, value);
    live_b = step_group(b, scratch, marks, value);
  }
}

#endif

}  // namespace

WalkKernel resolve_kernel(WalkKernel requested) {
#if SPELEO_WALK_HAS_AVX2_KERNEL
  if (requested == WalkKernel::scalar) return WalkKernel::scalar;
  if (__builtin_cpu_supports("avx2")) return WalkKernel::avx2;
#else
  (void)requested;
#endif
  return WalkKernel::scalar;
}

void walk_rays(std::span<const PreparedRay> rays, std::span<const std::uint32_t> order, std::uint8_t* marks,
               std::uint32_t window_size, std::uint8_t value, WalkKernel kernel) {
  switch (resolve_kernel(kernel)) {
#if SPELEO_WALK_HAS_AVX2_KERNEL
    case WalkKernel::avx2:
      walk_avx2(rays, order, marks, window_size, value);
      return;
#endif
    default:
      walk_scalar(rays, order, marks, value);
      return;
  }
}

void order_by_steps(std::span<const std::uint32_t> steps, std::vector<std::uint32_t>& order) {
  constexpr std::uint32_t kBuckets = 1024;
  std::uint32_t top = 0;
  for (const std::uint32_t s : steps) top = std::max(top, std::min(s, kBuckets - 1));
  std::uint32_t start[kBuckets + 1];
  std::fill(start, start + top + 2, 0u);
  for (const std::uint32_t s : steps) ++start[std::min(s, kBuckets - 1) + 1];
  for (std::uint32_t b = 1; b <= top; ++b) start[b] += start[b - 1];
  order.resize(steps.size());
  for (std::uint32_t i = 0; i < steps.size(); ++i) order[start[std::min(steps[i], kBuckets - 1)]++] = i;
}

}  // namespace speleo::occupancy::detail
