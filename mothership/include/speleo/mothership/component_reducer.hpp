#pragma once
/// @file component_reducer.hpp
/// @brief Component reduction of the global map: where keyframes overlap, a new Gaussian that nearly
/// duplicates one already in the map is merged into it, so the map grows with explored volume rather than
/// with flight time.
///
/// Criterion. For components i (existing) and j (new) with masses m_i, m_j (weight x support: the number of
/// points each stands for), a = m_i / (m_i + m_j), b = 1 - a, the moment-preserving merge is
///     mu = a mu_i + b mu_j,   Sigma = a Sigma_i + b Sigma_j + a b (mu_i - mu_j)(mu_i - mu_j)^T,
/// and its cost is Runnalls' upper bound on the KL divergence of the merge (Runnalls 2007), normalised by
/// the pair's mass:
///     cost = 0.5 [ log|Sigma| - a log|Sigma_i| - b log|Sigma_j| ]   (nats, >= 0, 0 iff identical).
/// j is merged into the i of least cost when cost <= max_divergence. Candidates i are found with a spatial
/// hash of the means (cells of hash_cell_m, the 2 x 2 x 2 cells nearest mu_j: every mean within half a cell),
/// gated by an isotropic Mahalanobis test |mu_i - mu_j|^2 <= gate (tr Sigma_i + tr Sigma_j) before the cost
/// is computed, and never come from j's own keyframe (EM already separated those). Merges only ever go new ->
/// existing, so the work per keyframe is K times the candidates in 8 cells, and the result depends only on
/// the order of keyframes.
///
/// Layout (for speed: fusion is bound by memory latency, the candidate scan of a map of ~10^5-10^6
/// components). Each cell keeps, next to a component's index, a copy of what the gate needs (mean, trace,
/// keyframe: 24 bytes), so the scan over a cell reads one contiguous array instead of one 136-byte component
/// per candidate. Cells live in an open-addressing table (linear probing, power-of-two capacity, at most
/// half full). A query first computes its 8 cells and prefetches their table slots, then their candidate
/// arrays, then gathers the gate's survivors and prefetches those components before it computes any merge
/// cost, so the cache misses overlap instead of queueing; prefetch() lets the caller start the next query's
/// table lookups early. The copies are refreshed whenever a merge changes a component (mean, trace,
/// keyframe), so the decisions are exactly those of a scan over the components themselves.

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "speleo/mothership/mothership_options.hpp"

namespace speleo::mothership {

/// @brief One Gaussian of the global map (mission frame) and where it came from.
struct MapComponent {
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  Eigen::Matrix3f cov = Eigen::Matrix3f::Identity();
  double mass = 0.0;           ///< points it stands for (sum over merged constituents)
  float log_det = 0.0f;        ///< log|cov|
  float trace = 0.0f;          ///< tr cov
  std::uint32_t keyframe = 0;  ///< index of the keyframe whose sensor origin raytraces it (heaviest part)
  std::uint32_t robot_id = 0;  ///< robot of that keyframe (colour, per-robot views)
  std::uint32_t merges = 1;    ///< constituents merged into it (1: never merged)
  std::uint64_t cell = 0;      ///< spatial hash cell of the mean
};

/// Normalised Runnalls merge cost of @p i and @p j (see the file comment), nats.
[[nodiscard]] double merge_cost(const MapComponent& i, const MapComponent& j);
/// The moment-preserving merge of @p j into @p i (keyframe and robot of the heavier one).
void merge_into(MapComponent& i, const MapComponent& j);
/// Fills log_det and trace from cov. false when cov is not positive definite.
[[nodiscard]] bool refresh_derived(MapComponent& c);

/// @brief The spatial hash over the components' means, and the reduction step.
class ComponentReducer {
 public:
  explicit ComponentReducer(const ReductionOptions& options) : options_(options) {}

  /// Adds @p c to @p components, or merges it into an existing one (criterion above). Returns true when
  /// merged. @p c must have refresh_derived() done.
  bool insert(std::vector<MapComponent>& components, MapComponent c);
  /// A hint: starts loading the table slots a later insert() of a component with mean @p mean will read.
  void prefetch(const Eigen::Vector3f& mean) const;
  /// A hint, one step later (after prefetch()): starts loading those cells' candidates.
  void prefetch_cells(const Eigen::Vector3f& mean);
  [[nodiscard]] const ReductionOptions& options() const { return options_; }
  [[nodiscard]] std::uint64_t cell_of(const Eigen::Vector3f& p) const;
  /// Bytes the hash holds (cells, their candidates, the table).
  [[nodiscard]] std::size_t memory_bytes() const;

 private:
  /// What the gate reads of a component, kept in its cell.
  struct Candidate {
    Eigen::Vector3f mean;
    float trace = 0.0f;
    std::uint32_t keyframe = 0;
    std::uint32_t index = 0;  ///< into the components
  };
  using Cell = std::vector<Candidate>;
  struct Slot {
    std::uint64_t key = 0;
    bool used = false;
    Cell cell;
  };

  /// The cell with key @p key, or nullptr (valid until a cell is created).
  [[nodiscard]] Cell* find_cell(std::uint64_t key);
  /// The cell with key @p key, created empty when absent.
  [[nodiscard]] Cell& cell(std::uint64_t key);
  void grow_table();
  /// The keys of the 2 x 2 x 2 cells nearest @p mean.
  [[nodiscard]] std::array<std::uint64_t, 8> nearest_cells(const Eigen::Vector3f& mean) const;
  /// Refreshes component @p index's candidate after a merge, moving it when its cell changed.
  void update(const MapComponent& c, std::uint32_t index, std::uint64_t old_cell);

  ReductionOptions options_;
  std::vector<Slot> slots_;  ///< open-addressing table of the cells
  std::size_t cell_count_ = 0;
  std::vector<std::uint32_t> survivors_;  ///< scratch: candidates that passed the gate
};

}  // namespace speleo::mothership
