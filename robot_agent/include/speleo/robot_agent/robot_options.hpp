#pragma once
/// @file robot_options.hpp
/// @brief Everything one robot agent (speleo-robot) needs, as typed structs with defaults, loaded from a
/// robot config YAML and validated field by field.
///
/// Frames. The *mission frame* is the frame of the world the robots fly in (the simulator's world, or a
/// TUM dataset's ground-truth frame). Robot i's *map frame* M_i is placed in the mission frame by its start
/// transform T_i (x_mission = T_i x_Mi): everything robot i publishes (sensor poses, mixtures, odometry) is
/// in M_i. A peer j's keyframe is moved into M_i with the relative initial transform T_ij = T_i^-1 T_j (the
/// paper's R, t of eq. 1), which the robot derives from the start transforms listed under `peers`.
///
/// Robot config YAML (speleo-mission writes one per robot into DIR/robots/<id>/robot.yaml; every section
/// but `robot` and `input` is optional, defaults as in the structs below):
/// ```yaml
/// robot: {id: 1, start_transform: [x, y, z, roll, pitch, yaw]}   # metres, radians, in the mission frame
/// peers:                                                         # the other robots of the mission
///   - {id: 2, start_transform: [x, y, z, roll, pitch, yaw]}
/// input:                                   # either a scripted flight through a simulated world ...
///   kind: flight
///   world: procedural:seed=7               # any speleo::sim::load_world spec
///   skip_missing: false
///   rate_hz: 10                            # depth frames per second
///   camera_pitch: 0.0                      # rad, positive looks down
///   waypoints: [[x, y, z], [x, y, z, yaw]] # mission frame (speleo/sim/flight.hpp semantics)
/// # input: {kind: tum, folder: path/to/dataset, rate_hz: 0}   # ... or a TUM folder (0: its timestamps)
/// # input: {kind: explore, world: ..., start: [x, y, z, yaw], duration_s: 60}  # ... or by itself
/// # planner: {budget: 200, priority: 0}   # explore only (speleo/planning/planner_yaml.hpp)
/// camera: {width: 320, height: 240, min_range: 0.1, max_range: 10.0, noise: true, seed: 1}
/// gmm: {components: 100, max_iterations: 30}   # + seed: EM seed (default id + 1)
/// keyframes: {lambda: 0.6}
/// grid: {size_m: [40, 40, 12], resolution: 0.2, record_own_only: false, max_range: 10.0}
/// dds: {domain_id: 0, transport: udp, link_budget: {bytes_per_period: 3125, period_ms: 100}}
/// #   + interfaces, initial_peers, discovery: {server: "ADDR:PORT"} (speleo/io/dds_network_fields.hpp)
/// #   link_budget + mtu_bytes, pacing: true | {window_ms, jitter_margin_ms, controller_factor}
/// #     (speleo/io/pacing_fields.hpp; keyframes paced in front of the writer, method gmm only)
/// #   + stall_timeout_s: 10   # the peers' stall watch (RobotOptions::stall_timeout_s); 0 turns it off
/// odometry: {rate_hz: 10}
/// ```

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "speleo/baselines/map_method.hpp"
#include "speleo/geometry/pose.hpp"
#include "speleo/planning/planner_config.hpp"
#include "speleo/qos/participant_options.hpp"
#include "speleo/robot_agent/explore_options.hpp"
#include "speleo/sim/flight.hpp"

