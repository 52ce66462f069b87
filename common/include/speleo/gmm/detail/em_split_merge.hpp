#pragma once
/// @file em_split_merge.hpp
/// @brief Split-and-merge moves for the fast fitter: out of a local optimum of EM at a fixed K.
///
/// EM started from k-means++ often ends with one component stretched over two surfaces (a corner, a
/// table edge and the floor behind it) while elsewhere two components share one flat patch. A move
/// merges the pair that costs least and spends the freed component on splitting the one that gains
/// most (Ueda et al. 2000, "SMEM algorithm for mixture models", with a closed-form criterion).
///
/// The criterion is the classification log-likelihood of the current hard assignment (each cell to its
/// best component), exact from moment sums: a set S of n points with ML mean and covariance S_n,
/// Sigma = S_n + reg I, scores
///   L(S) = n log(n / N) - n/2 (log|2 pi Sigma| + tr(Sigma^-1 S_n)),
/// the sum over its points of log(n/N N(x; mu, Sigma)). A split cuts a component's cells by the
/// plane through their mean normal to their principal axis; its gain is L(S1) + L(S2) - L(S). A merge
/// costs L(A) + L(B) - L(A u B) (>= 0 without regularisation). Pairs are looked for among each
/// component's nearest few by mean. Moves whose gain exceeds the cost by a margin are applied, greedily,
/// each component in at most one move.

#include <cstdint>
#include <vector>

#include "speleo/gmm/detail/em_common.hpp"
#include "speleo/gmm/detail/point_cells.hpp"
#include "speleo/gmm/gaussian_mixture.hpp"

namespace speleo::gmm::detail {

struct SplitMergeOptions {
  int max_moves = 4;                 ///< moves per call
  double regularisation = 1e-5;      ///< added to every covariance's diagonal (m^2)
  double min_gain_per_point = 2e-4;  ///< gain - cost, nats per point of the whole cloud, to move
  std::size_t min_cells = 4;         ///< cells on each side of a split
  std::size_t merge_neighbours = 6;  ///< merge partners tried per component (nearest means)
};

/// Classification log-likelihood L(S) of a set from its moments (see the file comment).
[[nodiscard]] double classification_log_likelihood(const Moments& m, double total, double regularisation);

struct SplitMergeMove {
  std::uint32_t split = 0;       ///< component split; its first child takes this index
  std::uint32_t merge_into = 0;  ///< the merged pair's survivor: gets the pair's moment-matched Gaussian
  std::uint32_t merge_from = 0;  ///< the other of the pair: its index takes the split's second child
  double split_gain = 0.0;       ///< nats, whole cloud
  double merge_cost = 0.0;       ///< nats, whole cloud
  Gaussian child[2];             ///< the split's halves (hard moments); weight = share of the split's points
};

/// Moves for the hard @p assignment of @p cells (indices into @p components), best first.
[[nodiscard]] std::vector<SplitMergeMove> plan_split_merge(const PointCells& cells,
                                                           const std::vector<std::uint32_t>& assignment,
                                                           const std::vector<Gaussian>& components,
                                                           const SplitMergeOptions& options);

/// Applies @p moves to @p components: the merged pair's Gaussian moment-matched from the two current
/// ones (weights added), the split component replaced by the two children, the split's weight shared
/// by their point counts. K stays the same; weights still sum to 1.
void apply_split_merge(const std::vector<SplitMergeMove>& moves, std::vector<Gaussian>& components);

}  // namespace speleo::gmm::detail
