#pragma once
/// @file explore_bench.hpp
/// @brief `speleo-bench explore`: the exploration experiments of issue 8 (item 5). `--mode fast` runs the
/// DDS-free discrete-event team (speleo/explore/exploration_team.hpp) for every method x rate x trial and
/// writes, into --output: time_to_coverage.json ({"<method>": {"<rate Mbit/s | unlimited>": {"25":
/// {"mean": s, "ci95": s}, "50", "75", "85"}}}; ci95 null for a single trial), summary.json (options,
/// how many trials reached each level, per-trial collisions, bytes, plans, CPU time), trials/*.csv (the
/// coverage curve and each robot's bytes sent and received), plots/*.png. `--mode dds` runs each trial as
/// a real mission of speleo-robot processes and a mothership over Fast DDS on this machine, scored from
/// what the robots record (explore_dds.hpp); `--mode tc` the same with every process in its own network
/// namespace and each robot's link shaped by Linux tc tbf instead of a flow controller (root needed).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace speleo::bench {

struct ExploreBenchOptions {
  std::size_t robots = 2;
  std::vector<std::string> methods = {"gmm", "og"};
  std::vector<std::string> rates = {"0.25", "0.1", "unlimited"};  ///< Mbit/s per robot, or unlimited
  int trials = 40;
  double duration_s = 700.0;
  std::string mode = "fast";
  std::uint64_t seed = 1;  ///< trial k uses seed + k
  std::string world = "procedural:seed=7,length=150,branches=2,chambers=1";
  std::size_t budget = 40;           ///< MCTS iterations per planning cycle
  double frame_rate_hz = 2.0;        ///< depth frames per robot
  double truth_resolution_m = 0.25;  ///< ground-truth voxels for coverage
  std::filesystem::path output;
  bool quiet = false;
  // --mode dds
  std::uint32_t domain_id = 180;  ///< DDS domain of the trials' missions
  double time_scale = 1.0;        ///< team seconds per wall second (< 1: slow motion on a loaded machine)
  double margin_s = 60.0;         ///< wall seconds a trial may run beyond duration / time_scale
  std::filesystem::path robot_executable;       ///< empty: the build's speleo-robot
  std::filesystem::path mothership_executable;  ///< empty: the build's speleo-mothership
  // --mode tc (as dds, each process in its own network namespace, links shaped by tc tbf)
  std::string netns_prefix = "splexp";     ///< namespaces PREFIX-br, PREFIX-robot<ID>, PREFIX-mothership
  std::string netns_subnet = "10.77.200";  ///< bridge at SUBNET.1, robot i at SUBNET.(10 + i), mothership .20
  std::filesystem::path netns_script;      ///< empty: the source tree's deploy/netns/speleo-netns.sh
};

/// Runs the sweep; returns the process exit code (2: bad option or a mode this command does not run).
[[nodiscard]] int run_explore_bench(const ExploreBenchOptions& options);

}  // namespace speleo::bench
