#pragma once
/// @file exploration_team.hpp
/// @brief The discrete-event exploration harness (issue 8, item 5, `--mode fast`): N robots in one
/// process, no DDS, sharing their maps through link models of a given rate.
///
/// Each robot has its own local occupancy grid (robot-centred, rolling), its own planning::Explorer and
/// its own outgoing LinkModel, which every peer hears. Every `step_s` (10 Hz: the odometry rate):
///  1. messages the links delivered by now are applied to every peer's grid: a GMM keyframe (the paper's
///     40 K + 28-byte form, decoded) is sampled and raytraced from its sensor origin
///     (occupancy/gmm_update.hpp); an OG change-set packet (the 8 N + 24-byte form, decoded) sets the
///     cells it carries to the sender's values, placed by lattice key in the receiver's window;
///  2. robots whose replan is due plan, in rank order (so a lower-ranked robot checks this cycle's plans
///     of the higher-ranked ones), each on its own grid, with the inter-robot check against the peers'
///     shared trajectories and latest positions (odometry);
///  3. robots whose frame is due render a depth frame at their pose (the simulator's Embree camera),
///     insert it into their own grid (every pixel_stride-th point) and into the team's coverage, and
///     share it: method gmm: when the frame is a keyframe (KeyframeSelector) its GMM is fitted and queued
///     on the link (reliable, never dropped); method og: the frame's grid change set, split into packets
///     of og_packet_cells cells (one UDP datagram each), offered to the link, which drops the packets
///     that overflow its TBF-like queue (LinkDiscipline::drop);
///  4. every robot moves step_s along its committed motion, and collisions are counted: with the cave
///     (the centre's path crosses the mesh, or a wall lies within body_radius_m along one of 26
///     directions) and between robots (bodies closer than 2 body_radius_m; and the planner's own
///     cylinder model, planning::InterRobotOptions, violated).
/// Every sample_period_s the team's coverage (team_coverage.hpp) and each robot's bytes sent and received
/// are recorded. Trajectories and odometry are not charged to the link (they are tens of bytes).

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "speleo/baselines/og_codec.hpp"
#include "speleo/explore/link_model.hpp"
#include "speleo/explore/time_to_coverage.hpp"
#include "speleo/gmm/em_fit.hpp"
#include "speleo/occupancy/occupancy_grid.hpp"
#include "speleo/planning/explorer.hpp"
#include "speleo/sensors/keyframe_selector.hpp"
#include "speleo/sim/ground_truth.hpp"
#include "speleo/sim/ray_scene.hpp"
#include "speleo/sim/world.hpp"

namespace speleo::explore {

enum class ShareMethod : std::uint8_t { gmm, og };
[[nodiscard]] const char* to_string(ShareMethod method);
/// "gmm" or "og". @throws std::invalid_argument otherwise.
[[nodiscard]] ShareMethod parse_share_method(const std::string& name);

struct TeamOptions {
  std::size_t robots = 2;
  ShareMethod method = ShareMethod::gmm;
  double rate_bytes_per_second = std::numeric_limits<double>::infinity();  ///< per robot; inf: unlimited
  double og_queue_seconds = 0.5;  ///< OG drop queue: max(rate x this, 2 packets) bytes
  std::size_t og_packet_cells = baselines::kOgPacketCells;  ///< 8 x 181 + 24 = 1472 bytes: one UDP datagram
  double duration_s = 700.0;
  double step_s = 0.1;           ///< motion, odometry and checks (10 Hz)
  double frame_rate_hz = 2.0;    ///< depth frames per robot
  int pixel_stride = 2;          ///< own frames: every stride^2-th valid point into the grid and coverage
  int start_spacing_nodes = 2;   ///< robot i starts at centreline node 1 + (N - 1 - i) x this, facing on
  double sample_period_s = 1.0;  ///< coverage curve
  planning::ExplorerOptions explorer;
  occupancy::OccupancyGridOptions grid;
  double camera_max_range_m = 10.0;
  bool camera_noise = true;
  gmm::EmOptions em;
  sensors::KeyframeSelectorOptions keyframes;
  std::size_t gmm_points = 20000;  ///< a peer samples at most this many points per keyframe
  double body_radius_m = 0.3;      ///< for the ground-truth collision counts
  std::uint64_t seed = 1;

  TeamOptions();  ///< the defaults above plus: planner budget 40, grid 40 x 40 x 12 m at 0.2 m, K = 100
  /// @throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// The world a team explores, built once and shared by trials: mesh, ray scene, ground truth.
struct ExplorationWorld {
  sim::World world;
  std::unique_ptr<sim::RayScene> scene;
  sim::VoxelGrid truth;
  /// @throws io::ReadError / std::invalid_argument from the world spec or ground truth.
  static ExplorationWorld load(const std::string& spec, double truth_resolution_m = 0.25);
  /// A world from parts (tests).
  static ExplorationWorld from(sim::World world, sim::VoxelGrid truth);
};

struct RobotResult {
  std::uint32_t id = 0;
  std::size_t frames = 0, keyframes = 0;
  LinkStats link;                                            ///< its outgoing link
  double received_bytes = 0.0;                               ///< delivered to it by the peers' links
  std::size_t received_messages = 0, rejected_messages = 0;  ///< rejected: the decoder refused it
  planning::ExplorerStats explorer;
  double min_wall_clearance_m = std::numeric_limits<double>::infinity();  ///< along the 26 probes
  std::size_t cave_collisions = 0;                                        ///< steps in contact with the cave
  /// The first contact: team time (< 0: none), where, and whether the robot's own grid held that sphere
  /// clear by the planner's collision check (true: its map was wrong there, not its planner).
  double first_collision_time = -1.0;
  Eigen::Vector3d first_collision_position = Eigen::Vector3d::Zero();
  bool first_collision_grid_free = false;
  std::vector<Eigen::Vector3d> path;  ///< position at every coverage sample
};

struct TrialResult {
  std::vector<CoverageSample> coverage;
  std::vector<std::vector<double>> sent_bytes;      ///< [robot][sample]: transmitted on its link
  std::vector<std::vector<double>> received_bytes;  ///< [robot][sample]
  std::vector<RobotResult> robots;
  std::size_t cave_collisions = 0;      ///< robot-steps in contact with the cave
  std::size_t robot_collisions = 0;     ///< pair-steps with bodies overlapping
  std::size_t cylinder_violations = 0;  ///< pair-steps inside the planner's cylinder model
  double min_robot_distance_m = std::numeric_limits<double>::infinity();
  double cpu_s = 0.0;  ///< thread CPU time of the trial
};

class ExplorationTeam {
 public:
  /// @throws std::invalid_argument when the options are invalid or the world has too few centreline
  /// nodes for the starts.
  ExplorationTeam(const ExplorationWorld& world, const TeamOptions& options);
  ~ExplorationTeam();

  /// One step of step_s (see the file comment). Returns false once duration_s is reached.
  bool step();
  /// Steps to the end; @p progress (when given) is called with the time after each sample.
  [[nodiscard]] TrialResult run(const std::function<void(double)>& progress = {});

  [[nodiscard]] double time() const;
  [[nodiscard]] double coverage() const;
  [[nodiscard]] const TrialResult& result() const;
  [[nodiscard]] std::vector<planning::FlatState> states() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace speleo::explore
