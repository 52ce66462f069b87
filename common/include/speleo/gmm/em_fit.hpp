#pragma once
/// @file em_fit.hpp
/// @brief Fitting a GMM with full covariances to a point cloud by expectation–maximisation.
///
/// fit_gmm() is the fast fitter used on robots:
/// - it bins the points into voxel cells of sufficient statistics (detail/point_cells.hpp), so every
///   point counts but EM runs on ~14,000 cells instead of every point;
/// - it seeds with greedy k-means++ and Lloyd iterations on a sample of the cells (detail/em_seeding.hpp);
/// - it runs adaptive over-relaxed EM in single precision on the cells laid out once in spatially
///   compact blocks, each block scored only against the components within reach of it
///   (detail/em_estep.hpp), responsibilities truncated below e^-truncation_nats of the cell's best
///   component.
/// reference_em.hpp holds the straightforward double-precision EM it is measured against
/// (docs/benchmarks.md: speleo-bench gmm).

#include <cstdint>
#include <memory>
#include <string>

#include "speleo/gmm/gaussian_mixture.hpp"
#include "speleo/sensors/depth_image.hpp"

namespace speleo::gmm {

namespace detail {
struct PointCells;
}  // namespace detail

struct EmOptions {
  int components = 100;  ///< K
  /// EM iteration cap. Fits usually converge in 30-45 iterations; robots cap it at 30 (the mission's
  /// gmm.max_iterations; docs/benchmarks.md has the time and likelihood of each).
  int max_iterations = 60;
  /// Converged when two consecutive iterations each gain less than this (nats/point).
  double tolerance = 1e-3;
  double covariance_regularisation = 1e-5;  ///< added to each covariance's diagonal (m^2; 1e-5 = 3.2 mm)
  /// The fast fitter bins points into voxels whose size it picks to give about this many cells,
  /// and runs EM on the cells' sufficient statistics (count, mean, covariance): every point counts.
  /// 0 = one cell per point (exact EM on all points, slow).
  std::size_t target_cells = 14000;
  /// Coarse-to-fine (off by default): seeding and the first coarse_iterations EM iterations run on the
  /// fine cells merged into about coarse_cells coarser ones; EM then goes on (max_iterations more) on
  /// the fine cells, each starting in its coarse cell's group. Measured on a 320x240 Kinect frame it did
  /// not pay (a coarse iteration costs over half a fine one; docs/benchmarks.md). 0 (either) = one level.
  std::size_t coarse_cells = 4000;
  int coarse_iterations = 0;
  int kmeans_iterations = 4;         ///< Lloyd iterations after k-means++ seeding
  int seeding_trials = 3;            ///< greedy k-means++ candidates per centre (1 = plain)
  std::size_t seeding_cells = 2048;  ///< k-means++ and Lloyd run on a random sample of this many cells
  /// The E-step takes a group's cells in blocks of at most this many (1..256), each block scored
  /// against the components within reach of its own bounding box (see detail/em_estep.hpp).
  std::size_t block_cells = 256;
  double truncation_nats = 12.0;  ///< responsibility truncation (see file comment)
  /// A cell is only evaluated against components whose mean +- reach_sigmas * sigma box (per axis)
  /// overlaps the bounding box of the cells sharing its best component (see detail/em_estep.hpp).
  /// 2.5 (was 3): ~5 % less fit time at 320x240, likelihood unchanged within the seed-to-seed spread
  /// over 20 seeds (docs/benchmarks.md); 2 costs 0.02 nats.
  double reach_sigmas = 2.5;
  /// A component whose effective point count falls below this is collapsed: it is re-seeded at the
  /// worst-explained point (up to max_reseeds times per fit), then dropped if it collapses again.
  double min_component_points = 3.0;
  int max_reseeds = 200;
  /// Adaptive over-relaxed EM: each step goes eta times as far as the EM update, eta growing by
  /// overrelaxation_growth (up to overrelaxation_max) while the likelihood rises, reset to 1 otherwise.
  bool overrelaxation = true;
  double overrelaxation_growth = 1.5;
  double overrelaxation_max = 3.0;
  /// Split-and-merge moves (detail/em_split_merge.hpp): every split_merge_every iterations, from
  /// iteration split_merge_first on and not within the last split_merge_last iterations of the cap, up
  /// to split_merge_moves moves (0 = off) merge the cheapest pair of components and split the one whose
  /// hard-assignment split gains most, when the gain exceeds the cost by split_merge_min_gain nats/point.
  /// 2 by default: at 320x240, K = 100, 30 iterations, the worst of 20 seeds went from ~0.07 to 0.038
  /// nats/point below the reference EM, the mean from 0.03 below to 0.002 above (docs/benchmarks.md).
  int split_merge_moves = 2;
  int split_merge_first = 6;
  int split_merge_every = 6;
  int split_merge_last = 6;
  double split_merge_min_gain = 2e-4;
  std::uint64_t seed = 1;  ///< seeding (the same seed and input give the same mixture)

  /// @throws std::invalid_argument naming the field that is out of range.
  void validate() const;
};

struct FitResult {
  GaussianMixture mixture;          ///< support_size = number of input points
  int iterations = 0;               ///< EM iterations run
  bool converged = false;           ///< tolerance reached before the cap
  std::size_t points_used = 0;      ///< points the EM ran on
  std::size_t cells = 0;            ///< point cells the fast EM ran on (= points for the reference)
  double fit_log_likelihood = 0.0;  ///< mean log-likelihood on the points used, at the last E-step
  int reseeded = 0;                 ///< collapsed components re-seeded
  int dropped = 0;                  ///< components dropped (K returned = components - dropped)
  int split_merge_moves = 0;        ///< split-and-merge moves applied
  std::size_t pairs_evaluated = 0;  ///< cell-component pairs the E-steps evaluated, all iterations
};

/// @brief The fast fitter (see the file comment), keeping its working memory between frames.
class GmmFitter {
 public:
  /// @throws std::invalid_argument when the options are invalid.
  explicit GmmFitter(const EmOptions& options = {});
  ~GmmFitter();
  GmmFitter(GmmFitter&&) noexcept;
  GmmFitter& operator=(GmmFitter&&) noexcept;

  /// @throws std::invalid_argument when a point is not finite or K exceeds the number of points.
  [[nodiscard]] FitResult fit(const sensors::PointCloud& points);
  [[nodiscard]] const EmOptions& options() const { return options_; }

 private:
  struct Workspace;
  struct EmRun;
  void run_level(const detail::PointCells& cells, int max_iterations, EmRun& run);
  [[nodiscard]] bool split_merge_due(int it, int max_iterations, bool converged) const;
  [[nodiscard]] bool try_split_merge(const detail::PointCells& cells, std::vector<Gaussian>& comps,
                                     FitResult& result);
  EmOptions options_;
  std::unique_ptr<Workspace> ws_;
};

/// Fast fit with a one-off GmmFitter (see the file comment).
/// @throws std::invalid_argument when options are invalid, a point is not finite, or K exceeds the
///         number of points.
[[nodiscard]] FitResult fit_gmm(const sensors::PointCloud& points, const EmOptions& options = {});

namespace detail {
/// Checks shared by both fitters. @throws std::invalid_argument.
void check_fit_input(const sensors::PointCloud& points, const EmOptions& options);
}  // namespace detail

}  // namespace speleo::gmm
