#pragma once
/// @file planner_config.hpp
/// @brief An exploring robot's planner settings as a robot or mission file gives them (planner_yaml.hpp
/// reads them): the explorer's options plus how a robot drives the explorer.

#include <cstdint>

#include "speleo/planning/explorer.hpp"

namespace speleo::planning {

/// @brief An exploring robot's planner settings: the explorer's options plus how the robot drives them.
struct PlannerConfig {
  ExplorerOptions explorer;  ///< explorer.rank.robot_id is set by the robot, not read
  std::uint64_t seed = 1;
  double lead_s = 0.3;  ///< seconds of the team clock between a cycle's start and its plan's start
  /// Stagger the team's planning slots on the team clock by rank (robot_agent): of N robots, the i-th in
  /// rank order plans at phase i x replan_period / N, so over a link with latency each robot plans against
  /// its peers' newest plans rather than at the same instant as they do (explorer.hpp, "Planning slots").
  bool stagger = true;
};

}  // namespace speleo::planning
