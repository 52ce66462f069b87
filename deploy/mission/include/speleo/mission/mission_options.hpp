#pragma once
/// @file mission_options.hpp
/// @brief A mission file: the single description of a run (robots, their start transforms and inputs,
/// link budgets, lambda, K, grid, DDS domain and transport), loaded and validated field by field, and the
/// per-robot config files (speleo/robot_agent/robot_options.hpp) the launcher derives from it.
///
/// ```yaml
/// mission: two-robot-cave
/// duration_s: 60               # upper bound of the run (speleo-mission --duration overrides)
/// stop_when_settled: true      # stop early once every robot is settled (input done, peers applied)
/// stop_timeout_s: 10           # SIGTERM -> wait this long -> SIGKILL
/// restart: {on_failure: false, max_restarts: 3, delay_s: 1}   # a robot that dies is started again
/// #   (RestartPolicy; robots[i].restart overrides key by key)
/// world: procedural:seed=7     # default world of flight inputs (relative paths: from this file's folder)
/// skip_missing: false          # SDF worlds: load the rest when a model is missing
/// dds: {domain_id: 40, transport: udp}          # udp (loopback) or shm
/// #   multi-host: + interfaces, initial_peers, discovery: {server: "ADDR:PORT", server_id: 0}
/// #   + security: {enabled: true, folder: pki}   # DDS Security, every process (deploy/security/README.md)
/// #     folder (relative to this file) holds the robot_<id>, mothership, relay, earth identities (no
/// discovery:); #     without it, speleo-mission run makes DIR/pki with deploy/security/make-mission-pki.sh
/// #   + peer_stall_timeout_s: 10   # every robot's stall watch over its peers' keyframes (the robot config's
/// #     dds.stall_timeout_s; 0: off); the mothership's own is mothership.stall_timeout_s
/// hosts:                       # optional: where each process runs (deploy/netns, README "Multi-host run")
///   robot1: {address: 10.77.0.11, netns: speleo-robot1}   # robot<ID>, mothership, relay, earth, discovery

/// link_budget: {bytes_per_period: 3125, period_ms: 100}   # each robot's map traffic; omit for none
/// #   + pacing: true   # or {window_ms: 1000, jitter_margin_ms: 10, controller_factor: 1.1}: keyframes
/// #     paced in front of the writer (qos::LinkPacer); passed to each robot's dds.link_budget.pacing
/// #   + mtu_bytes: 1500   # the link's IP MTU: datagrams capped at it, the budget held on the link itself
/// gmm: {components: 100, max_iterations: 30}    # K
/// method: gmm                                   # gmm | og | om: the map robots build and share
/// baseline: {resolution: 0.1}                   # og / om voxel edge, metres (robots and mothership)
/// #   + queue_limit_s: 0.5   # og: drop change-set packets queued longer than this behind the budget
/// keyframes: {lambda: 0.6}
/// grid: {size_m: [40, 40, 12], resolution: 0.2, max_range: 10, record_own_only: false}
/// camera: {width: 320, height: 240, min_range: 0.1, max_range: 10, noise: true}
/// seed: 0                      # robot ID's camera-noise and EM seeds: seed x 1000 + ID + 1
/// robots:
///   - id: 1
///     start_transform: [x, y, z, roll, pitch, yaw]   # the robot's map frame in the mission frame
///     start_delay_s: 0                              # start this robot later (a late joiner)
///     link_budget: none                             # optional override (none or a budget)
///     input:                                        # flight (waypoints in the mission frame) or tum
///       {kind: flight, rate_hz: 10, camera_pitch: 0, waypoints: [[x, y, z], [x, y, z, yaw]]}
///     # or explore by itself (speleo/robot_agent/explore_options.hpp; one time_scale for every robot):
///     # input: {kind: explore, start: [x, y, z, yaw], rate_hz: 10, duration_s: 60, time_scale: 1}
///     # planner: {priority: 1}                      # over the mission's planner: section, key by key
/// planner: {budget: 200, robot_radius: 0.4}         # explore: every robot's planner (planner_yaml.hpp)
/// coverage_log: {origin: [x, y, z], size: [nx, ny, nz], resolution: 0.25}   # explore: every robot records
/// #   the ground-truth voxels its rays observe (speleo/explore/coverage_log_yaml.hpp; speleo-bench explore
/// #   --mode dds writes it)
/// ```

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "speleo/baselines/map_method.hpp"
#include "speleo/explore/coverage_log_yaml.hpp"
#include "speleo/io/dds_network_fields.hpp"
#include "speleo/io/pacing_fields.hpp"

