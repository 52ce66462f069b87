#pragma once
/// @file mothership_options.hpp
/// @brief Everything speleo-mothership needs, as typed structs with defaults, loaded from a mothership config
/// YAML (speleo-mission derives one from the mission: DIR/mothership/mothership.yaml) and validated field by
/// field. DDS-free: the service turns `dds` into qos::ParticipantOptions.
///
/// ```yaml
/// mission: two-robot-cave
/// mothership: {id: 0}                       # source_id of the map products it offers the relay
/// output_dir: out/mission/mothership        # exports and journal (relative: from this file's folder)
/// robots:                                   # known robots: id and start transform (robot map frame in
///   - {id: 1, start_transform: [x, y, z, roll, pitch, yaw]}   #  the mission frame, metres, radians)
/// keyframes: {max_components: 1024, weight_tolerance: 0.001}  # the component cap per keyframe
/// reduction: {enabled: true, max_divergence: 0.02, max_mahalanobis: 0.25, hash_cell_m: 0.5}
/// exports: {period_s: 5, octomap_resolution: 0.2, ply_points: 200000, max_range: 10,
///           max_points_per_keyframe: 5000, max_voxels: 50000000, trajectory_period_s: 0.5}
/// journal: {fsync: true}
/// products: {enabled: true, keyframe_priority: 1, keyframe_deadline_s: 600,
///            summary_period_s: 60, summary_priority: 2, summary_deadline_s: 3600}
/// method: gmm                             # gmm | og | om: og / om fuse the robots' baseline change sets
/// baseline: {resolution: 0.1}               # og / om voxel edge, metres (as the robots')
/// dds: {domain_id: 0, transport: udp}     # + interfaces, initial_peers, discovery: {server: "ADDR:PORT"}
/// ```

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "speleo/baselines/map_method.hpp"
#include "speleo/geometry/pose.hpp"
#include "speleo/io/dds_network_fields.hpp"
#include "speleo/io/security_fields.hpp"

namespace speleo::mothership {

/// @brief A robot the mothership accepts keyframes from, and where its map frame lies in the mission frame.
struct KnownRobot {
  std::uint32_t id = 0;
  geometry::Pose start_transform;  ///< x_mission = T x_robot_map
};

/// @brief Per-keyframe limits on top of idl::from_message's own checks.
struct KeyframeLimitsOptions {
  std::uint32_t max_components = 1024;  ///< a keyframe with more components is rejected (too_many_components)
  double weight_tolerance = 1e-3;       ///< |sum of weights - 1| allowed
};

/// @brief Component reduction (see component_reducer.hpp for the criterion).
struct ReductionOptions {
  bool enabled = true;
  /// Merge a new component into an existing one when the normalised merge cost (half the increase of the
  /// weighted log-determinant, nats) is at most this.
  double max_divergence = 0.02;
  /// Gate before the merge cost: squared Mahalanobis distance between the means under the summed covariance.
  double max_mahalanobis = 0.25;
  double hash_cell_m = 0.5;  ///< spatial hash cell edge, metres
};

/// @brief What is exported into output_dir and how often.
struct ExportOptions {
  double period_s = 5.0;              ///< every period (and on SIGUSR1, and at clean shutdown)
  double octomap_resolution = 0.2;    ///< map.bt voxel edge, metres
  std::uint32_t ply_points = 200000;  ///< points resampled into map.ply
  double max_range = 10.0;            ///< raytracing: longer rays give no hit (as the robots)
  /// Occupancy queries sample at most this many points per keyframe (0: its support size, as the robots).
  std::uint32_t max_points_per_keyframe = 5000;
  std::uint64_t max_voxels = 50'000'000;  ///< an occupancy query over more voxels is refused
  double trajectory_period_s = 0.5;       ///< trajectories.csv keeps one pose per robot per this period
};

struct JournalOptions {
  bool fsync = true;  ///< fsync after every record (off only for benchmarks)
};

/// @brief Map products offered to the relay on speleo/map_products.
struct ProductOptions {
  bool enabled = true;
  std::uint32_t keyframe_priority = 1;  ///< DATA_KEYFRAME (0 is most urgent)
  double keyframe_deadline_s = 600.0;   ///< deadline = stamp + this
  double summary_period_s = 60.0;       ///< DATA_MAP_SUMMARY every period (0: never)
  std::uint32_t summary_priority = 2;
  double summary_deadline_s = 3600.0;
};

struct DdsSettings {
  std::uint32_t domain_id = 0;
  std::string transport = "udp";       ///< udp | shm
  io::yaml::DdsNetworkFields network;  ///< interfaces, initial peers, discovery server (unset: loopback)
  /// method gmm: the keyframe reader is recreated when a robot's status reports more keyframes than the
  /// mothership holds and none of its keyframes arrived for this long while its status is fresh
  /// (qos/stall_detector.hpp says why); 0 turns the watch off.
  double stall_timeout_s = 10.0;
  /// `dds.security` (speleo/io/security_fields.hpp; identity defaults to "mothership"): DDS Security, and
  /// with it robot topics read from per-robot partitions (speleo/qos/robot_partitions.hpp).
  io::SecurityFields security;
};

/// @brief Everything speleo-mothership needs.
struct MothershipOptions {
  std::string mission = "mission";
  std::uint32_t mothership_id = 0;
  std::filesystem::path output_dir = "mothership";
  std::vector<KnownRobot> robots;
  KeyframeLimitsOptions keyframes;
  ReductionOptions reduction;
  ExportOptions exports;
  JournalOptions journal;
  ProductOptions products;
  DdsSettings dds;
  baselines::MapMethod method = baselines::MapMethod::kGmm;  ///< `method:`
  double baseline_resolution = 0.1;                          ///< `baseline: {resolution}`

  /// The known robot @p id, or nullptr.
  [[nodiscard]] const KnownRobot* robot(std::uint32_t id) const;
  /// @throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// @brief Loads a mothership config YAML (see the file comment).
/// @throws io::ReadError naming the file and the field ("reduction.max_divergence: must be in ...").
[[nodiscard]] MothershipOptions load_mothership_options(const std::filesystem::path& path);

}  // namespace speleo::mothership
