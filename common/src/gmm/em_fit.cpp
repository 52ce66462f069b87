#include "speleo/gmm/em_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include <Eigen/Cholesky>

#include "speleo/gmm/detail/em_common.hpp"

namespace speleo::gmm {
namespace {

/// Points in structure-of-arrays form, centred on the cloud's centroid.
struct PointsSoa {
  std::vector<float> x, y, z;
  [[nodiscard]] std::size_t size() const { return x.size(); }
  [[nodiscard]] Eigen::Vector3d at(std::size_t i) const { return {x[i], y[i], z[i]}; }
};

/// Components in evaluation form, one array per parameter so the inner loop over K vectorises.
/// log(pi N(x)) = c - 0.5 |L^-1 (x - mu)|^2 with L^-1 lower triangular.
struct ComponentsSoa {
  std::vector<float> mx, my, mz, l00, l10, l11, l20, l21, l22, c;

  void resize(std::size_t k) {
    for (auto* v : {&mx, &my, &mz, &l00, &l10, &l11, &l20, &l21, &l22, &c}) v->assign(k, 0.0f);
  }
  [[nodiscard]] std::size_t size() const { return mx.size(); }
  void set(std::size_t k, const Gaussian& g) {
    const GaussianEvaluator e(g);
    mx[k] = static_cast<float>(e.mean.x());
    my[k] = static_cast<float>(e.mean.y());
    mz[k] = static_cast<float>(e.mean.z());
    l00[k] = static_cast<float>(e.inv_chol(0, 0));
    l10[k] = static_cast<float>(e.inv_chol(1, 0));
    l11[k] = static_cast<float>(e.inv_chol(1, 1));
    l20[k] = static_cast<float>(e.inv_chol(2, 0));
    l21[k] = static_cast<float>(e.inv_chol(2, 1));
    l22[k] = static_cast<float>(e.inv_chol(2, 2));
    c[k] = static_cast<float>(e.log_norm);
  }
};

/// log(pi_k N(p; k)) for every k into @p out; returns the maximum.
float log_densities(const ComponentsSoa& cs, float px, float py, float pz, float* out) {
  const std::size_t n = cs.size();
  const float *mx = cs.mx.data(), *my = cs.my.data(), *mz = cs.mz.data();
  const float *l00 = cs.l00.data(), *l10 = cs.l10.data(), *l11 = cs.l11.data();
  const float *l20 = cs.l20.data(), *l21 = cs.l21.data(), *l22 = cs.l22.data(), *c = cs.c.data();
  float best = -std::numeric_limits<float>::infinity();
#pragma omp simd reduction(max : best)
  for (std::size_t k = 0; k < n; ++k) {
    const float dx = px - mx[k], dy = py - my[k], dz = pz - mz[k];
    const float z0 = l00[k] * dx;
    const float z1 = l10[k] * dx + l11[k] * dy;
    const float z2 = l20[k] * dx + l21[k] * dy + l22[k] * dz;
    const float v = c[k] - 0.5f * (z0 * z0 + z1 * z1 + z2 * z2);
    out[k] = v;
    best = std::max(best, v);
  }
  return best;
}

PointsSoa subsample(const sensors::PointCloud& points, std::size_t limit, std::mt19937_64& rng,
                    Eigen::Vector3d& centre) {
  centre.setZero();
  for (const auto& p : points) centre += p.cast<double>();
  centre /= static_cast<double>(points.size());
  std::vector<std::size_t> idx(points.size());
  std::iota(idx.begin(), idx.end(), 0);
  const std::size_t m = (limit == 0 || limit >= points.size()) ? points.size() : limit;
  for (std::size_t i = 0; i < m && m < points.size(); ++i) {  // partial Fisher-Yates
    std::uniform_int_distribution<std::size_t> pick(i, idx.size() - 1);
    std::swap(idx[i], idx[pick(rng)]);
  }
  PointsSoa s;
  s.x.resize(m), s.y.resize(m), s.z.resize(m);
  for (std::size_t i = 0; i < m; ++i) {
    const Eigen::Vector3d p = points[idx[i]].cast<double>() - centre;
    s.x[i] = static_cast<float>(p.x()), s.y[i] = static_cast<float>(p.y()),
    s.z[i] = static_cast<float>(p.z());
  }
  return s;
}

/// k-means++ then Lloyd iterations; returns hard-assignment Gaussians (empty clusters left out).
std::vector<Gaussian> seed_components(const PointsSoa& pts, const EmOptions& opt, std::mt19937_64& rng) {
  std::vector<Eigen::Vector3d> as_vec(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) as_vec[i] = pts.at(i);
  std::vector<Eigen::Vector3d> centres =
      detail::kmeans_plus_plus(as_vec, opt.components, opt.seeding_trials, rng);
  ComponentsSoa cs;  // distance as a "log density" with identity L and c = 0: -0.5 |x - mu|^2
  std::vector<float> scores(centres.size());
  std::vector<detail::Moments> moments;
  for (int it = 0; it <= opt.kmeans_iterations; ++it) {
    cs.resize(centres.size());
    for (std::size_t k = 0; k < centres.size(); ++k) {
      cs.mx[k] = static_cast<float>(centres[k].x()), cs.my[k] = static_cast<float>(centres[k].y());
      cs.mz[k] = static_cast<float>(centres[k].z());
      cs.l00[k] = cs.l11[k] = cs.l22[k] = 1.0f;
    }
    moments.assign(centres.size(), detail::Moments{});
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const float best = log_densities(cs, pts.x[i], pts.y[i], pts.z[i], scores.data());
      const auto k = static_cast<std::size_t>(std::find(scores.begin(), scores.end(), best) - scores.begin());
      moments[k].add(1.0, pts.at(i));
    }
    for (std::size_t k = 0; k < centres.size(); ++k) {
      if (moments[k].n > 0.0) centres[k] = moments[k].sum / moments[k].n;
    }
  }
  std::vector<Gaussian> out;
  for (const auto& m : moments) {
    Gaussian g;
    if (m.n >= 1.0 &&
        detail::gaussian_from_moments(m, static_cast<double>(pts.size()), opt.covariance_regularisation, g)) {
      out.push_back(g);
    }
  }
  return out;
}

/// One truncated E-step plus accumulation of the M-step's moments. Returns the mean log-likelihood and
/// the index of the worst-explained point.
double expectation(const PointsSoa& pts, const ComponentsSoa& cs, float truncation,
                   std::vector<detail::Moments>& moments, std::size_t& worst_point) {
  const std::size_t k_count = cs.size();
  moments.assign(k_count, detail::Moments{});
  std::vector<float> scores(k_count);
  std::vector<std::uint32_t> active(k_count);
  std::vector<float> resp(k_count);
  double ll = 0.0;
  float worst = std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const float best = log_densities(cs, pts.x[i], pts.y[i], pts.z[i], scores.data());
    const float cut = best - truncation;
    std::size_t n_active = 0;
    float sum = 0.0f;
    for (std::size_t k = 0; k < k_count; ++k) {
      if (scores[k] > cut) {
        const float e = std::exp(scores[k] - best);
        active[n_active] = static_cast<std::uint32_t>(k);
        resp[n_active++] = e;
        sum += e;
      }
    }
    const float point_ll = best + std::log(sum);
    ll += point_ll;
    if (point_ll < worst) worst = point_ll, worst_point = i;
    const Eigen::Vector3d x = pts.at(i);
    const float inv = 1.0f / sum;
    for (std::size_t a = 0; a < n_active; ++a) moments[active[a]].add(resp[a] * inv, x);
  }
  return ll / static_cast<double>(pts.size());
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

}  // namespace

