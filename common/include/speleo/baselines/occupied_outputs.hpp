#pragma once
/// @file occupied_outputs.hpp
/// @brief The occupied-voxel files of a fused baseline map, written the same way by the robot agent
/// (BaselineAgent::write_outputs) and the mothership (BaselineReceiver::export_to).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>

#include "speleo/baselines/change_set_fusion.hpp"

namespace speleo::baselines {

/// @brief Writes @p fusion's occupied voxels into @p dir: `baseline_occupied.ply` (the fused occupied
/// voxels' centres, mission frame, at @p resolution) and `baseline_occupied_keys.csv` (`map,x,y,z`: the
/// fused occupied keys as map `fused`, then each source's own occupied keys under its id), each atomically.
/// Returns how many voxels the fused map calls occupied.
/// @throws std::runtime_error naming the file when writing fails.
std::size_t write_occupied_outputs(const ChangeSetFusion& fusion, double resolution,
                                   const std::filesystem::path& dir);

/// @brief What a `baseline_occupied_keys.csv` holds: the fused map's occupied voxels and each source's own.
struct OccupiedKeys {
  VoxelSet fused;
  std::map<std::uint32_t, VoxelSet> by_source;
};

/// @brief Reads a `baseline_occupied_keys.csv` as write_occupied_outputs writes it.
/// @throws io::ReadError naming the file and the row that is not `map,x,y,z` (map `fused` or a source id,
/// keys within the packable range).
[[nodiscard]] OccupiedKeys read_occupied_keys(const std::filesystem::path& file);

}  // namespace speleo::baselines
