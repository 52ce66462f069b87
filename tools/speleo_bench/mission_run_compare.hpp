#pragma once
/// @file mission_run_compare.hpp
/// @brief `speleo-bench evaluate --mission M.yaml --run DIR`: an end-to-end check of a real mission run
/// (`speleo-mission run M.yaml --output DIR`, robots and mothership over DDS) against the offline flight of
/// the same file. Per robot: the change sets (og / om) or keyframes (gmm) it published against the offline
/// ones, bytes net of the chunk headers (24 B per chunk beyond the first of a change set); at the
/// mothership: each robot's map as received (its own occupied voxels) against that robot's offline final
/// map, voxel for voxel, and the fused map scored against the simulator's ground truth; with a relay, the
/// Earth station's rebuilt map the same way (what the link delivered).

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "mission_results.hpp"
#include "speleo/baselines/occupied_outputs.hpp"

namespace speleo::bench::mission_eval {

/// A Fidelity as mission_table.json writes it.
[[nodiscard]] nlohmann::json fidelity_json(const Fidelity& f);

/// @brief What a mission run left in its output folder (mission.json, robots/<id>/stats.json,
/// mothership/summary.json, mothership/baseline_occupied_keys.csv and, when the mission had a relay,
/// earth/baseline_occupied_keys.csv).
struct MissionRun {
  struct Robot {
    std::uint64_t bytes_published = 0;  ///< og/om: 8 n + 24 per chunk (or .ot bytes); gmm: samples
    std::uint64_t messages = 0;         ///< change sets or keyframes published
    std::uint64_t chunks = 0;           ///< og/om: chunks published
  };
  std::filesystem::path dir;
  std::string method;       ///< gmm, og, om
  double resolution = 0.0;  ///< og/om: the baseline map's voxel edge
  std::map<std::uint32_t, Robot> robots;
  std::uint64_t mothership_bytes_received = 0;
  baselines::OccupiedKeys mothership;            ///< og/om: mothership/baseline_occupied_keys.csv
  std::optional<baselines::OccupiedKeys> earth;  ///< og/om with a relay: earth/baseline_occupied_keys.csv
};

/// Reads the run folder. @throws io::ReadError naming the file and the field that is missing or wrong.
[[nodiscard]] MissionRun read_mission_run(const std::filesystem::path& dir);

/// The comparison as JSON (`end_to_end.json`): per robot offline vs run, and the fused map's fidelity
/// against @p surface / @p truth of the run's resolution (@p at: the offline results at that resolution;
/// nullptr for gmm).
[[nodiscard]] nlohmann::json compare_mission_run(const MissionRun& run, const MissionResults& offline,
                                                 const ResolutionResult* at,
                                                 const baselines::VoxelSet& surface,
                                                 const baselines::VoxelSet& truth);

}  // namespace speleo::bench::mission_eval
