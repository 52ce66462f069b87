#include "speleo/gmm/detail/em_split_merge.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Eigenvalues>

namespace speleo::gmm::detail {
namespace {

constexpr double kMinusInf = -std::numeric_limits<double>::infinity();

Moments merged(const Moments& a, const Moments& b) {
  Moments m = a;
  m.n += b.n;
  m.sum += b.sum;
  m.sum_sq += b.sum_sq;
  return m;
}

/// Zeroth, first and second moments of a set of cells, flat (the per-cell loop stays scalar and cheap).
struct FlatSums {
  double n = 0, x = 0, y = 0, z = 0, xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;

  void add(const PointCells& cells, std::size_t c) {
    const double w = cells.n[c], mx = cells.mx[c], my = cells.my[c], mz = cells.mz[c];
    n += w, x += w * mx, y += w * my, z += w * mz;
    xx += w * (mx * mx + cells.sxx[c]), xy += w * (mx * my + cells.sxy[c]),
        xz += w * (mx * mz + cells.sxz[c]);
    yy += w * (my * my + cells.syy[c]), yz += w * (my * mz + cells.syz[c]),
        zz += w * (mz * mz + cells.szz[c]);
  }
  [[nodiscard]] Moments moments() const {
    Moments m;
    m.n = n;
    m.sum = Eigen::Vector3d(x, y, z);
    m.sum_sq << xx, xy, xz, xy, yy, yz, xz, yz, zz;
    return m;
  }
};

/// Per component: its hard moments, the halves cut by its principal plane, and their cell counts.
struct HardStats {
  std::vector<Moments> whole;
  std::vector<Moments> half[2];
  std::vector<std::size_t> half_cells[2];
};

/// One pass over the cells: each component's cells cut by the plane through its current mean normal
/// to its current principal axis (the halves' union is the component's hard set).
HardStats hard_stats(const PointCells& cells, const std::vector<std::uint32_t>& assignment,
                     const std::vector<Gaussian>& components) {
  const std::size_t k = components.size();
  std::vector<Eigen::Vector3d> mean(k), axis(k);
  for (std::size_t j = 0; j < k; ++j) {
    mean[j] = components[j].mean.cast<double>();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(components[j].cov.cast<double>());
    axis[j] = eig.eigenvectors().col(2);  // eigenvalues ascend: the last is the principal axis
  }
  // Halves interleaved (2 j + side) and the side as an index, not a branch: it is a coin toss per cell.
  std::vector<FlatSums> halves(2 * k);
  std::vector<std::uint32_t> counts(2 * k, 0);
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const std::uint32_t j = assignment[c];
    const double side = (cells.mx[c] - mean[j].x()) * axis[j].x() +
                        (cells.my[c] - mean[j].y()) * axis[j].y() + (cells.mz[c] - mean[j].z()) * axis[j].z();
    const std::size_t slot = 2 * j + static_cast<std::size_t>(side > 0.0);
    halves[slot].add(cells, c);
    ++counts[slot];
  }
  HardStats s;
  s.whole.resize(k);
  for (int h = 0; h < 2; ++h) s.half[h].resize(k), s.half_cells[h].resize(k);
  for (std::size_t j = 0; j < k; ++j) {
    for (std::size_t h = 0; h < 2; ++h) {
      s.half[h][j] = halves[2 * j + h].moments();
      s.half_cells[h][j] = counts[2 * j + h];
    }
    s.whole[j] = merged(s.half[0][j], s.half[1][j]);
  }
  return s;
}

struct Pair {
  std::uint32_t a = 0, b = 0;
  double cost = 0.0;
};

/// Merge costs of each component with its nearest few (by hard mean), each pair once.
std::vector<Pair> merge_pairs(const std::vector<Moments>& whole, const std::vector<double>& score,
                              double total, const SplitMergeOptions& options) {
  const std::size_t k = whole.size();
  std::vector<Eigen::Vector3d> mean(k);
  for (std::size_t j = 0; j < k; ++j)
    mean[j] = whole[j].n > 0.0 ? Eigen::Vector3d(whole[j].sum / whole[j].n) : Eigen::Vector3d::Zero();
  std::vector<Pair> pairs;
  std::vector<std::pair<double, std::uint32_t>> near;
  std::vector<double> near_radius(k, -1.0);  ///< squared distance to the farthest partner taken
  for (std::size_t a = 0; a < k; ++a) {
    if (!(whole[a].n > 0.0)) continue;
    near.clear();
    for (std::size_t b = 0; b < k; ++b) {
      if (b != a && whole[b].n > 0.0)
        near.emplace_back((mean[a] - mean[b]).squaredNorm(), static_cast<std::uint32_t>(b));
    }
    const std::size_t take = std::min(options.merge_neighbours, near.size());
    std::partial_sort(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(take), near.end());
    if (take > 0) near_radius[a] = near[take - 1].first;
    for (std::size_t i = 0; i < take; ++i) {
      const std::uint32_t b = near[i].second;
      if (b < a && (mean[b] - mean[a]).squaredNorm() <= near_radius[b]) continue;  // (b, a) is in already
      const double joint =
          classification_log_likelihood(merged(whole[a], whole[b]), total, options.regularisation);
      pairs.push_back({static_cast<std::uint32_t>(a), b, score[a] + score[b] - joint});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) { return x.cost < y.cost; });
  return pairs;
}

}  // namespace