FitResult fit_gmm(const sensors::PointCloud& points, const EmOptions& options) {
  detail::check_fit_input(points, options);
  std::mt19937_64 rng(options.seed);
  Eigen::Vector3d centre;
  const std::size_t limit =
      options.max_fit_points == 0
          ? 0
          : std::max(options.max_fit_points, static_cast<std::size_t>(options.components));
  const PointsSoa pts = subsample(points, limit, rng, centre);
  std::vector<Gaussian> comps = seed_components(pts, options, rng);

  FitResult result;
  result.points_used = pts.size();
  const double total = static_cast<double>(pts.size());
  const auto truncation = static_cast<float>(options.truncation_nats);
  double previous = -std::numeric_limits<double>::infinity();
  ComponentsSoa cs;
  std::vector<detail::Moments> moments;
  for (int it = 0; it < options.max_iterations; ++it) {
    cs.resize(comps.size());
    for (std::size_t k = 0; k < comps.size(); ++k) cs.set(k, comps[k]);
    std::size_t worst_point = 0;
    const double ll = expectation(pts, cs, truncation, moments, worst_point);
    result.iterations = it + 1;
    result.fit_log_likelihood = ll;
    std::vector<Gaussian> next;
    bool reseeded_now = false;
    for (const auto& m : moments) {
      Gaussian g;
      if (m.n >= options.min_component_points &&
          detail::gaussian_from_moments(m, total, options.covariance_regularisation, g)) {
        next.push_back(g);
      } else if (result.reseeded < options.max_reseeds && !reseeded_now) {
        next.push_back(reseeded_component(pts.at(worst_point), comps, options.covariance_regularisation));
        ++result.reseeded;
        reseeded_now = true;  // one per iteration: the worst point is only one place
      }
    }
    comps = std::move(next);
    double wsum = 0.0;
    for (const auto& g : comps) wsum += g.weight;
    for (auto& g : comps) g.weight = static_cast<float>(g.weight / wsum);
    if (!reseeded_now && ll - previous < options.tolerance) {
      result.converged = true;
      break;
    }
    previous = ll;
  }
  for (auto& g : comps) g.mean += centre.cast<float>();
  result.dropped = options.components - static_cast<int>(comps.size());
  result.mixture = GaussianMixture(std::move(comps), static_cast<std::uint32_t>(points.size()));
  return result;
}

}  // namespace speleo::gmm
