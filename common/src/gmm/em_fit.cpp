#include "speleo/gmm/em_fit.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Cholesky>

#include "speleo/gmm/detail/em_common.hpp"
#include "speleo/gmm/detail/point_cells.hpp"

// The E-step is compiled twice: for Haswell-class CPUs (AVX2 + FMA) and for the baseline, and the
// loader picks one at start-up, so one binary is fast on new CPUs and still runs on old ones.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define SPELEO_HOT_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define SPELEO_HOT_CLONES
#endif

namespace speleo::gmm {
namespace {

using detail::PointCells;

/// Components in evaluation form, one array per parameter so loops over K vectorise.
/// log(pi N(x)) = c - 0.5 |L^-1 (x - mu)|^2, L^-1 lower triangular; P = Sigma^-1 for the cell term.
struct ComponentsSoa {
  std::vector<float> mx, my, mz, l00, l10, l11, l20, l21, l22, p00, p01, p02, p11, p12, p22, c;

  void resize(std::size_t k) {
    for (auto* v :
         {&mx, &my, &mz, &l00, &l10, &l11, &l20, &l21, &l22, &p00, &p01, &p02, &p11, &p12, &p22, &c}) {
      v->assign(k, 0.0f);
    }
  }
  [[nodiscard]] std::size_t size() const { return mx.size(); }
  void set(std::size_t k, const Gaussian& g) {
    const GaussianEvaluator e(g);
    const Eigen::Matrix3d p = e.inv_chol.transpose() * e.inv_chol;
    mx[k] = static_cast<float>(e.mean.x()), my[k] = static_cast<float>(e.mean.y());
    mz[k] = static_cast<float>(e.mean.z());
    l00[k] = static_cast<float>(e.inv_chol(0, 0)), l10[k] = static_cast<float>(e.inv_chol(1, 0));
    l11[k] = static_cast<float>(e.inv_chol(1, 1)), l20[k] = static_cast<float>(e.inv_chol(2, 0));
    l21[k] = static_cast<float>(e.inv_chol(2, 1)), l22[k] = static_cast<float>(e.inv_chol(2, 2));
    p00[k] = static_cast<float>(p(0, 0)), p01[k] = static_cast<float>(p(0, 1)),
    p02[k] = static_cast<float>(p(0, 2));
    p11[k] = static_cast<float>(p(1, 1)), p12[k] = static_cast<float>(p(1, 2)),
    p22[k] = static_cast<float>(p(2, 2));
    c[k] = static_cast<float>(e.log_norm);
  }
};

/// Per-iteration sums of the M-step, relative to each component's current mean (no cancellation).
struct Accumulators {
  std::vector<float> n, dx, dy, dz, xx, xy, xz, yy, yz, zz;
  void reset(std::size_t k) {
    for (auto* v : {&n, &dx, &dy, &dz, &xx, &xy, &xz, &yy, &yz, &zz}) v->assign(k, 0.0f);
  }
};

/// e^x for x in [-87, 0], relative error below 3e-6; written so that the loop around it vectorises.
inline float exp_nonpositive(float x) {
  x = std::max(x, -87.0f);
  const float t = x * 1.44269504088896341f;
  const float rounded = (t + 12582912.0f) - 12582912.0f;  // round to nearest without a library call
  const float f = (t - rounded) * 0.693147180559945f;     // e^f with |f| <= ln2 / 2
  const float p = 1.0f + f * (1.0f + f * (0.5f + f * (1.0f / 6 + f * (1.0f / 24 + f * (1.0f / 120)))));
  const auto exponent = static_cast<std::int32_t>(rounded);
  return std::bit_cast<float>(std::bit_cast<std::int32_t>(p) + exponent * (1 << 23));
}

struct EStepResult {
  double log_likelihood = 0.0;  ///< mean over points (lower bound when cells hold several points)
  std::size_t worst_cell = 0;
};

/// Truncated E-step over all cells and accumulation of the M-step's sums.
SPELEO_HOT_CLONES EStepResult expectation(const PointCells& cells, const ComponentsSoa& cs, float truncation,
                                          Accumulators& acc, std::vector<float>& score_buf,
                                          std::vector<float>& resp_buf) {
  const std::size_t kn = cs.size();
  acc.reset(kn);
  score_buf.resize(kn);
  resp_buf.resize(kn);
  // Restrict-qualified views: the arrays never overlap, and saying so lets every loop vectorise.
  const float* __restrict mx = cs.mx.data();
  const float* __restrict my = cs.my.data();
  const float* __restrict mz = cs.mz.data();
  const float* __restrict l00 = cs.l00.data();
  const float* __restrict l10 = cs.l10.data();
  const float* __restrict l11 = cs.l11.data();
  const float* __restrict l20 = cs.l20.data();
  const float* __restrict l21 = cs.l21.data();
  const float* __restrict l22 = cs.l22.data();
  const float* __restrict p00 = cs.p00.data();
  const float* __restrict p01 = cs.p01.data();
  const float* __restrict p02 = cs.p02.data();
  const float* __restrict p11 = cs.p11.data();
  const float* __restrict p12 = cs.p12.data();
  const float* __restrict p22 = cs.p22.data();
  const float* __restrict cc = cs.c.data();
  float* __restrict score = score_buf.data();
  float* __restrict resp = resp_buf.data();
  float* __restrict an = acc.n.data();
  float* __restrict adx = acc.dx.data();
  float* __restrict ady = acc.dy.data();
  float* __restrict adz = acc.dz.data();
  float* __restrict axx = acc.xx.data();
  float* __restrict axy = acc.xy.data();
  float* __restrict axz = acc.xz.data();
  float* __restrict ayy = acc.yy.data();
  float* __restrict ayz = acc.yz.data();
  float* __restrict azz = acc.zz.data();
  EStepResult out;
  float worst = std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const float x = cells.mx[i], y = cells.my[i], z = cells.mz[i];
    const float sxx = cells.sxx[i], sxy = cells.sxy[i], sxz = cells.sxz[i];
    const float syy = cells.syy[i], syz = cells.syz[i], szz = cells.szz[i];
    float best = -std::numeric_limits<float>::infinity();
#pragma omp simd reduction(max : best)
    for (std::size_t k = 0; k < kn; ++k) {
      const float dx = x - mx[k], dy = y - my[k], dz = z - mz[k];
      const float z0 = l00[k] * dx;
      const float z1 = l10[k] * dx + l11[k] * dy;
      const float z2 = l20[k] * dx + l21[k] * dy + l22[k] * dz;
      const float trace =
          p00[k] * sxx + p11[k] * syy + p22[k] * szz + 2.0f * (p01[k] * sxy + p02[k] * sxz + p12[k] * syz);
      const float v = cc[k] - 0.5f * (z0 * z0 + z1 * z1 + z2 * z2 + trace);
      score[k] = v;
      best = std::max(best, v);
    }
    const float cut = -truncation;
    float sum = 0.0f;
#pragma omp simd reduction(+ : sum)
    for (std::size_t k = 0; k < kn; ++k) {
      const float d = score[k] - best;
      const float r = d > cut ? exp_nonpositive(d) : 0.0f;
      resp[k] = r;
      sum += r;
    }
    const float cell_ll = best + std::log(sum);
    out.log_likelihood += static_cast<double>(cells.n[i]) * cell_ll;
    if (cell_ll < worst) worst = cell_ll, out.worst_cell = i;
    const float w = cells.n[i] / sum;
    // Dense, branch-free accumulation: truncated components have r = 0 and add nothing.
#pragma omp simd
    for (std::size_t k = 0; k < kn; ++k) {
      const float r = resp[k] * w;
      const float dx = x - mx[k], dy = y - my[k], dz = z - mz[k];
      const float rx = r * dx, ry = r * dy, rz = r * dz;
      an[k] += r;
      adx[k] += rx, ady[k] += ry, adz[k] += rz;
      axx[k] += rx * dx + r * sxx, axy[k] += rx * dy + r * sxy, axz[k] += rx * dz + r * sxz;
      ayy[k] += ry * dy + r * syy, ayz[k] += ry * dz + r * syz, azz[k] += rz * dz + r * szz;
    }
  }
  out.log_likelihood /= cells.total_points();
  return out;
}

/// M-step for component k from the accumulated sums. False when it collapsed.
bool maximise(const Accumulators& acc, std::size_t k, const Gaussian& old, double total, double reg,
              double min_points, Gaussian& out) {
  const double n = acc.n[k];
  if (!(n >= min_points) || n <= 0.0) return false;
  const Eigen::Vector3d d(acc.dx[k] / n, acc.dy[k] / n, acc.dz[k] / n);
  Eigen::Matrix3d cov;
  cov << acc.xx[k], acc.xy[k], acc.xz[k], acc.xy[k], acc.yy[k], acc.yz[k], acc.xz[k], acc.yz[k], acc.zz[k];
  cov = cov / n - d * d.transpose();
  cov.diagonal().array() += reg;
  if (Eigen::LLT<Eigen::Matrix3d>(cov).info() != Eigen::Success) return false;
  out.weight = static_cast<float>(n / total);
  out.mean = (old.mean.cast<double>() + d).cast<float>();
  out.cov = cov.cast<float>();
  return true;
}

/// Weighted greedy k-means++ on the cells, then weighted Lloyd iterations; hard-assignment Gaussians.
std::vector<Gaussian> seed_components(const PointCells& cells, const EmOptions& opt, std::mt19937_64& rng) {
  std::vector<Eigen::Vector3d> means(cells.size());
  std::vector<double> weights(cells.size());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    means[i] = Eigen::Vector3d(cells.mx[i], cells.my[i], cells.mz[i]);
    weights[i] = cells.n[i];
  }
  std::vector<Eigen::Vector3d> centres =
      detail::weighted_kmeans_plus_plus(means, weights, opt.components, opt.seeding_trials, rng);
  std::vector<detail::Moments> moments;
  for (int it = 0; it <= opt.kmeans_iterations; ++it) {
    moments.assign(centres.size(), detail::Moments{});
    for (std::size_t i = 0; i < cells.size(); ++i) {
      std::size_t best = 0;
      double best_d = std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < centres.size(); ++k) {
        const double d = (means[i] - centres[k]).squaredNorm();
        if (d < best_d) best_d = d, best = k;
      }
      moments[best].add_cell(weights[i], means[i], Eigen::Vector3d(cells.sxx[i], cells.syy[i], cells.szz[i]),
                             Eigen::Vector3d(cells.sxy[i], cells.sxz[i], cells.syz[i]));
    }
    for (std::size_t k = 0; k < centres.size(); ++k) {
      if (moments[k].n > 0.0) centres[k] = moments[k].sum / moments[k].n;
    }
  }
  std::vector<Gaussian> out;
  const double total = cells.total_points();
  for (const auto& m : moments) {
    Gaussian g;
    if (m.n >= 1.0 && detail::gaussian_from_moments(m, total, opt.covariance_regularisation, g))
      out.push_back(g);
  }
  return out;
}

