// detail::prepare_rays: the per-ray part of detail::setup_ray for rays from one origin, one ray at a time or
// four per iteration in AVX2 lanes (the same IEEE operations, so the same bits).
#include <algorithm>
#include <cmath>
#include <limits>

#include "speleo/occupancy/detail/batched_walk.hpp"
#include "speleo/occupancy/ray_traversal.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define SPELEO_PREPARE_HAS_AVX2_KERNEL 1
#else
#define SPELEO_PREPARE_HAS_AVX2_KERNEL 0
#endif

namespace speleo::occupancy::detail {
namespace {

void prepare_one(const OriginTerms& o, const float d[3], std::uint32_t end_index, PreparedRay& r) {
  const float norm_sq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  const float length = static_cast<float>(std::sqrt(static_cast<double>(norm_sq)));
  for (int i = 0; i < 3; ++i) {
    const float di = d[i] / length;
    if (di > 0.0f) {
      r.t_max[i] = o.up[i] / static_cast<double>(di);
      r.t_delta[i] = o.resolution / std::fabs(di);
      r.index_step[i] = o.stride[i];
    } else if (di < 0.0f) {
      r.t_max[i] = o.down[i] / static_cast<double>(di);
      r.t_delta[i] = o.resolution / std::fabs(di);
      r.index_step[i] = -o.stride[i];
    } else {
      r.t_max[i] = r.t_delta[i] = std::numeric_limits<double>::max();
      r.index_step[i] = 0;
    }
  }
  r.index = o.index;
  r.end_index = end_index;
  r.length = length;
}

void prepare_scalar(const OriginTerms& o, const StagedRays& rays, PreparedRay* out) {
  for (std::size_t n = 0; n < rays.count; ++n) {
    const float d[3] = {rays.d[0][n], rays.d[1][n], rays.d[2][n]};
    prepare_one(o, d, rays.end_index[n], out[n]);
  }
}

#if SPELEO_PREPARE_HAS_AVX2_KERNEL

static_assert(sizeof(PreparedRay) == 12 * sizeof(double), "PreparedRay is written as three quads of doubles");

/// Rows of the 4x4 matrix whose columns are @p c0 .. @p c3, stored at @p row[0..3] + @p at.
__attribute__((target("avx2"))) inline void store_transposed(__m256d c0, __m256d c1, __m256d c2, __m256d c3,
                                                             double* const row[4], int at) {
  const __m256d a = _mm256_unpacklo_pd(c0, c1), b = _mm256_unpackhi_pd(c0, c1);
  const __m256d c = _mm256_unpacklo_pd(c2, c3), d = _mm256_unpackhi_pd(c2, c3);
  _mm256_storeu_pd(row[0] + at, _mm256_permute2f128_pd(a, c, 0x20));
  _mm256_storeu_pd(row[1] + at, _mm256_permute2f128_pd(b, d, 0x20));
  _mm256_storeu_pd(row[2] + at, _mm256_permute2f128_pd(a, c, 0x31));
  _mm256_storeu_pd(row[3] + at, _mm256_permute2f128_pd(b, d, 0x31));
}

/// One axis of four rays: t_max, t_delta and the index step from the direction component @p di.
struct AxisTerms {
  __m256d t_max, t_delta, step;
};

__attribute__((target("avx2"))) inline AxisTerms axis_terms(const OriginTerms& o, int i, __m128 di_f) {
  const __m256d di = _mm256_cvtps_pd(di_f);
  const __m256d zero = _mm256_setzero_pd();
  const __m256d pos = _mm256_cmp_pd(di, zero, _CMP_GT_OQ), neg = _mm256_cmp_pd(di, zero, _CMP_LT_OQ);
  const __m256d moving = _mm256_or_pd(pos, neg);
  const __m256d none = _mm256_set1_pd(std::numeric_limits<double>::max());
  const __m256d border = _mm256_blendv_pd(_mm256_set1_pd(o.down[i]), _mm256_set1_pd(o.up[i]), pos);
  const __m256d abs = _mm256_andnot_pd(_mm256_set1_pd(-0.0), di);
  const __m256d stride = _mm256_castsi256_pd(_mm256_set1_epi64x(o.stride[i]));
  const __m256d minus_stride = _mm256_castsi256_pd(_mm256_set1_epi64x(-o.stride[i]));
  AxisTerms t;
  t.t_max = _mm256_blendv_pd(none, _mm256_div_pd(border, di), moving);
  t.t_delta = _mm256_blendv_pd(none, _mm256_div_pd(_mm256_set1_pd(o.resolution), abs), moving);
  t.step = _mm256_or_pd(_mm256_and_pd(pos, stride), _mm256_and_pd(neg, minus_stride));  // int64 bits
  return t;
}

/// Four rays: d[axis][0..3] and end[0..3] in, out[0..3] set.
__attribute__((target("avx2"))) inline void prepare_four(const OriginTerms& o, const float* const d[3],
                                                         const std::uint32_t* end,
                                                         PreparedRay* const out[4]) {
  const __m128 x = _mm_loadu_ps(d[0]), y = _mm_loadu_ps(d[1]), z = _mm_loadu_ps(d[2]);
  const __m128 norm_sq = _mm_add_ps(_mm_add_ps(_mm_mul_ps(x, x), _mm_mul_ps(y, y)), _mm_mul_ps(z, z));
  const __m128 length = _mm256_cvtpd_ps(_mm256_sqrt_pd(_mm256_cvtps_pd(norm_sq)));
  const AxisTerms a0 = axis_terms(o, 0, _mm_div_ps(x, length));
  const AxisTerms a1 = axis_terms(o, 1, _mm_div_ps(y, length));
  const AxisTerms a2 = axis_terms(o, 2, _mm_div_ps(z, length));
  const __m256d end_index =
      _mm256_castsi256_pd(_mm256_cvtepu32_epi64(_mm_loadu_si128(reinterpret_cast<const __m128i*>(end))));
  const __m256d origin_index = _mm256_castsi256_pd(_mm256_set1_epi64x(o.index));
  // The int64 fields travel as their bits.
  double* const row[4] = {&out[0]->t_max[0], &out[1]->t_max[0], &out[2]->t_max[0], &out[3]->t_max[0]};
  store_transposed(a0.t_max, a1.t_max, a2.t_max, a0.t_delta, row, 0);
  store_transposed(a1.t_delta, a2.t_delta, a0.step, a1.step, row, 4);
  store_transposed(a2.step, origin_index, end_index, _mm256_cvtps_pd(length), row, 8);
}

__attribute__((target("avx2"))) void prepare_avx2(const OriginTerms& o, const StagedRays& rays,
                                                  PreparedRay* out) {
  std::size_t n = 0;
  for (; n + 4 <= rays.count; n += 4) {
    const float* const d[3] = {rays.d[0] + n, rays.d[1] + n, rays.d[2] + n};
    PreparedRay* const r[4] = {out + n, out + n + 1, out + n + 2, out + n + 3};
    prepare_four(o, d, rays.end_index + n, r);
  }
  const StagedRays tail = {{rays.d[0] + n, rays.d[1] + n, rays.d[2] + n}, rays.end_index + n, rays.count - n};
  prepare_scalar(o, tail, out + n);
}

/// Four points' axis @p i: key, cell, whether all is in range and the cell inside (1 <= cell <= dims - 2),
/// and the distance to the origin's cell.
struct AxisCells {
  __m128i cell, distance;
  __m256d ok;
};

__attribute__((target("avx2"))) inline AxisCells axis_cells(const StageGeometry& g, int i, __m128 p) {
  const __m256d v = _mm256_mul_pd(_mm256_set1_pd(g.inverse_resolution),
                                  _mm256_sub_pd(_mm256_cvtps_pd(p), _mm256_set1_pd(g.anchor[i])));
  const __m256d key = _mm256_round_pd(v, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
  const __m256d abs = _mm256_andnot_pd(_mm256_set1_pd(-0.0), v);
  const __m256d limit = _mm256_set1_pd(kMaxLatticeKey);
  AxisCells c;
  c.ok =
      _mm256_and_pd(_mm256_cmp_pd(abs, _mm256_set1_pd(2147483648.0), _CMP_LT_OQ),
                    _mm256_and_pd(_mm256_cmp_pd(key, limit, _CMP_LE_OQ),
                                  _mm256_cmp_pd(key, _mm256_sub_pd(_mm256_setzero_pd(), limit), _CMP_GE_OQ)));
  c.cell = _mm_sub_epi32(_mm256_cvttpd_epi32(key), _mm_set1_epi32(static_cast<int>(g.offset[i])));
  // 1 <= cell <= dims - 2 as signed int32 (dims < 2^31; cells beyond read as negative).
  const __m128i below = _mm_sub_epi32(c.cell, _mm_set1_epi32(1));
  const __m128i inside =
      _mm_and_si128(_mm_cmpgt_epi32(below, _mm_set1_epi32(-1)),
                    _mm_cmpgt_epi32(_mm_set1_epi32(static_cast<int>(g.dims[i] - 2)), below));
  c.ok = _mm256_and_pd(c.ok, _mm256_castsi256_pd(_mm256_cvtepi32_epi64(inside)));
  c.distance = _mm_abs_epi32(_mm_sub_epi32(c.cell, _mm_set1_epi32(static_cast<int>(g.origin_cell[i]))));
  return c;
}

/// Four points at @p p (x, y, z each); false, writing nothing, unless all four are simple.
__attribute__((target("avx2"))) inline bool stage_four(const StageGeometry& g, const float* p, StageTarget& t,
                                                       std::size_t at, __m128i lo[3], __m128i hi[3]) {
  const __m128 axis[3] = {_mm_setr_ps(p[0], p[3], p[6], p[9]), _mm_setr_ps(p[1], p[4], p[7], p[10]),
                          _mm_setr_ps(p[2], p[5], p[8], p[11])};
  const AxisCells c[3] = {axis_cells(g, 0, axis[0]), axis_cells(g, 1, axis[1]), axis_cells(g, 2, axis[2])};
  const __m128i steps = _mm_add_epi32(_mm_add_epi32(c[0].distance, c[1].distance), c[2].distance);
  const int ok = _mm256_movemask_pd(_mm256_and_pd(_mm256_and_pd(c[0].ok, c[1].ok), c[2].ok));
  if (ok != 0xf || _mm_movemask_epi8(_mm_cmpeq_epi32(steps, _mm_setzero_si128())) != 0) return false;
  const __m128i end = _mm_add_epi32(
      c[0].cell,
      _mm_mullo_epi32(
          _mm_set1_epi32(static_cast<int>(g.dims[0])),
          _mm_add_epi32(c[1].cell, _mm_mullo_epi32(_mm_set1_epi32(static_cast<int>(g.dims[1])), c[2].cell))));
  for (int i = 0; i < 3; ++i) {
    _mm_storeu_ps(t.d[i] + at, _mm_sub_ps(axis[i], _mm_set1_ps(g.origin[i])));
    lo[i] = _mm_min_epu32(lo[i], c[i].cell);
    hi[i] = _mm_max_epu32(hi[i], c[i].cell);
  }
  _mm_storeu_si128(reinterpret_cast<__m128i*>(t.end_index + at), end);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(t.hits + at), end);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(t.steps + at), steps);
  return true;
}

__attribute__((target("avx2"))) std::size_t stage_avx2(const StageGeometry& g, const float* points,
                                                       std::size_t count, StageTarget& t) {
  __m128i lo[3], hi[3];
  for (int i = 0; i < 3; ++i) {
    lo[i] = _mm_set1_epi32(static_cast<int>(t.lo[i]));
    hi[i] = _mm_set1_epi32(static_cast<int>(t.hi[i]));
  }
  std::size_t n = 0;
  while (n + 4 <= count && stage_four(g, points + 3 * n, t, n, lo, hi)) n += 4;
  for (int i = 0; i < 3; ++i) {
    alignas(16) std::uint32_t l[4], h[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(l), lo[i]);
    _mm_store_si128(reinterpret_cast<__m128i*>(h), hi[i]);
    t.lo[i] = std::min(std::min(l[0], l[1]), std::min(l[2], l[3]));
    t.hi[i] = std::max(std::max(h[0], h[1]), std::max(h[2], h[3]));
  }
  return n;
}

#endif

}  // namespace

std::size_t stage_simple_points(const StageGeometry& geometry, const float* points, std::size_t count,
                                StageTarget& target, WalkKernel kernel) {
#if SPELEO_PREPARE_HAS_AVX2_KERNEL
  if (resolve_kernel(kernel) == WalkKernel::avx2) return stage_avx2(geometry, points, count, target);
#else
  (void)geometry, (void)points, (void)count, (void)target, (void)kernel;
#endif
  return 0;
}

void prepare_rays(const OriginTerms& origin, const StagedRays& rays, PreparedRay* out, WalkKernel kernel) {
  switch (resolve_kernel(kernel)) {
#if SPELEO_PREPARE_HAS_AVX2_KERNEL
    case WalkKernel::avx2:
      prepare_avx2(origin, rays, out);
      return;
#endif
    default:
      prepare_scalar(origin, rays, out);
      return;
  }
}

}  // namespace speleo::occupancy::detail
