#include "speleo/gmm/em_fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Cholesky>

#include "speleo/gmm/detail/em_estep.hpp"
#include "speleo/gmm/detail/em_seeding.hpp"
#include "speleo/gmm/detail/em_split_merge.hpp"
#include "speleo/gmm/detail/point_cells.hpp"

namespace speleo::gmm {
namespace {

using detail::MomentSums;
using detail::PointCells;

/// M-step for component k from the E-step's sums (relative to its old mean). False when it collapsed.
bool maximise(const MomentSums& s, std::size_t k, const Gaussian& old, double total, double reg,
              double min_points, Gaussian& out) {
  const double n = s.n[k];
  if (!(n >= min_points) || n <= 0.0) return false;
  const Eigen::Vector3d d(s.dx[k] / n, s.dy[k] / n, s.dz[k] / n);
  Eigen::Matrix3d cov;
  cov << s.xx[k], s.xy[k], s.xz[k], s.xy[k], s.yy[k], s.yz[k], s.xz[k], s.yz[k], s.zz[k];
  cov = cov / n - d * d.transpose();
  cov.diagonal().array() += reg;
  if (Eigen::LLT<Eigen::Matrix3d>(cov).info() != Eigen::Success) return false;
  out.weight = static_cast<float>(n / total);
  out.mean = (old.mean.cast<double>() + d).cast<float>();
  out.cov = cov.cast<float>();
  return true;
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
  detail::ComponentsSoa components;
  detail::MomentSums sums;
  detail::GroupedEStep estep;
  std::vector<std::uint32_t> parent;  ///< each fine cell's coarse cell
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

/// EM state carried across levels.
struct GmmFitter::EmRun {
  std::vector<Gaussian> comps;
  FitResult result;
};

/// Runs EM on @p cells for at most @p max_iterations iterations (or to convergence), starting from
/// run.comps and the E-step's current assignment.
void GmmFitter::run_level(const detail::PointCells& cells, int max_iterations, EmRun& run) {
  const EmOptions& options = options_;
  std::vector<Gaussian>& comps = run.comps;
  FitResult& result = run.result;
  const double total = cells.total_points();
  const auto truncation = static_cast<float>(options.truncation_nats);
  const auto reach = static_cast<float>(options.reach_sigmas);
  double previous = -std::numeric_limits<double>::infinity();
  // Adaptive over-relaxation (Salakhutdinov & Roweis 2003): step past the EM update by a factor eta
  // that grows while the likelihood keeps rising; a step that lowers it is replaced by the plain EM
  // update (which never lowers it) and eta starts again from 1.
  double eta = 1.0;
  std::vector<Gaussian> fallback;
  bool on_trial = false;
  int small_steps = 0;
  result.converged = false;
  for (int it = 0; it < max_iterations; ++it) {
    ws_->components.assign(comps, reach);
    const detail::EStepResult e = ws_->estep.run(cells, ws_->components, truncation, ws_->sums);
    ++result.iterations;
    result.pairs_evaluated += e.pairs;
    if (on_trial && e.log_likelihood < previous) {
      comps.swap(fallback);
      eta = 1.0;
      on_trial = false;
      continue;
    }
    result.fit_log_likelihood = e.log_likelihood;
    std::vector<Gaussian> next;
    next.reserve(comps.size());
    bool reseeded_now = false;
    bool dropped_now = false;
    for (std::size_t k = 0; k < comps.size(); ++k) {
      Gaussian g;
      if (maximise(ws_->sums, k, comps[k], total, options.covariance_regularisation,
                   options.min_component_points, g)) {
        next.push_back(g);
      } else if (result.reseeded < options.max_reseeds && !reseeded_now) {
        const std::size_t w = e.worst_cell;
        next.push_back(reseeded_component(Eigen::Vector3d(cells.mx[w], cells.my[w], cells.mz[w]), comps,
                                          options.covariance_regularisation));
        ++result.reseeded;
        reseeded_now = true;  // one per iteration: the worst cell is only one place
      } else if (result.reseeded < options.max_reseeds) {
        next.push_back(comps[k]);  // another collapse this iteration: keep it, re-seed it next time
        reseeded_now = true;
      } else {
        dropped_now = true;  // indices shift: cells keep stale groups for one iteration, then regroup
      }
    }
    normalise(next);
    // Converged after two consecutive steps that each gained less than the tolerance: one small step
    // alone also happens when over-relaxation has just been reset.
    const bool small_step = !reseeded_now && !dropped_now && e.log_likelihood - previous < options.tolerance;
    small_steps = small_step ? small_steps + 1 : 0;
    const bool converged = small_steps >= 2;
    previous = e.log_likelihood;
    if (!reseeded_now && !dropped_now && split_merge_due(it, max_iterations, converged) &&
        try_split_merge(cells, next, result)) {
      comps = std::move(next);  // EM starts again from the moved components: plain steps, no trial
      eta = 1.0;
      on_trial = false;
      small_steps = 0;
      previous = -std::numeric_limits<double>::infinity();
      continue;
    }
    if (converged) {
      comps = std::move(next);
      result.converged = true;
      return;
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
  // The cap was reached on a trial step: its likelihood is unchecked, the plain EM update is safe.
  if (on_trial) comps.swap(fallback);
}

bool GmmFitter::split_merge_due(int it, int max_iterations, bool converged) const {
  const EmOptions& o = options_;
  if (o.split_merge_moves <= 0 || it + 1 < o.split_merge_first || it + o.split_merge_last >= max_iterations)
    return false;
  return converged || (it + 1 - o.split_merge_first) % o.split_merge_every == 0;
}

bool GmmFitter::try_split_merge(const detail::PointCells& cells, std::vector<Gaussian>& comps,
                                FitResult& result) {
  detail::SplitMergeOptions sm;
  sm.max_moves = options_.split_merge_moves;
  sm.regularisation = options_.covariance_regularisation;
  sm.min_gain_per_point = options_.split_merge_min_gain;
  const std::vector<detail::SplitMergeMove> moves =
      detail::plan_split_merge(cells, ws_->estep.assignment(), comps, sm);
  if (moves.empty()) return false;
  detail::apply_split_merge(moves, comps);
  result.split_merge_moves += static_cast<int>(moves.size());
  return true;
}

FitResult GmmFitter::fit(const sensors::PointCloud& points) {
  const EmOptions& options = options_;
  detail::check_fit_input(points, options);
  std::mt19937_64 rng(options.seed);
  const PointCells& cells = ws_->aggregator.aggregate(points, options.target_cells);
  if (cells.size() < static_cast<std::size_t>(options.components)) {
    throw std::invalid_argument("fit: K = " + std::to_string(options.components) +
                                " exceeds the number of distinct point cells (" +
                                std::to_string(cells.size()) + ")");
  }
  // Coarse-to-fine: seed and run the first iterations on coarser cells (a quarter of the work per
  // iteration), then go on from there on the fine cells, each starting in its coarse cell's group.
  const bool two_levels = options.coarse_cells > 0 && options.coarse_iterations > 0 &&
                          cells.voxel_size > 0.0 && options.coarse_cells < cells.size();
  const PointCells* coarse = nullptr;
  if (two_levels) {
    coarse = &ws_->aggregator.coarsen(options.coarse_cells, ws_->parent);
    if (coarse->size() < static_cast<std::size_t>(options.components)) coarse = nullptr;
  }
  ws_->estep.set_block_cells(options.block_cells);
  EmRun run;
  run.result.points_used = points.size();
  run.result.cells = cells.size();
  detail::Seeding seeding = detail::seed_from_cells(coarse ? *coarse : cells, options, rng);
  run.comps = std::move(seeding.components);
  ws_->estep.set_assignment(std::move(seeding.assignment));
  if (coarse) {
    run_level(*coarse, options.coarse_iterations, run);
    const std::vector<std::uint32_t>& coarse_best = ws_->estep.assignment();
    std::vector<std::uint32_t> fine_best(cells.size());
    for (std::size_t i = 0; i < cells.size(); ++i) fine_best[i] = coarse_best[ws_->parent[i]];
    ws_->estep.set_assignment(std::move(fine_best));
  }
  run_level(cells, options.max_iterations, run);
  FitResult result = std::move(run.result);
  std::vector<Gaussian> comps = std::move(run.comps);
  for (auto& g : comps) g.mean += cells.origin.cast<float>();
  result.dropped = options.components - static_cast<int>(comps.size());
  result.mixture = GaussianMixture(std::move(comps), static_cast<std::uint32_t>(points.size()));
  return result;
}

}  // namespace speleo::gmm
