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

#include <cstdint>
#include <unordered_map>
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
  [[nodiscard]] const ReductionOptions& options() const { return options_; }
  [[nodiscard]] std::uint64_t cell_of(const Eigen::Vector3f& p) const;

 private:
  void move_cell(std::uint32_t index, std::uint64_t from, std::uint64_t to);

  ReductionOptions options_;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells_;
};

}  // namespace speleo::mothership