/// A fresh component at @p x: isotropic with the median variance of the current components.
Gaussian reseeded_component(const Eigen::Vector3d& x, const std::vector<Gaussian>& comps, double reg) {
  std::vector<float> traces;
  for (const auto& g : comps) traces.push_back(g.cov.trace() / 3.0f);
  float var = static_cast<float>(reg) * 10.0f;
  if (!traces.empty()) {
    std::nth_element(traces.begin(), traces.begin() + traces.size() / 2, traces.end());
    var = std::max(var, traces[traces.size() / 2]);
  }
  Gaussian g;
  g.weight = 1.0f / static_cast<float>(std::max<std::size_t>(comps.size(), 1));
  g.mean = x.cast<float>();
  g.cov = Eigen::Matrix3f::Identity() * var;
  return g;
}

void normalise(std::vector<Gaussian>& comps) {
  double wsum = 0.0;
  for (const auto& g : comps) wsum += g.weight;
  for (auto& g : comps) g.weight = static_cast<float>(g.weight / wsum);
}

/// from + eta (to - from), component by component; a component whose extrapolated covariance is not
/// positive definite (or weight not positive) takes the plain update @p to instead.
std::vector<Gaussian> extrapolate(const std::vector<Gaussian>& from, const std::vector<Gaussian>& to,
                                  double eta) {
  std::vector<Gaussian> out(to.size());
  const auto e = static_cast<float>(eta);
  for (std::size_t k = 0; k < to.size(); ++k) {
    Gaussian g;
    g.weight = from[k].weight + e * (to[k].weight - from[k].weight);
    g.mean = from[k].mean + e * (to[k].mean - from[k].mean);
    g.cov = from[k].cov + e * (to[k].cov - from[k].cov);
    const bool ok = g.weight > 0.0f && Eigen::LLT<Eigen::Matrix3f>(g.cov).info() == Eigen::Success &&
                    g.cov.diagonal().minCoeff() > 0.0f;
    out[k] = ok ? g : to[k];
  }
  normalise(out);
  return out;
}

}  // namespace

