#pragma once
/// @file em_estep.hpp
/// @brief The fast fitter's E-step: cells grouped by their best component, each group evaluated only
/// against the components within reach of it.
///
/// Every iteration the cells are grouped by the component that explained them best in the previous
/// E-step. A group's candidates are the components whose `reach_sigmas` box (mean ± reach·σ per axis)
/// overlaps the group's bounding box, plus its own component; a candidate outside that box would give a
/// cell of the group less than e^(-reach²/2) of its own peak density. Within a group the work is
/// component-outer, cell-inner over contiguous arrays, so it vectorises without gathers.

#include <cstdint>
#include <vector>

#include "speleo/gmm/detail/point_cells.hpp"
#include "speleo/gmm/gaussian_mixture.hpp"

namespace speleo::gmm::detail {

/// Components in evaluation form, one array per parameter:
/// log(pi N(x)) = c - 0.5 |L^-1 (x - mu)|^2, L^-1 lower triangular; P = Sigma^-1 for the cell term.
struct ComponentsSoa {
  std::vector<float> mx, my, mz, l00, l10, l11, l20, l21, l22, p00, p01, p02, p11, p12, p22, c;
  std::vector<float> lo_x, lo_y, lo_z, hi_x, hi_y, hi_z;  ///< reach boxes

  /// Fills the evaluation form and the reach boxes. @throws std::invalid_argument on a non-PD covariance.
  void assign(const std::vector<Gaussian>& comps, float reach_sigmas);
  [[nodiscard]] std::size_t size() const { return mx.size(); }
};

/// Per-component sums of the M-step, relative to each component's current mean (no cancellation).
struct MomentSums {
  std::vector<double> n, dx, dy, dz, xx, xy, xz, yy, yz, zz;
  void reset(std::size_t k);
};

struct EStepResult {
  double log_likelihood = 0.0;  ///< mean over points (a lower bound when cells hold several points)
  std::size_t worst_cell = 0;   ///< the cell with the lowest per-point log-likelihood
  std::size_t pairs = 0;        ///< cell-component pairs evaluated
};

class GroupedEStep {
 public:
  /// Each cell's best component, e.g. from a hard assignment at seeding.
  void set_assignment(std::vector<std::uint32_t> best) { best_ = std::move(best); }
  [[nodiscard]] const std::vector<std::uint32_t>& assignment() const { return best_; }

  /// One E-step and the M-step's sums; updates each cell's best component.
  [[nodiscard]] EStepResult run(const PointCells& cells, const ComponentsSoa& cs, float truncation,
                                MomentSums& sums);

 private:
  std::vector<std::uint32_t> best_, order_, group_start_, candidates_;
  std::vector<float> block_;  ///< a group's cells, gathered: 10 arrays of the group's size
  std::vector<float> scores_, resp_, best_score_, sum_;
  std::vector<std::uint32_t> best_slot_;
};

}  // namespace speleo::gmm::detail
