#include "speleo/sensors/keyframe_selector.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace speleo::sensors {
namespace {

/// Radical inverse of @p index in @p base (van der Corput), in [0, 1).
double radical_inverse(std::size_t index, std::size_t base) {
  double result = 0.0;
  double scale = 1.0 / static_cast<double>(base);
  while (index > 0) {
    result += static_cast<double>(index % base) * scale;
    index /= base;
    scale /= static_cast<double>(base);
  }
  return result;
}

/// Halton points 1..n (index 0, the origin, is skipped), shifted to cell centres by half a step of
/// 1 / (2 n) so that no sample sits exactly on the apex or a frustum face.
std::vector<Eigen::Vector3d> halton_points(std::size_t n) {
  std::vector<Eigen::Vector3d> points;
  points.reserve(n);
  const double shift = 0.5 / static_cast<double>(n);
  for (std::size_t i = 1; i <= n; ++i) {
    Eigen::Vector3d s(radical_inverse(i, 2), radical_inverse(i, 3), radical_inverse(i, 5));
    for (int d = 0; d < 3; ++d) s[d] = std::fmod(s[d] + shift, 1.0);
    points.push_back(s);
  }
  return points;
}

}  // namespace

void KeyframeSelectorOptions::validate() const {
  if (!(lambda > 0.0 && lambda <= 1.0)) {
    throw std::invalid_argument("keyframe selector: lambda must be in (0, 1], got " + std::to_string(lambda));
  }
  if (union_samples < 1) throw std::invalid_argument("keyframe selector: union_samples must be >= 1");
  if (combination != OverlapCombination::max_pairwise && combination != OverlapCombination::union_estimate) {
    throw std::invalid_argument("keyframe selector: unknown combination");
  }
}

KeyframeSelector::KeyframeSelector(KeyframeSelectorOptions options) : options_(options) {
  options_.validate();
  if (options_.combination == OverlapCombination::union_estimate) {
    unit_samples_ = halton_points(options_.union_samples);
  }
}

std::vector<const Frustum*> KeyframeSelector::candidates(const Frustum& view) const {
  std::vector<const Frustum*> near;
  for (const auto& k : keyframes_) {
    if (!bounding_spheres_apart(view, k)) near.push_back(&k);
  }
  if (options_.max_compared > 0 && near.size() > options_.max_compared) {
    const Eigen::Vector3d& c = view.bounding_centre();
    const auto by_distance = [&](const Frustum* a, const Frustum* b) {
      return (a->bounding_centre() - c).squaredNorm() < (b->bounding_centre() - c).squaredNorm();
    };
    const auto limit = static_cast<std::ptrdiff_t>(options_.max_compared);
    std::partial_sort(near.begin(), near.begin() + limit, near.end(), by_distance);
    near.resize(options_.max_compared);
  }
  return near;
}

double KeyframeSelector::union_fraction(const Frustum& view, const std::vector<const Frustum*>& near) const {
  std::size_t covered = 0;
  for (const auto& s : unit_samples_) {
    const Eigen::Vector3d x = view.point_from_unit_cube(s);
    if (std::any_of(near.begin(), near.end(), [&](const Frustum* k) { return k->contains(x); })) ++covered;
  }
  return static_cast<double>(covered) / static_cast<double>(unit_samples_.size());
}

KeyframeDecision KeyframeSelector::evaluate(const Frustum& view) const {
  KeyframeDecision d;
  const std::vector<const Frustum*> near = candidates(view);
  d.compared = near.size();
  if (!near.empty()) {
    if (options_.combination == OverlapCombination::union_estimate) {
      d.overlap_fraction = union_fraction(view, near);
    } else {
      for (const Frustum* k : near)
        d.overlap_fraction = std::max(d.overlap_fraction, overlap_fraction(view, *k));
    }
  }
  d.is_keyframe = keyframes_.empty() || d.overlap_fraction < options_.lambda;
  return d;
}

KeyframeDecision KeyframeSelector::consider(const Frustum& view) {
  KeyframeDecision d = evaluate(view);
  if (d.is_keyframe) keyframes_.push_back(view);
  return d;
}

}  // namespace speleo::sensors
