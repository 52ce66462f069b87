#pragma once
/// @file mission_results.hpp
/// @brief What `speleo-bench evaluate --mission` measured (shared by the simulation and the report).

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "speleo/baselines/fidelity.hpp"

namespace speleo::bench::mission_eval {

/// Shares of the flight at which cumulative bytes are reported (the paper's 25, 50, 75, 100 %).
inline constexpr std::array<double, 4> kCheckpoints = {0.25, 0.50, 0.75, 1.00};

/// One map message a robot sends: when (mission time, s) and how many bytes.
struct Message {
  double time_s = 0.0;
  std::uint32_t robot = 0;
  std::uint64_t bytes = 0;
};

/// Cumulative bytes of @p messages sent at or before each checkpoint of a flight of @p flight_s.
[[nodiscard]] std::array<std::uint64_t, 4> cumulative_bytes(const std::vector<Message>& messages,
                                                            double flight_s);

/// @brief Occupancy fidelity of a map against the simulator's ground truth (see docs/evaluation.md).
struct Fidelity {
  std::size_t predicted = 0;   ///< voxels the map calls occupied (P)
  std::size_t on_surface = 0;  ///< |P ∩ M|, M = voxels the world's mesh overlaps
  std::size_t truth = 0;       ///< |T|, T = M ∩ voxels a noise-free ray of the flight ended in
  std::size_t found = 0;       ///< |P ∩ T|
  double precision = 0.0;      ///< on_surface / predicted
  double recall = 0.0;         ///< found / truth
  double f1 = 0.0;             ///< harmonic mean of the two
};

/// Scores @p predicted against the mesh voxels @p surface and the seen truth @p truth (all normalised).
[[nodiscard]] Fidelity score_fidelity(const baselines::VoxelSet& predicted,
                                      const baselines::VoxelSet& surface, const baselines::VoxelSet& truth);

/// @brief One baseline (OG or OM) at one resolution.
struct BaselineResult {
  std::vector<Message> messages;        ///< one change set per frame that changed something
  Fidelity fidelity;                    ///< of the union of the robots' final maps
  std::uint64_t final_model_bytes = 0;  ///< OM: the full .ot of each robot's final map, summed; OG: 8 N + 24
  /// OM: how its trees were built ("insertPointCloud" or "change sets"); OG: empty.
  std::string tree;
  /// OM: its trees' occupied voxels equal the OG maps' (the parity OctoMap's sensor model promises).
  bool occupancy_equals_og = false;
  /// OM: the .ot streams its trees serialise to, summed (equals final_model_bytes when the trees hold
  /// exactly the OG maps' voxels).
  std::uint64_t tree_stream_bytes = 0;
};

struct ResolutionResult {
  double resolution = 0.0;
  std::string label;  ///< "0.025"
  BaselineResult og, om;
  Fidelity gmm;                    ///< occupancy reconstructed from the decoded paper-form keyframes
  std::size_t surface_voxels = 0;  ///< |M|
  std::size_t truth_voxels = 0;    ///< |T|
  /// Each robot's own final map's occupied voxels (OG map, OM tree): what a receiver holds of it.
  std::map<std::uint32_t, baselines::VoxelSet> og_by_robot, om_by_robot;
};

struct RobotSummary {
  std::uint32_t id = 0;
  std::size_t frames = 0;
  std::size_t frames_skipped = 0;  ///< too few points to fit K components (no keyframe considered)
  std::size_t keyframes = 0;
  double start_s = 0.0;  ///< start delay
  double end_s = 0.0;    ///< mission time of its last frame
};

struct MissionResults {
  std::string mission;
  std::string world;
  double flight_s = 0.0;  ///< mission time of the last frame of any robot
  double link_bits_per_second = 0.0;
  int components = 0;
  std::vector<RobotSummary> robots;
  std::vector<Message> gmm_paper, gmm_compact;  ///< one per keyframe
  std::vector<ResolutionResult> resolutions;
};

/// Writes mission_table.json, mission_table.md and the PNG plots into @p folder; returns the Markdown.
std::string write_mission_report(const MissionResults& results, const std::filesystem::path& folder);

/// Writes every message of the flight as the relay's offered load (`offered_s,class,robot_id,bytes`, time
/// order; speleo-relay des --products FILE) into @p folder: gmm_paper.csv, gmm_compact.csv and, per
/// resolution R, og_R.csv and om_R.csv.
void write_mission_products(const MissionResults& results, const std::filesystem::path& folder);

}  // namespace speleo::bench::mission_eval
