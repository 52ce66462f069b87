#pragma once
/// @file baseline_agent.hpp
/// @brief A robot's OG / OM baseline (issue 7 item 3; `method: og | om`): per depth frame, the raw points
/// raytraced into the robot's own log-odds map and that frame's change set published; peers' change sets
/// fused with it into the robot's local map.
///
/// Frames: the own map is kept in the *mission frame* on the lattice anchored at 0 (the robot moves its
/// points with the frame's optical pose in the mission frame, which it knows from its start transform),
/// so change sets need no re-keying anywhere (idl/change_set_message.hpp). Per frame rather than per
/// keyframe, as the paper sends its baselines: every frame of new data changes the map.
///
/// The own map is an occupancy::SparseOccupancyMap (OctoMap's sensor model and insertPointCloud batch
/// rules, unbounded, so a whole flight fits at fine resolutions); the local map is a
/// baselines::ChangeSetFusion of the own map and each peer's latest values (clamped log-odds sum).
///
/// Outputs (write_outputs): DIR/baseline_occupied.ply (fused occupied voxel centres) and
/// DIR/baseline_occupied_keys.csv (`map,x,y,z`: lattice keys of the occupied voxels of the fused map
/// (`fused`) and of each source's own values (its robot id)), so a checker can compare a peer's values
/// as received here with that peer's own map.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include <nlohmann/json.hpp>

#include "speleo/baselines/change_set_fusion.hpp"
#include "speleo/geometry/pose.hpp"
#include "speleo/occupancy/sparse_occupancy_map.hpp"
#include "speleo/qos/participant.hpp"
#include "speleo/robot_agent/baseline_publisher.hpp"
#include "speleo/robot_agent/baseline_subscriber.hpp"
#include "speleo/robot_agent/robot_options.hpp"
#include "speleo/sensors/depth_image.hpp"

namespace speleo::robot_agent {

class BaselineAgent {
 public:
  /// Called (DDS thread) when a peer's change set has been fully applied here.
  using AppliedHandler = std::function<void(std::uint32_t peer)>;
  /// Called (DDS thread) with every chunk of a peer's voxels (mission frame, this map's lattice) once it is
  /// fused here: an exploring robot writes them into the grid it plans on.
  using PeerVoxelsHandler = std::function<void(std::uint32_t peer, std::span<const occupancy::KeyedLogOdds>)>;

  /// @throws std::invalid_argument when options.baseline.method is gmm, std::runtime_error from DDS.
  BaselineAgent(qos::Participant& participant, const RobotOptions& options, AppliedHandler on_applied,
                PeerVoxelsHandler on_peer_voxels = {});
  ~BaselineAgent();
  BaselineAgent(const BaselineAgent&) = delete;
  BaselineAgent& operator=(const BaselineAgent&) = delete;

  /// One depth frame: @p points in the optical frame, @p optical_in_mission the camera's pose.
  void process_frame(const geometry::Pose& optical_in_mission, const sensors::PointCloud& points);

  /// Everything made is written and acknowledged.
  [[nodiscard]] bool idle() const { return publisher_->idle(); }
  [[nodiscard]] BaselinePublisherStats publisher_stats() const { return publisher_->stats(); }
  [[nodiscard]] BaselineSubscriberStats subscriber_stats() const { return subscriber_->stats(); }
  /// Change sets of peers applied here (every chunk), per peer.
  [[nodiscard]] std::map<std::uint32_t, std::uint64_t> applied() const;
  /// stats.json's "baseline" object.
  [[nodiscard]] nlohmann::json stats_json() const;
  void write_outputs(const std::filesystem::path& dir) const;

 private:
  void on_peer_chunk(std::uint32_t robot, std::span<const occupancy::KeyedLogOdds> voxels, bool complete);

  RobotOptions options_;
  AppliedHandler on_applied_;
  PeerVoxelsHandler on_peer_voxels_;
  occupancy::SparseOccupancyMap own_;  // main thread only
  occupancy::InsertOptions insert_;
  mutable std::mutex mutex_;  // fusion_, applied_, timings
  baselines::ChangeSetFusion fusion_;
  std::map<std::uint32_t, std::uint64_t> applied_;
  std::uint64_t unknown_peer_chunks_ = 0;
  std::vector<double> insert_ms_, apply_ms_;
  std::uint64_t frames_ = 0, rays_ = 0;
  std::uint64_t version_ = 1;                  // bumped by every apply
  mutable std::uint64_t written_version_ = 0;  // version_ at the last write_outputs
  mutable std::size_t fused_occupied_ = 0;     // occupied voxels of the fused map at that write
  std::unique_ptr<BaselinePublisher> publisher_;
  std::unique_ptr<BaselineSubscriber> subscriber_;  // last: its callbacks use everything above
};

}  // namespace speleo::robot_agent
