#include "speleo/occupancy/detail/batched_walk.hpp"

#include <limits>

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
  const auto di0 = static_cast<std::uint32_t>(static_cast<std::int64_t>(r.index_step[0]));
  const auto di1 = static_cast<std::uint32_t>(static_cast<std::int64_t>(r.index_step[1]));
  const auto di2 = static_cast<std::uint32_t>(static_cast<std::int64_t>(r.index_step[2]));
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

void walk_scalar(std::span<const PreparedRay> rays, std::uint8_t* marks, std::uint8_t value) {
  for (const PreparedRay& r : rays) walk_one(r, marks, value);
}

#if SPELEO_WALK_HAS_AVX2_KERNEL

enum { kT0, kT1, kT2, kD0, kD1, kD2, kS0, kS1, kS2, kIndex, kEnd, kLength, kFields };

/// The walk's state: four rays in the four double lanes of AVX2 registers.
struct alignas(32) Lanes {
  double v[kFields][4];
};

/// One step of the four rays of @p g, whose t_max and index are in registers (computeRayKeys' loop body);
/// returns the mask of lanes whose ray ended (their new cell is not visited).
__attribute__((target("avx2"))) inline int step_lanes(__m256d& t0, __m256d& t1, __m256d& t2, __m256d& index,
                                                      const Lanes& g) {
  const __m256d c01 = _mm256_cmp_pd(t0, t1, _CMP_LT_OQ);
  const __m256d c02 = _mm256_cmp_pd(t0, t2, _CMP_LT_OQ);
  const __m256d c12 = _mm256_cmp_pd(t1, t2, _CMP_LT_OQ);
  const __m256d m0 = _mm256_and_pd(c01, c02);
  const __m256d m1 = _mm256_andnot_pd(c01, c12);
  const __m256d m01 = _mm256_or_pd(m0, m1);
  // t += chosen ? t_delta : +0.0 (exact), as OctoMap's tMax[dim] += tDelta[dim].
  t0 = _mm256_add_pd(t0, _mm256_and_pd(m0, _mm256_load_pd(g.v[kD0])));
  t1 = _mm256_add_pd(t1, _mm256_and_pd(m1, _mm256_load_pd(g.v[kD1])));
  t2 = _mm256_add_pd(t2, _mm256_andnot_pd(m01, _mm256_load_pd(g.v[kD2])));
  const __m256d step = _mm256_or_pd(
      _mm256_or_pd(_mm256_and_pd(m0, _mm256_load_pd(g.v[kS0])), _mm256_and_pd(m1, _mm256_load_pd(g.v[kS1]))),
      _mm256_andnot_pd(m01, _mm256_load_pd(g.v[kS2])));
  index = _mm256_add_pd(index, step);
  const __m256d nearest = _mm256_min_pd(_mm256_min_pd(t0, t1), t2);
  const __m256d done = _mm256_or_pd(_mm256_cmp_pd(index, _mm256_load_pd(g.v[kEnd]), _CMP_EQ_OQ),
                                    _mm256_cmp_pd(nearest, _mm256_load_pd(g.v[kLength]), _CMP_GT_OQ));
  return _mm256_movemask_pd(done);
}

/// The lanes' cell indices as int32; the clamp to [0, window size] only guards memory (the precondition keeps
/// every index in the window).
__attribute__((target("avx2"))) inline __m128i clamp_cells(__m256d index, __m256d scratch) {
  return _mm256_cvttpd_epi32(_mm256_min_pd(_mm256_max_pd(index, _mm256_setzero_pd()), scratch));
}

__attribute__((target("avx2"))) inline void store_cells(std::uint8_t* marks, __m128i cells,
                                                        std::uint8_t value) {
  marks[static_cast<std::uint32_t>(_mm_cvtsi128_si32(cells))] = value;
  marks[static_cast<std::uint32_t>(_mm_extract_epi32(cells, 1))] = value;
  marks[static_cast<std::uint32_t>(_mm_extract_epi32(cells, 2))] = value;
  marks[static_cast<std::uint32_t>(_mm_extract_epi32(cells, 3))] = value;
}

