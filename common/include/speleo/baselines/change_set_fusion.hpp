#pragma once
/// @file change_set_fusion.hpp
/// @brief Fuses the baselines' change sets from several sources (robots) into one voxel map.
///
/// A baseline change set carries each changed voxel's *current* log-odds in its sender's map, not a
/// delta (og_codec.hpp, octomap_baseline.hpp). So each source's latest value per voxel is kept apart, and
/// the fused value of a voxel is the sum of its sources' values clamped to the sensor model's bounds:
/// independent evidence adds in log-odds, as OctoMap fuses scans; one source alone gives exactly its own
/// map. Voxels are keys of one lattice (anchor 0, the mission frame), as every sender uses.

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <unordered_map>
#include <vector>

#include "speleo/baselines/fidelity.hpp"
#include "speleo/occupancy/sparse_occupancy_map.hpp"

namespace speleo::baselines {

/// @brief The fused value's bounds and occupancy threshold (octomap::OcTree defaults, log-odds).
struct FusionModel {
  float clamp_min = -2.0f;  ///< logit(0.1192)
  float clamp_max = 3.5f;   ///< logit(0.971)
  float occupied = 0.0f;    ///< occupied when the fused value >= this (OcTree's 0.5 threshold)
};

/// The bounds of occupancy::OccupancyGridOptions' default sensor model (OctoMap's), as the senders use.
[[nodiscard]] FusionModel default_fusion_model();

/// @brief Per-source voxel values and their fused sum (see the file comment). Not thread-safe.
class ChangeSetFusion {
 public:
  explicit ChangeSetFusion(FusionModel model = default_fusion_model()) : model_(model) {}

  /// Sets @p source's value of each voxel (its latest; keys outside the packable range are skipped and
  /// counted). Returns how many voxels were applied.
  std::size_t apply(std::uint32_t source, std::span<const occupancy::KeyedLogOdds> voxels);

  /// Fused value of a voxel, 0 when no source has it.
  [[nodiscard]] float fused(const occupancy::VoxelKey& key) const;
  /// Voxels whose fused value is occupied, from every source (sorted packed keys).
  [[nodiscard]] VoxelSet occupied() const;
  /// Voxels @p source alone calls occupied (its own map; sorted packed keys).
  [[nodiscard]] VoxelSet occupied_of(std::uint32_t source) const;
  /// Every voxel some source holds, with its fused value, in key_less order.
  [[nodiscard]] std::vector<occupancy::KeyedLogOdds> fused_voxels() const;
  /// Voxels held per source.
  [[nodiscard]] std::map<std::uint32_t, std::size_t> voxels_per_source() const;
  /// Voxels outside the packable key range refused by apply().
  [[nodiscard]] std::size_t refused() const { return refused_; }
  [[nodiscard]] const FusionModel& model() const { return model_; }

 private:
  using Values = std::unordered_map<std::uint64_t, float>;
  FusionModel model_;
  std::map<std::uint32_t, Values> sources_;
  std::size_t refused_ = 0;
};

}  // namespace speleo::baselines
