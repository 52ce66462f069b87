#include "speleo/gmm/detail/em_estep.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "speleo/gmm/detail/hot_clones.hpp"

namespace speleo::gmm::detail {
namespace {

constexpr std::size_t kChunk = 256;  ///< cells per block: a block's score matrix stays in L1/L2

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

/// A block of cells gathered into contiguous arrays.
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
                                         std::uint32_t* __restrict best_slot, float* __restrict sum,
                                         MomentSums& sums) {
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
  for (std::size_t c = 0; c < m; ++c) best[c] = -std::numeric_limits<float>::infinity(), best_slot[c] = 0;
  for (std::size_t a = 0; a < nc; ++a) {
    const std::uint32_t k = cand[a];
    const float mx = cs.mx[k], my = cs.my[k], mz = cs.mz[k];
    const float l00 = cs.l00[k], l10 = cs.l10[k], l11 = cs.l11[k], l20 = cs.l20[k], l21 = cs.l21[k],
                l22 = cs.l22[k];
    const float p00 = cs.p00[k], p11 = cs.p11[k], p22 = cs.p22[k];
    const float p01 = 2.0f * cs.p01[k], p02 = 2.0f * cs.p02[k], p12 = 2.0f * cs.p12[k];
    const float ck = cs.c[k];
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
      const bool better = v > best[c];
      best[c] = better ? v : best[c];
      best_slot[c] = better ? static_cast<std::uint32_t>(a) : best_slot[c];
    }
  }
  for (std::size_t c = 0; c < m; ++c) sum[c] = 0.0f;
  const float cut = -truncation;
  for (std::size_t a = 0; a < nc; ++a) {
    const float* __restrict row = scores + a * kChunk;
    float* __restrict rrow = resp + a * kChunk;
#pragma omp simd
    for (std::size_t c = 0; c < m; ++c) {
      const float d = row[c] - best[c];
      const float e = exp_nonpositive(d);  // unconditional, so the select below vectorises
      const float r = d > cut ? e : 0.0f;
      rrow[c] = r;
      sum[c] += r;
    }
  }
  BlockOut out;
  for (std::size_t c = 0; c < m; ++c) {
    const float cell_ll = best[c] + std::log(sum[c]);
    out.log_likelihood += static_cast<double>(b.n[c]) * cell_ll;
    if (cell_ll < out.worst) out.worst = cell_ll, out.worst_local = c;
    sum[c] = b.n[c] / sum[c];  // from here on: the cell's weight per unit responsibility
  }
  for (std::size_t a = 0; a < nc; ++a) {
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

EStepResult GroupedEStep::run(const PointCells& cells, const ComponentsSoa& cs, float truncation,
                              MomentSums& sums) {
  const std::size_t kn = cs.size();
  const std::size_t cn = cells.size();
  if (best_.size() != cn) throw std::logic_error("GroupedEStep: assignment does not match the cells");
  sums.reset(kn);
  // Group the cells by their best component (counting sort).
  group_start_.assign(kn + 1, 0);
  for (std::uint32_t& b : best_) {
    b = std::min<std::uint32_t>(b, static_cast<std::uint32_t>(kn - 1));  // components may have been dropped
    ++group_start_[b + 1];
  }
  for (std::size_t g = 0; g < kn; ++g) group_start_[g + 1] += group_start_[g];
  order_.resize(cn);
  {
    std::vector<std::uint32_t> cursor(group_start_.begin(), group_start_.end() - 1);
    for (std::size_t i = 0; i < cn; ++i) order_[cursor[best_[i]]++] = static_cast<std::uint32_t>(i);
  }
  block_.resize(10 * kChunk);
  scores_.resize(kn * kChunk);
  resp_.resize(kn * kChunk);
  best_score_.resize(kChunk);
  sum_.resize(kChunk);
  best_slot_.resize(kChunk);
  const std::vector<const std::vector<float>*> fields = {&cells.mx,  &cells.my,  &cells.mz,  &cells.sxx,
                                                         &cells.sxy, &cells.sxz, &cells.syy, &cells.syz,
                                                         &cells.szz, &cells.n};
  EStepResult out;
  float worst = std::numeric_limits<float>::infinity();
  for (std::size_t g = 0; g < kn; ++g) {
    const std::size_t begin = group_start_[g], end = group_start_[g + 1];
    if (begin == end) continue;
    float lo[3] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                   std::numeric_limits<float>::infinity()};
    float hi[3] = {-lo[0], -lo[1], -lo[2]};
    for (std::size_t s = begin; s < end; ++s) {
      const std::uint32_t i = order_[s];
      lo[0] = std::min(lo[0], cells.mx[i]), hi[0] = std::max(hi[0], cells.mx[i]);
      lo[1] = std::min(lo[1], cells.my[i]), hi[1] = std::max(hi[1], cells.my[i]);
      lo[2] = std::min(lo[2], cells.mz[i]), hi[2] = std::max(hi[2], cells.mz[i]);
    }
    candidates_.clear();
    candidates_.push_back(static_cast<std::uint32_t>(g));
    for (std::size_t j = 0; j < kn; ++j) {
      if (j != g && cs.lo_x[j] <= hi[0] && cs.hi_x[j] >= lo[0] && cs.lo_y[j] <= hi[1] &&
          cs.hi_y[j] >= lo[1] && cs.lo_z[j] <= hi[2] && cs.hi_z[j] >= lo[2]) {
        candidates_.push_back(static_cast<std::uint32_t>(j));
      }
    }
    for (std::size_t s0 = begin; s0 < end; s0 += kChunk) {
      const std::size_t m = std::min(kChunk, end - s0);
      for (std::size_t f = 0; f < fields.size(); ++f) {
        float* dst = block_.data() + f * kChunk;
        const std::vector<float>& src = *fields[f];
        for (std::size_t c = 0; c < m; ++c) dst[c] = src[order_[s0 + c]];
      }
      const float* bp = block_.data();
      const Block b{bp,
                    bp + kChunk,
                    bp + 2 * kChunk,
                    bp + 3 * kChunk,
                    bp + 4 * kChunk,
                    bp + 5 * kChunk,
                    bp + 6 * kChunk,
                    bp + 7 * kChunk,
                    bp + 8 * kChunk,
                    bp + 9 * kChunk,
                    m};
      const BlockOut r =
          process_block(b, cs, candidates_.data(), candidates_.size(), truncation, scores_.data(),
                        resp_.data(), best_score_.data(), best_slot_.data(), sum_.data(), sums);
      out.log_likelihood += r.log_likelihood;
      out.pairs += m * candidates_.size();
      if (r.worst < worst) worst = r.worst, out.worst_cell = order_[s0 + r.worst_local];
      for (std::size_t c = 0; c < m; ++c) best_[order_[s0 + c]] = candidates_[best_slot_[c]];
    }
  }
  out.log_likelihood /= cells.total_points();
  return out;
}

}  // namespace speleo::gmm::detail