namespace speleo::robot_agent {

/// Where the depth frames come from.
enum class InputKind { kFlight, kTum, kExplore };

/// @brief A scripted flight through a simulated world, rendered by the simulator's depth camera.
struct FlightInputOptions {
  std::string world = "procedural:seed=7";
  bool skip_missing = false;         ///< SDF worlds: load the other models when some are missing
  double rate_hz = 10.0;             ///< frames per second of flight time
  sim::FlightPlan plan;              ///< waypoints in the mission frame, limits, camera pitch
  std::filesystem::path world_base;  ///< relative world paths are resolved against this folder
};

/// @brief A TUM RGB-D layout folder (speleo-sim fly output or recorded data with camera.yaml).
struct TumInputOptions {
  std::filesystem::path folder;
  double rate_hz = 0.0;  ///< 0: pace frames by the dataset's timestamps
};

struct InputOptions {
  InputKind kind = InputKind::kFlight;
  FlightInputOptions flight;
  TumInputOptions tum;
  ExploreInputOptions explore;  ///< explore_options.hpp
};

/// @brief The simulated depth camera (flights only; a TUM folder brings its own intrinsics).
struct CameraSettings {
  int width = 320;
  int height = 240;
  double min_range = 0.1;
  double max_range = 10.0;
  bool noise = true;
  std::uint64_t seed = 1;
};

/// @brief Another robot of the mission: who it is and where its map frame sits in the mission frame.
struct PeerOptions {
  std::uint32_t id = 0;
  geometry::Pose start_transform;
  int priority = 0;  ///< its planner's priority (explore: the inter-robot check's rank)
};

/// @brief The robot-centred local occupancy grid (paper §2.1, "Occupancy Reconstruction").
struct LocalGridOptions {
  std::array<double, 3> size_m = {40.0, 40.0, 12.0};  ///< window edge lengths, metres
  double resolution = 0.2;                            ///< voxel edge, metres
  double max_range = 10.0;                            ///< rays longer than this give no hit
  /// Also keep a grid updated only by this robot's own keyframes (written as grid_own.bin) so a checker
  /// can tell the peers' contribution apart. Doubles the grid work; off in missions, on in tests.
  bool record_own_only = false;
};

/// @brief The map a robot builds and shares (`method: gmm | og | om`, `baseline: {resolution: 0.1}`). With
/// og / om the robot skips the GMMs: per depth frame it raytraces the raw points into its own log-odds map
/// (mission frame, lattice anchored at 0) and publishes that frame's change set (baseline_agent.hpp);
/// peers' change sets are fused into its local map.
struct BaselineOptions {
  baselines::MapMethod method = baselines::MapMethod::kGmm;
  double resolution = 0.1;  ///< voxel edge of the og / om map, metres
  /// og with a link budget: drop the change-set packets that would queue longer than this (seconds)
  /// behind the budget, as a tc tbf does (BaselinePublisherOptions::queue_limit_s); 0: keep them all.
  double queue_limit_s = 0.0;
};

/// @brief Everything speleo-robot needs.
struct RobotOptions {
  std::uint32_t robot_id = 0;
  geometry::Pose start_transform;  ///< this robot's map frame in the mission frame
  std::vector<PeerOptions> peers;
  InputOptions input;
  CameraSettings camera;
  int components = 100;       ///< K
  int max_iterations = 30;    ///< EM iteration cap per frame (docs/benchmarks.md: GMM fitting)
  std::uint64_t em_seed = 1;  ///< `gmm: {seed}`, default the robot's id + 1
  double lambda = 0.6;        ///< keyframe overlap threshold
  LocalGridOptions grid;
  qos::ParticipantOptions dds;  ///< domain, transport, link budget (name is set from the robot id)
  /// `dds.stall_timeout_s`, method gmm: the peer keyframe reader is recreated when a peer's status reports
  /// more keyframes than this robot took from it and none came for this long while that status is fresh
  /// (qos/stall_watch.hpp, qos/stall_detector.hpp say why); 0 turns the watch off.
  double stall_timeout_s = 10.0;
  double odometry_rate_hz = 10.0;
  planning::PlannerConfig planner;   ///< `planner` section (explore input only)
  BaselineOptions baseline;          ///< `method` and `baseline` sections
  std::filesystem::path output_dir;  ///< DIR/robots/<id>; from the command line

  /// @throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// @brief Loads a robot config YAML (see the file comment). Relative paths in it (world files, TUM
/// folders) are resolved against the file's folder.
/// @throws io::ReadError naming the file and the field ("grid.resolution: must be > 0").
[[nodiscard]] RobotOptions load_robot_options(const std::filesystem::path& path);

}  // namespace speleo::robot_agent
