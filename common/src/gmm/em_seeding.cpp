#include "speleo/gmm/detail/em_seeding.hpp"

#include <algorithm>
#include <limits>
#include <numeric>

#include "speleo/gmm/detail/em_common.hpp"
#include "speleo/gmm/detail/hot_clones.hpp"

namespace speleo::gmm::detail {
namespace {

/// out[c] = min(d2[c], n[c] |x_c - p|^2); returns the sum of out.
SPELEO_HOT_CLONES double min_distances(const PointCells& cells, float px, float py, float pz,
                                       const float* __restrict d2, float* __restrict out) {
  const std::size_t m = cells.size();
  const float* __restrict x = cells.mx.data();
  const float* __restrict y = cells.my.data();
  const float* __restrict z = cells.mz.data();
  const float* __restrict n = cells.n.data();
  float total = 0.0f;
#pragma omp simd reduction(+ : total)
  for (std::size_t c = 0; c < m; ++c) {
    const float dx = x[c] - px, dy = y[c] - py, dz = z[c] - pz;
    const float v = std::min(d2[c], n[c] * (dx * dx + dy * dy + dz * dz));
    out[c] = v;
    total += v;
  }
  return total;
}

/// Nearest centre of every cell (centre-outer, cell-inner so that it vectorises).
SPELEO_HOT_CLONES void assign_nearest(const PointCells& cells, const std::vector<Eigen::Vector3f>& centres,
                                      std::vector<float>& best_d, std::vector<std::uint32_t>& best_k) {
  const std::size_t m = cells.size();
  best_d.assign(m, std::numeric_limits<float>::infinity());
  best_k.assign(m, 0);
  const float* __restrict x = cells.mx.data();
  const float* __restrict y = cells.my.data();
  const float* __restrict z = cells.mz.data();
  float* __restrict bd = best_d.data();
  std::uint32_t* __restrict bk = best_k.data();
  for (std::size_t k = 0; k < centres.size(); ++k) {
    const float px = centres[k].x(), py = centres[k].y(), pz = centres[k].z();
    const auto kk = static_cast<std::uint32_t>(k);
#pragma omp simd
    for (std::size_t c = 0; c < m; ++c) {
      const float dx = x[c] - px, dy = y[c] - py, dz = z[c] - pz;
      const float d = dx * dx + dy * dy + dz * dz;
      const bool better = d < bd[c];
      bd[c] = better ? d : bd[c];
      bk[c] = better ? kk : bk[c];
    }
  }
}

std::vector<Eigen::Vector3f> kmeans_plus_plus_cells(const PointCells& cells, int k, int trials,
                                                    std::mt19937_64& rng) {
  const std::size_t m = cells.size();
  std::vector<Eigen::Vector3f> centres;
  auto at = [&](std::size_t c) { return Eigen::Vector3f(cells.mx[c], cells.my[c], cells.mz[c]); };
  std::uniform_int_distribution<std::size_t> uniform(0, m - 1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  centres.push_back(at(uniform(rng)));
  std::vector<float> d2(m, std::numeric_limits<float>::infinity()), trial(m), best(m);
  double potential =
      min_distances(cells, centres[0].x(), centres[0].y(), centres[0].z(), d2.data(), d2.data());
  std::vector<double> prefix(m);
  while (static_cast<int>(centres.size()) < k) {
    std::partial_sum(d2.begin(), d2.end(), prefix.begin(), [](double a, float b) { return a + b; });
    double best_potential = std::numeric_limits<double>::infinity();
    std::size_t best_pick = 0;
    for (int t = 0; t < trials; ++t) {
      std::size_t pick = uniform(rng);  // all cells on centres already: duplicates are unavoidable
      if (prefix.back() > 0.0) {
        const double target = unit(rng) * prefix.back();
        pick =
            static_cast<std::size_t>(std::upper_bound(prefix.begin(), prefix.end(), target) - prefix.begin());
        pick = std::min(pick, m - 1);
      }
      const Eigen::Vector3f p = at(pick);
      const double pot = min_distances(cells, p.x(), p.y(), p.z(), d2.data(), trial.data());
      if (pot < best_potential) best_potential = pot, best_pick = pick, best.swap(trial);
    }
    centres.push_back(at(best_pick));
    d2.swap(best);
    potential = best_potential;
  }
  (void)potential;
  return centres;
}

/// A random subset of at most @p limit cells (all of them when there are fewer).
PointCells subset(const PointCells& cells, std::size_t limit, std::mt19937_64& rng) {
  if (cells.size() <= limit) return cells;
  std::vector<std::uint32_t> idx(cells.size());
  std::iota(idx.begin(), idx.end(), 0u);
  for (std::size_t i = 0; i < limit; ++i) {  // partial Fisher-Yates
    std::uniform_int_distribution<std::size_t> pick(i, idx.size() - 1);
    std::swap(idx[i], idx[pick(rng)]);
  }
  PointCells out;
  out.origin = cells.origin;
  out.voxel_size = cells.voxel_size;
  std::vector<float> PointCells::*const fields[] = {
      &PointCells::n,   &PointCells::mx,  &PointCells::my,  &PointCells::mz,  &PointCells::sxx,
      &PointCells::sxy, &PointCells::sxz, &PointCells::syy, &PointCells::syz, &PointCells::szz};
  for (auto f : fields) {
    std::vector<float>& dst = out.*f;
    dst.resize(limit);
    for (std::size_t i = 0; i < limit; ++i) dst[i] = (cells.*f)[idx[i]];
  }
  return out;
}

/// Moments of the cells assigned to each centre (within-cell covariances included).
std::vector<Moments> assignment_moments(const PointCells& cells, const std::vector<std::uint32_t>& assignment,
                                        std::size_t k) {
  std::vector<Moments> moments(k);
  for (std::size_t c = 0; c < cells.size(); ++c) {
    moments[assignment[c]].add_cell(cells.n[c], Eigen::Vector3d(cells.mx[c], cells.my[c], cells.mz[c]),
                                    Eigen::Vector3d(cells.sxx[c], cells.syy[c], cells.szz[c]),
                                    Eigen::Vector3d(cells.sxy[c], cells.sxz[c], cells.syz[c]));
  }
  return moments;
}

}  // namespace

Seeding seed_from_cells(const PointCells& cells, const EmOptions& options, std::mt19937_64& rng) {
  // k-means++ and Lloyd on a sample of the cells; then one assignment of every cell.
  const PointCells sample =
      subset(cells, std::max<std::size_t>(options.seeding_cells, options.components), rng);
  std::vector<Eigen::Vector3f> centres =
      kmeans_plus_plus_cells(sample, options.components, options.seeding_trials, rng);
  std::vector<float> best_d;
  std::vector<std::uint32_t> best_k;
  for (int it = 0; it < options.kmeans_iterations; ++it) {
    assign_nearest(sample, centres, best_d, best_k);
    const std::vector<Moments> m = assignment_moments(sample, best_k, centres.size());
    for (std::size_t k = 0; k < centres.size(); ++k) {
      if (m[k].n > 0.0) centres[k] = (m[k].sum / m[k].n).cast<float>();
    }
  }
  assign_nearest(cells, centres, best_d, best_k);
  const std::vector<Moments> moments = assignment_moments(cells, best_k, centres.size());
  Seeding out;
  std::vector<std::uint32_t> remap(centres.size(), 0);
  const double total = cells.total_points();
  for (std::size_t k = 0; k < moments.size(); ++k) {
    Gaussian g;
    if (moments[k].n > 0.0 &&
        gaussian_from_moments(moments[k], total, options.covariance_regularisation, g)) {
      remap[k] = static_cast<std::uint32_t>(out.components.size());
      out.components.push_back(g);
    }
  }
  out.assignment.resize(cells.size());
  for (std::size_t c = 0; c < cells.size(); ++c) out.assignment[c] = remap[best_k[c]];
  return out;
}

}  // namespace speleo::gmm::detail
