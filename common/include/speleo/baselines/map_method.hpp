#pragma once
/// @file map_method.hpp
/// @brief Which map a mission's robots build and share (issue 7 item 3): the paper's GMMs, or one of its two
/// baselines carried over the same DDS links as change sets.

#include <optional>
#include <string_view>

namespace speleo::baselines {

/// `method:` of a mission / robot / mothership config.
enum class MapMethod {
  kGmm,  ///< keyframe GMMs on speleo/keyframes (the paper's method)
  kOg,   ///< dense log-odds occupancy-grid change sets (8 N + 24 bytes) on speleo/og_changes
  kOm,   ///< OctoMap change sets (.ot streams) on speleo/octomap_changes
};

/// "gmm", "og", "om".
[[nodiscard]] constexpr std::string_view to_string(MapMethod m) {
  switch (m) {
    case MapMethod::kGmm:
      return "gmm";
    case MapMethod::kOg:
      return "og";
    case MapMethod::kOm:
      return "om";
  }
  return "gmm";
}

/// The method named @p s ("gmm", "og" or "om"), or nothing.
[[nodiscard]] constexpr std::optional<MapMethod> parse_map_method(std::string_view s) {
  if (s == "gmm") return MapMethod::kGmm;
  if (s == "og") return MapMethod::kOg;
  if (s == "om") return MapMethod::kOm;
  return std::nullopt;
}

}  // namespace speleo::baselines
