#pragma once
/// @file em_estep.hpp
/// @brief The fast fitter's E-step: cells in fixed, spatially compact blocks, each block evaluated
/// only against the components within reach of it.
///
/// When given an assignment (each cell's best component, e.g. from seeding), the E-step copies the
/// cells once into that order and cuts each component's cells into blocks of at most `block_cells`;
/// cells never move, so the blocks and their bounding boxes stay valid while the components move, and
/// no iteration gathers. A block's candidates are the components whose `reach_sigmas` box (mean ±
/// reach·σ per axis) overlaps the block's bounding box, plus each of its cells' previous best; a
/// candidate outside that box would give a cell less than e^(-reach²/2) of its own peak density.
/// Within a block the work is component-outer, cell-inner over contiguous arrays, so it vectorises.

#include <algorithm>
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
  /// Each cell's best component, e.g. from a hard assignment at seeding. The next run() lays the
  /// cells out in blocks by this assignment; until the next set_assignment() every run() must be
  /// given the same cells.
  void set_assignment(std::vector<std::uint32_t> best) {
    best_ = std::move(best);
    laid_out_ = false;
  }
  /// Each cell's best component at the last E-step (or as set).
  [[nodiscard]] const std::vector<std::uint32_t>& assignment() const { return best_; }
  /// Cells per block (1..256; each block gets its own bounding box and candidates). Takes effect at
  /// the next set_assignment().
  void set_block_cells(std::size_t n) { block_cells_ = std::clamp<std::size_t>(n, 1, 256); }

  /// One E-step and the M-step's sums; updates each cell's best component.
  [[nodiscard]] EStepResult run(const PointCells& cells, const ComponentsSoa& cs, float truncation,
                                MomentSums& sums);

 private:
  static constexpr std::size_t kFields = 10;  ///< mx my mz sxx sxy sxz syy syz szz n
  static constexpr std::size_t kLanes = 8;    ///< blocks are padded to a multiple of this many cells
  struct BlockSpan {
    std::uint32_t begin = 0, end = 0, padded_end = 0;  ///< in the sorted order
    float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};        ///< bounding box of the cells' means
    std::uint32_t group = 0;                           ///< index in groups_
    bool group_first = false;                          ///< the first block of its group
  };
  void lay_out(const PointCells& cells);

  std::size_t block_cells_ = 256;
  bool laid_out_ = false;
  double total_points_ = 0.0;
  std::vector<std::uint32_t> best_;   ///< per cell, in the cells' order
  std::vector<std::uint32_t> order_;  ///< sorted position -> cell (padding repeats a block's last cell)
  std::vector<float> sorted_[kFields];
  std::vector<BlockSpan> blocks_;
  std::vector<BlockSpan> groups_;  ///< the cells assigned to one component: only the box is used
  std::vector<std::uint32_t> candidates_, group_candidates_, stamp_;
  std::vector<std::uint8_t> reach_, live_;
  std::vector<float> scores_, resp_, best_score_, sum_;
  std::vector<float> best_slot_;  ///< candidate slot (a small integer) per cell, as a float
};

}  // namespace speleo::gmm::detail
