#pragma once
/// @file global_map.hpp
/// @brief The mothership's global GMM map in the mission frame: every fused keyframe's record and the
/// (reduced) components, with the queries the exports and operators need.

#include <array>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "speleo/gmm/gaussian_mixture.hpp"
#include "speleo/gmm/keyframe.hpp"
#include "speleo/mothership/component_reducer.hpp"
#include "speleo/occupancy/occupancy_grid.hpp"

namespace speleo::mothership {

/// @brief A fused keyframe.
struct KeyframeRecord {
  std::uint32_t robot_id = 0;
  std::uint64_t sequence_number = 0;
  std::uint64_t stamp_ns = 0;
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();  ///< sensor position, mission frame
  std::uint32_t support = 0;
  std::uint32_t components_in = 0;     ///< components the keyframe brought
  std::uint32_t components_added = 0;  ///< of those, not merged into existing ones
};

/// @brief Axis-aligned box, metres. Empty (min > max) when nothing is in it.
struct Box {
  Eigen::Vector3f min = Eigen::Vector3f::Constant(1.0f);
  Eigen::Vector3f max = Eigen::Vector3f::Constant(-1.0f);
  [[nodiscard]] bool empty() const { return (min.array() > max.array()).any(); }
  void extend(const Eigen::Vector3f& p);
};

/// @brief The map's contents, copyable as a snapshot for exports (queries work on it).
struct MapData {
  std::vector<MapComponent> components;
  std::vector<KeyframeRecord> keyframes;

  /// Components as a mixture (weights = mass / total, support = sum of keyframe supports), optionally only
  /// those whose (heaviest) robot is @p robot_id. Pose: identity (mission frame).
  [[nodiscard]] gmm::KeyframeGmm mixture(std::optional<std::uint32_t> robot_id = std::nullopt) const;
  /// Box of the component means and the keyframes' sensor origins.
  [[nodiscard]] Box bounds() const;
  /// Box of the component means only.
  [[nodiscard]] Box mean_bounds() const;
  /// 64-bit FNV-1a digest of every component's and keyframe record's bytes (equal maps, equal digests).
  [[nodiscard]] std::uint64_t digest() const;
};

/// @brief Points drawn from the map, each with the robot of its component.
struct SampledPoints {
  std::vector<Eigen::Vector3f> points;
  std::vector<std::uint32_t> robot_ids;
};

/// @p count points drawn from the map's mixture (component by mass, then mu + L z).
[[nodiscard]] SampledPoints sample_points(const MapData& map, std::size_t count, std::mt19937_64& rng,
                                          std::optional<std::uint32_t> robot_id = std::nullopt);

/// @brief An occupancy query: a box, a resolution, the raytracing limits.
struct OccupancyQuery {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Ones();
  double resolution = 0.1;
  double max_range = 10.0;
  std::uint32_t max_points_per_keyframe = 0;  ///< 0: the keyframe's support size
  std::uint64_t max_voxels = 50'000'000;
  std::optional<std::uint32_t> robot_id;  ///< only this robot's components
  std::uint64_t seed = 1;
  /// Voxel boundaries at anchor + k resolution (0: OctoMap's; a ground-truth grid's origin to score on it).
  Eigen::Vector3d lattice_anchor = Eigen::Vector3d::Zero();
};

/// Occupancy over the query's box as the robots build it: per keyframe, its components' points (mass /
/// merges each, scaled to the cap) are sampled and inserted as one batch of rays from its sensor origin.
/// The grid's lattice is anchored at 0 (OctoMap's voxel boundaries). @throws std::invalid_argument when the
/// box is empty or over max_voxels.
[[nodiscard]] occupancy::OccupancyGrid occupancy_in_box(const MapData& map, const OccupancyQuery& query);

/// @brief What fusing one keyframe did.
struct FuseStats {
  std::uint32_t added = 0;
  std::uint32_t merged = 0;
};

/// @brief The global map: keyframes are fused in arrival order (deterministic: the same keyframes in the same
/// order give the same map, bit for bit).
class GlobalMap {
 public:
  explicit GlobalMap(const ReductionOptions& options = {}) : reducer_(options) {}

  /// Fuses @p kf (already in the mission frame, valid) from @p robot_id.
  FuseStats add_keyframe(std::uint32_t robot_id, std::uint64_t sequence_number, std::uint64_t stamp_ns,
                         const gmm::KeyframeGmm& kf);

  [[nodiscard]] const MapData& data() const { return data_; }
  [[nodiscard]] std::size_t component_count() const { return data_.components.size(); }
  [[nodiscard]] std::size_t keyframe_count() const { return data_.keyframes.size(); }
  /// Bytes the map holds (components, keyframe records, the spatial hash).
  [[nodiscard]] std::size_t memory_bytes() const;

 private:
  ComponentReducer reducer_;
  MapData data_;
};

}  // namespace speleo::mothership
