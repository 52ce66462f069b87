#include "speleo/gmm/detail/em_estep.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "speleo/gmm/detail/hot_clones.hpp"

namespace speleo::gmm::detail {
namespace {

/// Row stride of the score matrices: the largest block (256 cells) padded to whole SIMD lanes.
constexpr std::size_t kChunk = 264;

/// e^x for x in [-87, 0], relative error below 3e-6; written so that loops around it vectorise.
inline float exp_nonpositive(float x) {
  x = std::max(x, -87.0f);
  const float t = x * 1.44269504088896341f;
  const float rounded = (t + 12582912.0f) - 12582912.0f;  // round to nearest without a library call
  const float f = (t - rounded) * 0.693147180559945f;     // e^f with |f| <= ln2 / 2
  const float p = 1.0f + f * (1.0f + f * (0.5f + f * (1.0f / 6 + f * (1.0f / 24 + f * (1.0f / 120)))));
  const auto exponent = static_cast<std::int32_t>(rounded);
  return std::bit_cast<float>(std::bit_cast<std::int32_t>(p) + exponent * (1 << 23));
}

/// ln x for finite x >= 1, absolute error below 2e-6 (x = 2^e m, ln m = 2 atanh((m-1)/(m+1)));
/// written so that loops around it vectorise.
inline float log_at_least_one(float x) {
  const auto bits = std::bit_cast<std::int32_t>(x);
  const auto e = static_cast<float>((bits >> 23) - 127);
  const float m = std::bit_cast<float>((bits & 0x007fffff) | 0x3f800000);  // [1, 2)
  const float t = (m - 1.0f) / (m + 1.0f);                                 // [0, 1/3)
  const float t2 = t * t;
  const float atanh2 = t * (2.0f + t2 * (2.0f / 3 + t2 * (2.0f / 5 + t2 * (2.0f / 7 + t2 * (2.0f / 9)))));
  return e * 0.693147180559945f + atanh2;
}

/// A block of cells in contiguous arrays.
struct Block {
  const float *x, *y, *z, *sxx, *sxy, *sxz, *syy, *syz, *szz, *n;
  std::size_t count;
};

struct BlockOut {
  double log_likelihood = 0.0;
  float worst = std::numeric_limits<float>::infinity();
  std::size_t worst_local = 0;
};

/// Scores, responsibilities and moment sums of one block against its candidate components.
SPELEO_HOT_CLONES BlockOut process_block(const Block& b, const ComponentsSoa& cs, const std::uint32_t* cand,
                                         std::size_t nc, float truncation, float* __restrict scores,
                                         float* __restrict resp, float* __restrict best,
                                         float* __restrict best_slot, float* __restrict sum,
                                         std::uint8_t* __restrict live, MomentSums& sums) {
  const std::size_t m = b.count;
  const float* __restrict x = b.x;
  const float* __restrict y = b.y;
  const float* __restrict z = b.z;
  const float* __restrict cxx = b.sxx;
  const float* __restrict cxy = b.sxy;
  const float* __restrict cxz = b.sxz;
  const float* __restrict cyy = b.syy;
  const float* __restrict cyz = b.syz;
  const float* __restrict czz = b.szz;
  for (std::size_t c = 0; c < m; ++c) best[c] = -std::numeric_limits<float>::infinity(), best_slot[c] = 0.0f;
  for (std::size_t a = 0; a < nc; ++a) {
    const std::uint32_t k = cand[a];
    const float mx = cs.mx[k], my = cs.my[k], mz = cs.mz[k];
    const float l00 = cs.l00[k], l10 = cs.l10[k], l11 = cs.l11[k], l20 = cs.l20[k], l21 = cs.l21[k],
                l22 = cs.l22[k];
    const float p00 = cs.p00[k], p11 = cs.p11[k], p22 = cs.p22[k];
    const float p01 = 2.0f * cs.p01[k], p02 = 2.0f * cs.p02[k], p12 = 2.0f * cs.p12[k];
    const float ck = cs.c[k];
    const auto slot = static_cast<float>(a);
    float* __restrict row = scores + a * kChunk;
#pragma omp simd
    for (std::size_t c = 0; c < m; ++c) {
      const float dx = x[c] - mx, dy = y[c] - my, dz = z[c] - mz;
      const float z0 = l00 * dx;
      const float z1 = l10 * dx + l11 * dy;
      const float z2 = l20 * dx + l21 * dy + l22 * dz;
      const float trace =
          p00 * cxx[c] + p11 * cyy[c] + p22 * czz[c] + p01 * cxy[c] + p02 * cxz[c] + p12 * cyz[c];
      const float v = ck - 0.5f * (z0 * z0 + z1 * z1 + z2 * z2 + trace);
      row[c] = v;
      // Written as arithmetic, not as `x = cond ? new : x`: GCC turns that form into a masked store
      // behind a branch on the mask (mispredicted about half the time), which costs more than the loop.
      const float old = best[c], old_slot = best_slot[c];  // slots as floats: one select type
      best[c] = std::max(v, old);
      best_slot[c] = old_slot + (v > old ? slot - old_slot : 0.0f);
    }
  }
  for (std::size_t c = 0; c < m; ++c) sum[c] = 0.0f;
  const float cut = -truncation;
  for (std::size_t a = 0; a < nc; ++a) {
    const float* __restrict row = scores + a * kChunk;
    float* __restrict rrow = resp + a * kChunk;
    float any = 0.0f;
#pragma omp simd reduction(max : any)
    for (std::size_t c = 0; c < m; ++c) {
      const float d = row[c] - best[c];
      const float e = exp_nonpositive(d);  // unconditional, so the select below vectorises
      const float r = d > cut ? e : 0.0f;
      rrow[c] = r;
      sum[c] += r;
      any = std::max(any, r);
    }
    live[a] = any > 0.0f;  // a candidate truncated away in every cell of the block adds nothing
  }
  BlockOut out;
  const float* __restrict n = b.n;
  double ll = 0.0;
  float worst = std::numeric_limits<float>::infinity();
#pragma omp simd reduction(+ : ll) reduction(min : worst)
  for (std::size_t c = 0; c < m; ++c) {
    const float cell_ll = best[c] + log_at_least_one(sum[c]);  // sum >= 1: the best term is e^0
    ll += static_cast<double>(n[c] * cell_ll);
    worst = std::min(worst, cell_ll);
    best[c] = cell_ll;       // from here on: the cell's log-likelihood per point
    sum[c] = n[c] / sum[c];  // and the cell's weight per unit responsibility
  }
  out.log_likelihood = ll;
  out.worst = worst;
  for (std::size_t c = 0; c < m; ++c) {
    if (best[c] == worst) {
      out.worst_local = c;
      break;
    }
  }
  for (std::size_t a = 0; a < nc; ++a) {
    if (!live[a]) continue;
    const std::uint32_t k = cand[a];
    const float mx = cs.mx[k], my = cs.my[k], mz = cs.mz[k];
    const float* __restrict rrow = resp + a * kChunk;
    float sn = 0, sdx = 0, sdy = 0, sdz = 0, sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, szz = 0;
#pragma omp simd reduction(+ : sn, sdx, sdy, sdz, sxx, sxy, sxz, syy, syz, szz)
    for (std::size_t c = 0; c < m; ++c) {
      const float r = rrow[c] * sum[c];
      const float dx = x[c] - mx, dy = y[c] - my, dz = z[c] - mz;
      const float rx = r * dx, ry = r * dy, rz = r * dz;
      sn += r;
      sdx += rx, sdy += ry, sdz += rz;
      sxx += rx * dx + r * cxx[c], sxy += rx * dy + r * cxy[c], sxz += rx * dz + r * cxz[c];
      syy += ry * dy + r * cyy[c], syz += ry * dz + r * cyz[c], szz += rz * dz + r * czz[c];
    }
    sums.n[k] += sn, sums.dx[k] += sdx, sums.dy[k] += sdy, sums.dz[k] += sdz;
    sums.xx[k] += sxx, sums.xy[k] += sxy, sums.xz[k] += sxz, sums.yy[k] += syy, sums.yz[k] += syz;
    sums.zz[k] += szz;
  }
  return out;
}

/// flags[j] = 1 when component j's reach box overlaps the box [lo, hi], else 0.
SPELEO_HOT_CLONES void within_reach(const ComponentsSoa& cs, const float* lo, const float* hi,
                                    std::uint8_t* __restrict flags) {
  const std::size_t kn = cs.size();
  const float* __restrict lx = cs.lo_x.data();
  const float* __restrict ly = cs.lo_y.data();
  const float* __restrict lz = cs.lo_z.data();
  const float* __restrict hx = cs.hi_x.data();
  const float* __restrict hy = cs.hi_y.data();
  const float* __restrict hz = cs.hi_z.data();
  const float bx0 = lo[0], by0 = lo[1], bz0 = lo[2], bx1 = hi[0], by1 = hi[1], bz1 = hi[2];
#pragma omp simd
  for (std::size_t j = 0; j < kn; ++j) {
    const bool overlap =
        (lx[j] <= bx1) & (hx[j] >= bx0) & (ly[j] <= by1) & (hy[j] >= by0) & (lz[j] <= bz1) & (hz[j] >= bz0);
    flags[j] = overlap ? 1 : 0;
  }
}

}  // namespace

void ComponentsSoa::assign(const std::vector<Gaussian>& comps, float reach_sigmas) {
  const std::size_t k = comps.size();
  for (auto* v : {&mx,  &my,  &mz,  &l00, &l10, &l11,  &l20,  &l21,  &l22,  &p00,  &p01,
                  &p02, &p11, &p12, &p22, &c,   &lo_x, &lo_y, &lo_z, &hi_x, &hi_y, &hi_z}) {
    v->resize(k);
  }
  for (std::size_t i = 0; i < k; ++i) {
    const GaussianEvaluator e(comps[i]);
    const Eigen::Matrix3d p = e.inv_chol.transpose() * e.inv_chol;
    mx[i] = static_cast<float>(e.mean.x()), my[i] = static_cast<float>(e.mean.y());
    mz[i] = static_cast<float>(e.mean.z());
    l00[i] = static_cast<float>(e.inv_chol(0, 0)), l10[i] = static_cast<float>(e.inv_chol(1, 0));
    l11[i] = static_cast<float>(e.inv_chol(1, 1)), l20[i] = static_cast<float>(e.inv_chol(2, 0));
    l21[i] = static_cast<float>(e.inv_chol(2, 1)), l22[i] = static_cast<float>(e.inv_chol(2, 2));
    p00[i] = static_cast<float>(p(0, 0)), p01[i] = static_cast<float>(p(0, 1)),
    p02[i] = static_cast<float>(p(0, 2));
    p11[i] = static_cast<float>(p(1, 1)), p12[i] = static_cast<float>(p(1, 2)),
    p22[i] = static_cast<float>(p(2, 2));
    c[i] = static_cast<float>(e.log_norm);
    const Eigen::Vector3f half = reach_sigmas * comps[i].cov.diagonal().cwiseSqrt();
    lo_x[i] = mx[i] - half.x(), lo_y[i] = my[i] - half.y(), lo_z[i] = mz[i] - half.z();
    hi_x[i] = mx[i] + half.x(), hi_y[i] = my[i] + half.y(), hi_z[i] = mz[i] + half.z();
  }
}

void MomentSums::reset(std::size_t k) {
  for (auto* v : {&n, &dx, &dy, &dz, &xx, &xy, &xz, &yy, &yz, &zz}) v->assign(k, 0.0);
}

void GroupedEStep::lay_out(const PointCells& cells) {
  const std::size_t cn = cells.size();
  if (best_.size() != cn) throw std::logic_error("GroupedEStep: assignment does not match the cells");
  // Counting sort of the cells by their assigned component, then one copy into that order.
  std::uint32_t groups = 0;
  for (const std::uint32_t b : best_) groups = std::max(groups, b + 1);
  std::vector<std::uint32_t> start(groups + 1, 0);
  for (const std::uint32_t b : best_) ++start[b + 1];
  for (std::uint32_t g = 0; g < groups; ++g) start[g + 1] += start[g];
  std::vector<std::uint32_t> by_group(cn);
  {
    std::vector<std::uint32_t> cursor(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < cn; ++i) by_group[cursor[best_[i]]++] = static_cast<std::uint32_t>(i);
  }
  // Blocks: each group split into equal parts of at most block_cells_ cells, each padded to a whole
  // number of SIMD lanes with copies of its last cell that hold no points (n = 0: they add nothing to
  // the likelihood or the sums, and the vector loops need no scalar tail).
  blocks_.clear();
  groups_.clear();
  order_.clear();
  for (std::uint32_t g = 0; g < groups; ++g) {
    const std::size_t n = start[g + 1] - start[g];
    const std::size_t parts = (n + block_cells_ - 1) / block_cells_;
    if (parts > 0) groups_.emplace_back();
    for (std::size_t p = 0; p < parts; ++p) {
      const std::size_t a = start[g] + n * p / parts, b = start[g] + n * (p + 1) / parts;
      BlockSpan span;
      span.begin = static_cast<std::uint32_t>(order_.size());
      order_.insert(order_.end(), by_group.begin() + static_cast<std::ptrdiff_t>(a),
                    by_group.begin() + static_cast<std::ptrdiff_t>(b));
      span.end = static_cast<std::uint32_t>(order_.size());
      while (order_.size() % kLanes != 0) order_.push_back(by_group[b - 1]);
      span.padded_end = static_cast<std::uint32_t>(order_.size());
      span.group = static_cast<std::uint32_t>(groups_.size() - 1);
      span.group_first = p == 0;
      blocks_.push_back(span);
    }
  }
  const std::vector<float>* fields[kFields] = {&cells.mx,  &cells.my,  &cells.mz,  &cells.sxx, &cells.sxy,
                                               &cells.sxz, &cells.syy, &cells.syz, &cells.szz, &cells.n};
  for (std::size_t f = 0; f < kFields; ++f) {
    sorted_[f].resize(order_.size());
    for (std::size_t s = 0; s < order_.size(); ++s) sorted_[f][s] = (*fields[f])[order_[s]];
  }
  for (BlockSpan& b : blocks_) {
    for (std::size_t s = b.end; s < b.padded_end; ++s) sorted_[kFields - 1][s] = 0.0f;  // n = 0
    BlockSpan& grp = groups_[b.group];
    for (int a = 0; a < 3; ++a) {
      const std::vector<float>& v = sorted_[a];
      b.lo[a] = *std::min_element(v.begin() + b.begin, v.begin() + b.end);
      b.hi[a] = *std::max_element(v.begin() + b.begin, v.begin() + b.end);
      grp.lo[a] = b.group_first ? b.lo[a] : std::min(grp.lo[a], b.lo[a]);
      grp.hi[a] = b.group_first ? b.hi[a] : std::max(grp.hi[a], b.hi[a]);
    }
  }
  total_points_ = cells.total_points();
  laid_out_ = true;
}

EStepResult GroupedEStep::run(const PointCells& cells, const ComponentsSoa& cs, float truncation,
                              MomentSums& sums) {
  const std::size_t kn = cs.size();
  if (best_.size() != cells.size())
    throw std::logic_error("GroupedEStep: assignment does not match the cells");
  if (!laid_out_) lay_out(cells);
  sums.reset(kn);
  scores_.resize(kn * kChunk);
  resp_.resize(kn * kChunk);
  best_score_.resize(kChunk);
  sum_.resize(kChunk);
  best_slot_.resize(kChunk);
  stamp_.assign(kn, 0);
  reach_.resize(kn);
  live_.resize(kn);
  EStepResult out;
  float worst = std::numeric_limits<float>::infinity();
  std::uint32_t stamp = 0;
  for (std::size_t bi = 0; bi < blocks_.size(); ++bi) {
    const BlockSpan& blk = blocks_[bi];
    if (blk.group_first) {  // the group's candidates: every component within reach of its box
      const BlockSpan& grp = groups_[blk.group];
      within_reach(cs, grp.lo, grp.hi, reach_.data());
      group_candidates_.clear();
      for (std::size_t j = 0; j < kn; ++j) {
        if (reach_[j] != 0) group_candidates_.push_back(static_cast<std::uint32_t>(j));
      }
    }
    const std::size_t s0 = blk.begin, m = blk.end - blk.begin, padded = blk.padded_end - blk.begin;
    // The block's candidates: each cell's previous best (components may have been dropped since:
    // indices past the end are clamped), then the group's candidates within reach of the block's box.
    ++stamp;
    candidates_.clear();
    for (std::size_t s = s0; s < s0 + m; ++s) {
      const std::uint32_t b = std::min<std::uint32_t>(best_[order_[s]], static_cast<std::uint32_t>(kn - 1));
      if (stamp_[b] != stamp) stamp_[b] = stamp, candidates_.push_back(b);
    }
    for (const std::uint32_t j : group_candidates_) {
      if (stamp_[j] != stamp && cs.lo_x[j] <= blk.hi[0] && cs.hi_x[j] >= blk.lo[0] &&
          cs.lo_y[j] <= blk.hi[1] && cs.hi_y[j] >= blk.lo[1] && cs.lo_z[j] <= blk.hi[2] &&
          cs.hi_z[j] >= blk.lo[2]) {
        stamp_[j] = stamp, candidates_.push_back(j);
      }
    }
    const Block b{sorted_[0].data() + s0,
                  sorted_[1].data() + s0,
                  sorted_[2].data() + s0,
                  sorted_[3].data() + s0,
                  sorted_[4].data() + s0,
                  sorted_[5].data() + s0,
                  sorted_[6].data() + s0,
                  sorted_[7].data() + s0,
                  sorted_[8].data() + s0,
                  sorted_[9].data() + s0,
                  padded};
    const BlockOut r =
        process_block(b, cs, candidates_.data(), candidates_.size(), truncation, scores_.data(), resp_.data(),
                      best_score_.data(), best_slot_.data(), sum_.data(), live_.data(), sums);
    out.log_likelihood += r.log_likelihood;
    out.pairs += m * candidates_.size();
    if (r.worst < worst) worst = r.worst, out.worst_cell = order_[s0 + r.worst_local];
    for (std::size_t c = 0; c < m; ++c)
      best_[order_[s0 + c]] = candidates_[static_cast<std::size_t>(best_slot_[c])];
  }
  out.log_likelihood /= total_points_;
  return out;
}

}  // namespace speleo::gmm::detail