namespace speleo::mission {

/// @brief Where one process of the mission runs: its host's IPv4 address (its participants use only that
/// interface) and, for a test on one machine, the network namespace speleo-mission starts it in.
struct MissionHost {
  std::string address;
  std::string netns;  ///< empty: the launcher's own namespace
};

/// @brief Map-traffic budget of one robot (Fast DDS flow controller): bytes per period.
struct LinkBudgetOptions {
  std::uint32_t bytes_per_period = 3125;
  std::uint64_t period_ms = 100;
  std::uint32_t mtu_bytes = 0;  ///< qos::LinkBudget::mtu_bytes (0: Fast DDS's datagrams)
  /// Pacing in front of the writer (speleo/io/pacing_fields.hpp, qos::LinkBudget::Pacing); method gmm.
  std::optional<io::yaml::PacingFields> pacing;
};

/// @brief `restart:` what speleo-mission run does when a robot process dies before the mission stops it (a
/// crash, kill -9): mission-level, and per robot (`robots[i].restart`, its keys over the mission's).
/// ```yaml
/// restart: {on_failure: true, max_restarts: 3, delay_s: 1}
/// ```
/// A restarted robot runs on the same folder: it replays its outbox and numbers on (keyframe_outbox.hpp).
struct RestartPolicy {
  bool on_failure = false;  ///< restart a dead robot; false: its death stops the mission (robot_failed)
  std::uint32_t max_restarts = 3;  ///< restarts of one robot over the mission; one more death stops it
  double delay_s = 1.0;            ///< from the death being noticed to the new start
};

/// @brief One robot of the mission.
struct MissionRobot {
  std::uint32_t id = 0;
  std::array<double, 6> start_transform = {0, 0, 0, 0, 0, 0};  ///< x y z roll pitch yaw, mission frame
  double start_delay_s = 0.0;
  std::optional<LinkBudgetOptions> link_budget;
  std::string input_kind = "flight";  ///< flight | tum
  // flight
  std::string world;  ///< resolved (absolute path or procedural spec)
  bool skip_missing = false;
  double rate_hz = 10.0;
  double camera_pitch = 0.0;
  std::vector<std::vector<double>> waypoints;  ///< each [x, y, z] or [x, y, z, yaw]
  // tum
  std::filesystem::path tum_folder;
  // explore (world, skip_missing, rate_hz, camera_pitch as for flight)
  std::array<double, 4> start = {0, 0, 0, 0};  ///< x y z yaw, mission frame
  double duration_s = 60.0;
  double time_scale = 1.0;
  std::string planner_yaml;  ///< the robot's `planner:` mapping (mission's, then its own keys), validated
  int priority = 0;          ///< its planner's priority (peers are told it)
  RestartPolicy restart;     ///< the mission's restart:, with the robot's own keys over it
};

/// @brief The mothership (speleo-mothership) of the mission: the `mothership:` section, every field optional.
/// speleo-mission derives DIR/mothership/mothership.yaml from it (mothership_config_yaml).
/// ```yaml
/// mothership: {enabled: true, id: 0, export_period_s: 5, octomap_resolution: 0.2, ply_points: 200000,
///              max_divergence: 0.02, max_components: 1024, summary_period_s: 60,
///              keyframe_priority: 1, keyframe_deadline_s: 600, summary_priority: 2, summary_deadline_s:
///              3600}
/// ```
struct MissionMothership {
  bool enabled = true;
  std::uint32_t id = 0;
  double export_period_s = 5.0;
  double octomap_resolution = 0.2;
  std::uint32_t ply_points = 200000;
  double max_divergence = 0.02;
  std::uint32_t max_components = 1024;
  double summary_period_s = 60.0;
  std::uint32_t keyframe_priority = 1;
  double keyframe_deadline_s = 600.0;
  std::uint32_t summary_priority = 2;
  double summary_deadline_s = 3600.0;
  double stall_timeout_s = 10.0;  ///< the mothership's keyframe stall watch (dds.stall_timeout_s; 0: off)
  /// `mothership: {restart: {...}}`: a mothership that dies is started again on its folder, where it replays
  /// its journal and the robots' writers serve it their histories again (their keyframes it holds already
  /// are dropped). Off by default; the mission's `restart:` is the robots' only. Without it a mothership's
  /// death stops the mission (mothership_failed).
  RestartPolicy restart;
};

/// @brief `dds.security`: DDS Security for every process of the mission, each with its own identity
/// (robot_<id>, mothership, relay, earth; qos::SecurityOptions, speleo/io/security_fields.hpp). Not with
/// dds.discovery: Fast DDS 2.9.1 cannot secure a discovery server (refused at load).
struct MissionSecurity {
  bool enabled = false;
  /// make-mission-pki.sh's output (absolute); empty with enabled: speleo-mission run makes one in DIR/pki.
  std::filesystem::path folder;
};

/// @brief The mission.
struct MissionOptions {
  std::filesystem::path file;
  /// `seed:` robot ID's camera-noise and EM seeds are seed x 1000 + ID + 1 (default 0: ID + 1).
  std::uint64_t seed = 0;
  std::string name = "mission";
  double duration_s = 60.0;
  bool stop_when_settled = true;
  double stop_timeout_s = 10.0;
  RestartPolicy restart;  ///< `restart:` every robot's, unless it has its own
  std::uint32_t domain_id = 0;
  std::string transport = "udp";
  /// `dds.peer_stall_timeout_s`: each robot's dds.stall_timeout_s (robot_options.hpp; 0: off)
  double peer_stall_timeout_s = 10.0;
  io::yaml::DdsNetworkFields network;  ///< dds: interfaces, initial_peers, discovery (defaults: loopback)
  /// dds.peers_by_role: each role's initial peers are only the listed ones on its own host and on the hosts
  /// of the roles it exchanges data with (robots: robots and the mothership; mothership: robots and the
  /// relay; relay: mothership and Earth; Earth: relay); listed addresses of no host stay in every list.
  /// Simple discovery is not transitive, so robots then never discover the relay chain's participants: with
  /// DDS Security every discovered pair runs a ~5 kB-per-message handshake, and the relay host's
  /// participants' handshakes, resent every 0.5 s, filled the robots' 250 kbit/s links (docs/wip/README.md).
  bool peers_by_role = false;
  MissionSecurity security;  ///< dds.security
  /// hosts: by role ("robot1", "mothership", "relay", "earth", "discovery"). With a `discovery` host and
  /// dds.discovery set, speleo-mission starts fast-discovery-server there.
  std::map<std::string, MissionHost> hosts;
  int components = 100;
  int max_iterations = 30;
  double lambda = 0.6;
  std::array<double, 3> grid_size_m = {40.0, 40.0, 12.0};
  double grid_resolution = 0.2;
  double grid_max_range = 10.0;
  baselines::MapMethod method = baselines::MapMethod::kGmm;  ///< `method:`
  double baseline_resolution = 0.1;                          ///< `baseline: {resolution}`
  double baseline_queue_limit_s = 0.0;                       ///< `baseline: {queue_limit_s}` (og)
  bool record_own_only = false;
  int camera_width = 320;
  int camera_height = 240;
  double camera_min_range = 0.1;
  double camera_max_range = 10.0;
  bool camera_noise = true;
  std::vector<MissionRobot> robots;
  MissionMothership mothership;
  /// The file has a `relay:` section: speleo-mission starts speleo-relay and its Earth station, which read
  /// and validate that section themselves.
  bool relay = false;
  /// `coverage_log:` every exploring robot's coverage log (robot_agent/coverage_recorder.hpp); none: off.
  std::optional<explore::CoverageLogOptions> coverage_log;
};

/// @brief The identities a secured run of @p mission needs: robot_<id> per robot, mothership (when
/// enabled), relay and earth (with a relay: section).
[[nodiscard]] std::vector<std::string> security_identities(const MissionOptions& mission);

/// @brief Loads and validates @p path. @throws io::ReadError naming the file and the field
/// ("robots[1].start_transform: expected a list of 6 numbers").
[[nodiscard]] MissionOptions load_mission(const std::filesystem::path& path);

/// @brief The robot config YAML (robot_agent's format) for robot @p index of @p mission: its own start
/// transform, every other robot as a peer, the shared settings.
[[nodiscard]] std::string robot_config_yaml(const MissionOptions& mission, std::size_t index);

/// @brief The network settings of the process in role @p role ("robot1", "mothership", "relay", "earth"):
/// the mission's dds: network fields, with the interfaces narrowed to the host's address when `hosts:` names
/// the role.
[[nodiscard]] io::yaml::DdsNetworkFields network_of(const MissionOptions& mission, const std::string& role);

/// @brief speleo-relay's DDS arguments for @p role ("relay" or "earth"): --interface, --peer,
/// --discovery-server, --discovery-server-id.
[[nodiscard]] std::vector<std::string> relay_network_args(const MissionOptions& mission,
                                                          const std::string& role);

/// @brief The mothership config YAML (speleo/mothership/mothership_options.hpp) for @p mission: every robot
/// with its start transform, the mission's DDS domain and transport, the `mothership:` settings, exports
/// into @p output_dir (DIR/mothership).
[[nodiscard]] std::string mothership_config_yaml(const MissionOptions& mission,
                                                 const std::filesystem::path& output_dir);

/// @brief The mission file speleo-relay reads (its `relay:` section and `dds.security`, relay_config.hpp):
/// @p mission's file as it is, with `dds.security` set to `{enabled: true, folder: ABSOLUTE}` when the
/// mission is secured (speleo-relay picks its identity: relay or earth).
[[nodiscard]] std::string relay_mission_yaml(const MissionOptions& mission);

}  // namespace speleo::mission