struct GmmFitter::Workspace {
  detail::CellAggregator aggregator;
  ComponentsSoa components;
  Accumulators sums;
  std::vector<float> score, resp;
};

GmmFitter::GmmFitter(const EmOptions& options) : options_(options), ws_(std::make_unique<Workspace>()) {
  options_.validate();
}
GmmFitter::~GmmFitter() = default;
GmmFitter::GmmFitter(GmmFitter&&) noexcept = default;
GmmFitter& GmmFitter::operator=(GmmFitter&&) noexcept = default;

FitResult fit_gmm(const sensors::PointCloud& points, const EmOptions& options) {
  GmmFitter fitter(options);
  return fitter.fit(points);
}

FitResult GmmFitter::fit(const sensors::PointCloud& points) {
  const EmOptions& options = options_;
  detail::check_fit_input(points, options);
  std::mt19937_64 rng(options.seed);
  const PointCells& cells = ws_->aggregator.aggregate(points, options.target_cells);
  if (cells.size() < static_cast<std::size_t>(options.components)) {
    throw std::invalid_argument("fit: K = " + std::to_string(options.components) +
                                " exceeds the number of distinct " + "point cells (" +
                                std::to_string(cells.size()) + ")");
  }
  std::vector<Gaussian> comps = seed_components(cells, options, rng);

  FitResult result;
  result.points_used = points.size();
  result.cells = cells.size();
  const double total = cells.total_points();
  const auto truncation = static_cast<float>(options.truncation_nats);
  double previous = -std::numeric_limits<double>::infinity();
  ComponentsSoa& cs = ws_->components;
  Accumulators& acc = ws_->sums;
  // Adaptive over-relaxation (Salakhutdinov & Roweis 2003): step past the EM update by a factor eta
  // that grows while the likelihood keeps rising; a step that lowers it is replaced by the plain EM
  // update (which never lowers it) and eta starts again from 1.
  double eta = 1.0;
  std::vector<Gaussian> fallback;
  bool on_trial = false;
  for (int it = 0; it < options.max_iterations; ++it) {
    cs.resize(comps.size());
    for (std::size_t k = 0; k < comps.size(); ++k) cs.set(k, comps[k]);
    const EStepResult e = expectation(cells, cs, truncation, acc, ws_->score, ws_->resp);
    result.iterations = it + 1;
    if (on_trial && e.log_likelihood < previous) {
      comps.swap(fallback);
      eta = 1.0;
      on_trial = false;
      continue;
    }
    result.fit_log_likelihood = e.log_likelihood;
    std::vector<Gaussian> next;
    bool reseeded_now = false;
    for (std::size_t k = 0; k < comps.size(); ++k) {
      Gaussian g;
      if (maximise(acc, k, comps[k], total, options.covariance_regularisation, options.min_component_points,
                   g)) {
        next.push_back(g);
      } else if (result.reseeded < options.max_reseeds && !reseeded_now) {
        const std::size_t w = e.worst_cell;
        next.push_back(reseeded_component(Eigen::Vector3d(cells.mx[w], cells.my[w], cells.mz[w]), comps,
                                          options.covariance_regularisation));
        ++result.reseeded;
        reseeded_now = true;  // one per iteration: the worst cell is only one place
      }
    }
    normalise(next);
    const bool converged = !reseeded_now && e.log_likelihood - previous < options.tolerance;
    previous = e.log_likelihood;
    if (converged) {
      comps = std::move(next);
      result.converged = true;
      break;
    }
    on_trial = options.overrelaxation && eta > 1.0 && next.size() == comps.size();
    if (on_trial) {
      fallback = next;
      comps = extrapolate(comps, next, eta);
    } else {
      comps = std::move(next);
    }
    eta = options.overrelaxation ? std::min(eta * options.overrelaxation_growth, options.overrelaxation_max)
                                 : 1.0;
  }
  for (auto& g : comps) g.mean += cells.origin.cast<float>();
  result.dropped = options.components - static_cast<int>(comps.size());
  result.mixture = GaussianMixture(std::move(comps), static_cast<std::uint32_t>(points.size()));
  return result;
}

}  // namespace speleo::gmm