double classification_log_likelihood(const Moments& m, double total, double regularisation) {
  if (!(m.n > 0.0)) return 0.0;
  const Eigen::Vector3d mu = m.sum / m.n;
  const Eigen::Matrix3d s = m.sum_sq / m.n - mu * mu.transpose();
  // Sigma = S + reg I in closed form (3 x 3): positive definite iff its leading minors are positive;
  // tr(Sigma^-1 S) = tr(I - reg Sigma^-1) = 3 - reg tr(adj Sigma) / |Sigma|.
  const double a = s(0, 0) + regularisation, d = s(1, 1) + regularisation, f = s(2, 2) + regularisation;
  const double b = 0.5 * (s(0, 1) + s(1, 0)), c = 0.5 * (s(0, 2) + s(2, 0)), e = 0.5 * (s(1, 2) + s(2, 1));
  const double m00 = d * f - e * e, m11 = a * f - c * c, m22 = a * d - b * b;
  const double det = a * m00 - b * (b * f - c * e) + c * (b * e - c * d);
  if (!(a > 0.0) || !(m22 > 0.0) || !(det > 0.0)) return kMinusInf;
  const double trace = 3.0 - regularisation * (m00 + m11 + m22) / det;
  return m.n * std::log(m.n / total) -
         0.5 * m.n * (3.0 * std::log(2.0 * std::numbers::pi) + std::log(det) + trace);
}

std::vector<SplitMergeMove> plan_split_merge(const PointCells& cells,
                                             const std::vector<std::uint32_t>& assignment,
                                             const std::vector<Gaussian>& components,
                                             const SplitMergeOptions& options) {
  const std::size_t k = components.size();
  std::vector<SplitMergeMove> moves;
  if (k < 3 || options.max_moves <= 0 || assignment.size() != cells.size()) return moves;
  const double total = cells.total_points();
  const HardStats s = hard_stats(cells, assignment, components);
  std::vector<double> score(k);
  for (std::size_t j = 0; j < k; ++j)
    score[j] = classification_log_likelihood(s.whole[j], total, options.regularisation);
  std::vector<std::pair<double, std::uint32_t>> splits;
  for (std::size_t j = 0; j < k; ++j) {
    if (s.half_cells[0][j] < options.min_cells || s.half_cells[1][j] < options.min_cells) continue;
    const double gain = classification_log_likelihood(s.half[0][j], total, options.regularisation) +
                        classification_log_likelihood(s.half[1][j], total, options.regularisation) - score[j];
    if (std::isfinite(gain)) splits.emplace_back(gain, static_cast<std::uint32_t>(j));
  }
  std::sort(splits.begin(), splits.end(), std::greater<>());
  const std::vector<Pair> pairs = merge_pairs(s.whole, score, total, options);
  std::vector<bool> used(k, false);
  const double margin = options.min_gain_per_point * total;
  for (const auto& [gain, j] : splits) {
    if (static_cast<int>(moves.size()) >= options.max_moves) break;
    if (used[j]) continue;
    const auto pair = std::find_if(pairs.begin(), pairs.end(), [&, split = j](const Pair& p) {
      return !used[p.a] && !used[p.b] && p.a != split && p.b != split && std::isfinite(p.cost);
    });  // split = j: clang 14 does not capture structured bindings
    if (pair == pairs.end() || gain - pair->cost <= margin) continue;
    SplitMergeMove move;
    const bool a_larger = s.whole[pair->a].n >= s.whole[pair->b].n;
    move.split = j;
    move.merge_into = a_larger ? pair->a : pair->b;
    move.merge_from = a_larger ? pair->b : pair->a;
    move.split_gain = gain;
    move.merge_cost = pair->cost;
    bool ok = true;
    for (int h = 0; h < 2; ++h)
      ok = ok && gaussian_from_moments(s.half[h][j], s.whole[j].n, options.regularisation, move.child[h]);
    if (!ok) continue;
    used[j] = used[pair->a] = used[pair->b] = true;
    moves.push_back(move);
  }
  return moves;
}

void apply_split_merge(const std::vector<SplitMergeMove>& moves, std::vector<Gaussian>& components) {
  for (const SplitMergeMove& m : moves) {
    const Gaussian& a = components[m.merge_into];
    const Gaussian& b = components[m.merge_from];
    const double wa = a.weight, wb = b.weight, w = wa + wb;
    const Eigen::Vector3d ma = a.mean.cast<double>(), mb = b.mean.cast<double>();
    const Eigen::Vector3d mu = (wa * ma + wb * mb) / w;
    const Eigen::Matrix3d cov = (wa * (a.cov.cast<double>() + (ma - mu) * (ma - mu).transpose()) +
                                 wb * (b.cov.cast<double>() + (mb - mu) * (mb - mu).transpose())) /
                                w;
    Gaussian joint;
    joint.weight = static_cast<float>(w);
    joint.mean = mu.cast<float>();
    joint.cov = (0.5 * (cov + cov.transpose())).cast<float>();
    const float split_weight = components[m.split].weight;
    Gaussian first = m.child[0], second = m.child[1];
    first.weight *= split_weight;
    second.weight *= split_weight;
    components[m.merge_into] = joint;
    components[m.split] = first;
    components[m.merge_from] = second;
  }
}

}  // namespace speleo::gmm::detail
