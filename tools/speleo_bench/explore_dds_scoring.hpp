#pragma once
/// @file explore_dds_scoring.hpp
/// @brief `speleo-bench explore --mode dds | tc`: one trial scored from its robots' own logs
/// (explore_dds.hpp's "Scoring"): coverage curve, bytes, positions, lateness, and the ground-truth contacts
/// from flown.csv.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "explore_bench.hpp"
#include "speleo/explore/exploration_team.hpp"

namespace speleo::bench {

/// One robot's logs from its output folder.
struct RobotLogs {
  std::uint32_t id = 0;
  std::vector<std::vector<double>> frames;  // frame,due_team_s,done_team_s,rays,new_voxels
  std::vector<std::vector<double>> voxels;  // frame,index
  std::vector<std::vector<double>> link;    // team_s,bytes_sent,bytes_received
  std::vector<std::vector<double>> flown;   // team_s,x,y,z (from unix_s,team_s,x,y,z,yaw)
  nlohmann::json stats;
};

/// @throws io::ReadError naming the file when a log is missing or malformed.
[[nodiscard]] RobotLogs read_robot(const std::filesystem::path& dir, std::uint32_t id);

struct Scored {
  explore::TrialResult result;
  nlohmann::json robots = nlohmann::json::array();
  double t0 = 0.0;  ///< team time zero: the earliest robot's first frame
};

/// The team's coverage curve, bytes, positions, lateness and contacts from the robots' logs.
/// @throws io::ReadError when the logs disagree with each other or with the ground truth's lattice.
[[nodiscard]] Scored score(const explore::ExplorationWorld& world, const std::vector<RobotLogs>& logs,
                           const ExploreBenchOptions& o, const std::filesystem::path& run_dir);

/// The mothership's count of bytes received per robot (summary.json; og: its baseline section); null when
/// it left no summary.
[[nodiscard]] nlohmann::json mothership_bytes(const std::filesystem::path& run_dir,
                                              const std::string& method);

}  // namespace speleo::bench
