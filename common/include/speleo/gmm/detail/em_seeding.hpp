#pragma once
/// @file em_seeding.hpp
/// @brief Seeding of the fast fitter: weighted greedy k-means++ and Lloyd iterations on point cells.

#include <cstdint>
#include <random>
#include <vector>

#include "speleo/gmm/detail/point_cells.hpp"
#include "speleo/gmm/em_fit.hpp"

namespace speleo::gmm::detail {

struct Seeding {
  std::vector<Gaussian> components;       ///< hard-assignment Gaussians (empty clusters left out)
  std::vector<std::uint32_t> assignment;  ///< each cell's component in @ref components
};

/// k-means++ over the cells' means, each cell weighted by its point count (greedy: `seeding_trials`
/// candidates per centre, the one lowering the potential most kept), then `kmeans_iterations` Lloyd
/// iterations; Gaussians from the final hard assignment, within-cell covariances included.
[[nodiscard]] Seeding seed_from_cells(const PointCells& cells, const EmOptions& options,
                                      std::mt19937_64& rng);

}  // namespace speleo::gmm::detail
