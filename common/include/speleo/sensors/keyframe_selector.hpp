#pragma once
/// @file keyframe_selector.hpp
/// @brief Keyframe selection by field-of-view overlap (paper §2.1, "Keyframe GMMs").
///
/// A view is a keyframe when the share of its own frustum volume that earlier keyframes already cover is
/// below lambda. The first view is always a keyframe; accepted keyframes are remembered.
///
/// How several earlier keyframes combine (OverlapCombination):
/// - max_pairwise (default): the largest pairwise fraction overlap_volume(view, k) / volume(view). Exact
///   (polyhedron intersection), cheap (one clip sequence per nearby keyframe), and conservative in the sense
///   of never over-stating coverage: it is a lower bound of the union's share, so a view is only dropped when
///   a single earlier keyframe alone covers at least lambda of it. Views covered jointly by several
///   keyframes may still become keyframes.
/// - union_estimate: the share of the view inside the union of earlier keyframes, estimated on a fixed
///   deterministic quasi-random (Halton, bases 2, 3, 5) set of union_samples points spread uniformly over
///   the view. It is deterministic (same answer for the same input) and costs union_samples containment
///   tests per nearby keyframe. Accuracy at the default 4096 points: within about +-0.005 of the true
///   covered share (worst 0.0047 over 60 random single-keyframe pairs against the exact fraction, within
///   0.003 of 150k-point Monte Carlo along a test trajectory; the tests assert +-0.015). Raise
///   union_samples for a finer estimate (the cost grows linearly).
///
/// Spatial pruning: only keyframes whose bounding spheres meet the view's are compared (exact: the others
/// cannot overlap). With max_compared > 0 only that many of them, nearest bounding-sphere centres first,
/// are compared; this is lossy (may under-state overlap, giving extra keyframes) but bounds the cost.

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "speleo/sensors/frustum.hpp"

namespace speleo::sensors {

/// @brief How the overlaps with several earlier keyframes are combined into one fraction.
enum class OverlapCombination {
  max_pairwise,    ///< largest exact pairwise fraction (default; see file comment)
  union_estimate,  ///< quasi-Monte-Carlo share of the view inside the union of earlier keyframes
};

/// @brief Options of KeyframeSelector.
struct KeyframeSelectorOptions {
  double lambda = 0.6;  ///< in (0, 1]; a view is a keyframe when its covered fraction is < lambda
  OverlapCombination combination = OverlapCombination::max_pairwise;
  std::size_t max_compared = 0;      ///< 0: every nearby keyframe; else at most this many, nearest first
  std::size_t union_samples = 4096;  ///< sample points for union_estimate (>= 1)

  /// @throws std::invalid_argument naming the field that is out of range.
  void validate() const;
};

/// @brief The outcome of considering one view.
struct KeyframeDecision {
  bool is_keyframe = false;
  double overlap_fraction = 0.0;  ///< covered share of the view (combined as the options say), in [0, 1]
  std::size_t compared = 0;       ///< earlier keyframes actually compared against
};

/// @brief Decides which views become keyframes and remembers the accepted ones.
class KeyframeSelector {
 public:
  /// @throws std::invalid_argument when the options are out of range.
  explicit KeyframeSelector(KeyframeSelectorOptions options = {});

  /// @brief Decides whether @p view is a keyframe; if it is, it is remembered.
  [[nodiscard]] KeyframeDecision consider(const Frustum& view);
  /// @brief The decision consider() would make, without remembering anything.
  [[nodiscard]] KeyframeDecision evaluate(const Frustum& view) const;

  [[nodiscard]] const std::vector<Frustum>& keyframes() const { return keyframes_; }
  [[nodiscard]] const KeyframeSelectorOptions& options() const { return options_; }
  /// @brief Forgets every keyframe (the next view is a keyframe again).
  void clear() { keyframes_.clear(); }

 private:
  [[nodiscard]] std::vector<const Frustum*> candidates(const Frustum& view) const;
  [[nodiscard]] double union_fraction(const Frustum& view, const std::vector<const Frustum*>& near) const;

  KeyframeSelectorOptions options_;
  std::vector<Eigen::Vector3d> unit_samples_;  ///< Halton points in [0, 1)^3, fixed at construction
  std::vector<Frustum> keyframes_;
};

}  // namespace speleo::sensors