/// Two groups of four rays, stepped together so that their dependency chains overlap; a lane whose ray ends
/// takes the next ray (idle lanes, once the rays run out, walk in place on the scratch byte
/// marks[window_size]).
__attribute__((target("avx2"))) void walk_avx2(std::span<const PreparedRay> rays, std::uint8_t* marks,
                                               std::uint32_t window_size, std::uint8_t value) {
  constexpr int kGroups = 2;
  Lanes g[kGroups];
  std::size_t next = 0;
  int active = 0;
  const auto load = [&](Lanes& lanes, int l) {
    if (next < rays.size()) {
      const PreparedRay& r = rays[next++];
      for (int i = 0; i < 3; ++i) {
        lanes.v[kT0 + i][l] = r.t_max[i];
        lanes.v[kD0 + i][l] = r.t_delta[i];
        lanes.v[kS0 + i][l] = r.index_step[i];
      }
      lanes.v[kIndex][l] = r.index;
      lanes.v[kEnd][l] = r.end_index;
      lanes.v[kLength][l] = r.length;
      marks[static_cast<std::uint32_t>(r.index)] = value;
      ++active;
    } else {  // idle: always steps axis 0 by 0 voxels, never ends
      const double idle[kFields] = {0.0,
                                    std::numeric_limits<double>::max(),
                                    std::numeric_limits<double>::max(),
                                    1.0,
                                    0.0,
                                    0.0,
                                    0.0,
                                    0.0,
                                    0.0,
                                    static_cast<double>(window_size),
                                    -1.0,
                                    std::numeric_limits<double>::infinity()};
      for (int f = 0; f < kFields; ++f) lanes.v[f][l] = idle[f];
    }
  };
  for (Lanes& lanes : g) {
    for (int l = 0; l < 4; ++l) load(lanes, l);
  }
  if (active == 0) return;

  const __m256d scratch = _mm256_set1_pd(static_cast<double>(window_size));
  while (true) {
    __m256d a0 = _mm256_load_pd(g[0].v[kT0]), a1 = _mm256_load_pd(g[0].v[kT1]),
            a2 = _mm256_load_pd(g[0].v[kT2]), ai = _mm256_load_pd(g[0].v[kIndex]);
    __m256d b0 = _mm256_load_pd(g[1].v[kT0]), b1 = _mm256_load_pd(g[1].v[kT1]),
            b2 = _mm256_load_pd(g[1].v[kT2]), bi = _mm256_load_pd(g[1].v[kIndex]);
    int ended_a, ended_b;
    while (true) {
      ended_a = step_lanes(a0, a1, a2, ai, g[0]);
      ended_b = step_lanes(b0, b1, b2, bi, g[1]);
      if ((ended_a | ended_b) != 0) break;
      store_cells(marks, clamp_cells(ai, scratch), value);
      store_cells(marks, clamp_cells(bi, scratch), value);
    }
    const int ended[kGroups] = {ended_a, ended_b};
    const __m256d t[kGroups][4] = {{a0, a1, a2, ai}, {b0, b1, b2, bi}};
    for (int k = 0; k < kGroups; ++k) {
      _mm256_store_pd(g[k].v[kT0], t[k][0]);
      _mm256_store_pd(g[k].v[kT1], t[k][1]);
      _mm256_store_pd(g[k].v[kT2], t[k][2]);
      _mm256_store_pd(g[k].v[kIndex], t[k][3]);
      alignas(16) std::int32_t cell[4];
      _mm_store_si128(reinterpret_cast<__m128i*>(cell), clamp_cells(t[k][3], scratch));
      for (int l = 0; l < 4; ++l) {
        if ((ended[k] >> l) & 1) {
          --active;
          load(g[k], l);
        } else {
          marks[static_cast<std::uint32_t>(cell[l])] = value;
        }
      }
    }
    if (active == 0) return;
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

void walk_rays(std::span<const PreparedRay> rays, std::uint8_t* marks, std::uint32_t window_size,
               std::uint8_t value, WalkKernel kernel) {
  switch (resolve_kernel(kernel)) {
#if SPELEO_WALK_HAS_AVX2_KERNEL
    case WalkKernel::avx2:
      walk_avx2(rays, marks, window_size, value);
      return;
#endif
    default:
      walk_scalar(rays, marks, value);
      return;
  }
}

}  // namespace speleo::occupancy::detail
