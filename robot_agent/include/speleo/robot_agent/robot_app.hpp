#pragma once
/// @file robot_app.hpp
/// @brief speleo-robot's application object: one robot agent of the paper's §2.1.
///
/// Per depth frame (paced at the input's rate): fit a GMM (one GmmFitter, reused), move it and the sensor
/// pose into the robot's map frame, run the keyframe test on the frame's frustum, and for a keyframe
/// publish it, merge it into the robot's GMM map and update the robot-centred local occupancy grid by
/// sampling support-size points and raytracing them to the sensor pose. Peers' keyframes (speleo/keyframes,
/// reliable, transient-local, keep-all) are moved into this robot's frame with the relative initial
/// transform T_ij = T_i^-1 T_j (eq. 1, sensor pose too) and merged on the main thread; every grid update
/// (recentring, raytracing own and peers' keyframes) runs in order on the GridWorker thread behind a
/// bounded queue, so a keyframe's ~50-70 ms of raytracing does not hold up the next frame. Odometry goes out
/// at 10 Hz on its own thread; status (speleo/robot_status) on change and at 1 Hz. When the input is
/// exhausted the robot keeps serving and applying peers' keyframes; it is *settled* once every configured
/// peer has announced that its input is done and all of that peer's published keyframes were applied here.
/// Outputs go to the output folder (see write_outputs()). Every own keyframe is first appended to
/// DIR/outbox.sgo (keyframe_outbox.hpp); a robot restarted on the same folder (after kill -9, say) publishes
/// what the outbox holds again, rebuilds its own map and grid from it, and numbers its next keyframes after
/// the last one there (its input starts again from the beginning). A new mission therefore needs a new
/// output folder, as the mothership's journal does.
///
/// Stall watch (method gmm, dds.stall_timeout_s > 0, qos/stall_watch.hpp): peers' statuses and the peer
/// samples taken feed a qos::StallDetector; about once a second the main loop asks it, and when a peer
/// reports more keyframes than this robot took from it and none came for the timeout while its status is
/// fresh, the keyframe reader is recreated (a log line names the peer; stats.json
/// keyframe_reader_recreations): the Fast DDS 2.9 re-match after a long outage (qos/stall_detector.hpp).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "speleo/gmm/em_fit.hpp"
#include "speleo/gmm/keyframe.hpp"
#include "speleo/idl/speleo.h"
#include "speleo/idl/speleoPubSubTypes.h"
#include "speleo/occupancy/occupancy_grid.hpp"
#include "speleo/qos/participant.hpp"
#include "speleo/qos/stall_watch.hpp"
#include "speleo/qos/topic_endpoints.hpp"
#include "speleo/robot_agent/baseline_agent.hpp"
#include "speleo/robot_agent/coverage_recorder.hpp"
#include "speleo/robot_agent/explorer_loop.hpp"
#include "speleo/robot_agent/frame_source.hpp"
#include "speleo/robot_agent/grid_worker.hpp"
#include "speleo/robot_agent/keyframe_publisher.hpp"
#include "speleo/robot_agent/keyframe_subscriber.hpp"
#include "speleo/robot_agent/motion_timeline.hpp"
#include "speleo/robot_agent/peer_monitor.hpp"
#include "speleo/robot_agent/robot_options.hpp"
#include "speleo/sensors/keyframe_selector.hpp"

namespace speleo::robot_agent {

/// Where a robot is in its run (written to status.json and published as speleo::RobotState).
enum class RobotPhase { kMapping, kInputDone, kSettled };

/// @brief Per-peer bookkeeping.
struct PeerProgress {
  geometry::Pose to_own_frame;        ///< T_ij: the peer's map frame -> this robot's map frame
  std::uint64_t applied = 0;          ///< keyframes merged and raytraced here
  bool input_done = false;            ///< the peer announced its input is exhausted
  std::uint64_t final_published = 0;  ///< its keyframes_published at that announcement
};

/// @brief One robot agent. Builds its DDS entities in the constructor (participant, keyframe publisher and
/// subscriber, odometry writer and reader, status writer and reader) and tears them down in reverse order.
class RobotApp {
 public:
  /// @throws std::invalid_argument / io::ReadError on bad options or input, std::runtime_error when DDS
  /// refuses an entity or the output folder cannot be made.
  explicit RobotApp(RobotOptions options);
  ~RobotApp();
  RobotApp(const RobotApp&) = delete;
  RobotApp& operator=(const RobotApp&) = delete;

  /// Runs until request_stop() (or, with @p exit_when_settled, until settled). Writes the outputs when it
  /// settles and again on return. Returns the process exit code (0).
  [[nodiscard]] int run(bool exit_when_settled = false);
  /// Asks run() to return soon (thread-safe, signal-thread-safe through a plain atomic and notify).
  void request_stop();

  /// Writes DIR/stats.json, DIR/grid.bin (and grid_own.bin), DIR/grid_occupied.ply, DIR/map.json and
  /// DIR/status.json, each atomically.
  void write_outputs();

 private:
  struct PeerKeyframe {
    idl::ReceivedKeyframe keyframe;
    std::chrono::steady_clock::time_point received_at;
  };

  void process_frame(Frame& frame);
  void add_keyframe(const gmm::KeyframeGmm& kf_own_frame, bool own, const geometry::Pose& to_own_frame,
                    const gmm::KeyframeGmm& kf_source_frame);
  /// The keyframes a restart found in the outbox into the own map and grid (keyframe_outbox.hpp).
  void restore_own_keyframes();
  void drain_peer_keyframes();
  void on_peer_keyframe(const idl::ReceivedKeyframe& kf);
  void on_peer_status(const speleo::RobotStatus& status);
  void on_peer_change(std::uint32_t peer, PeerChange change);
  /// Main thread, about once a second: recreates the keyframe reader when a peer is stalled.
  void watch_peer_stalls();
  /// When the discovery server came back after a loss: renews the keyframe writer (main thread).
  void renew_after_server_return();
  void publish_status();
  void odometry_loop();
  [[nodiscard]] bool settled() const;
  [[nodiscard]] std::string stats_json() const;
  [[nodiscard]] std::uint64_t deadline_misses() const;
  void set_phase(RobotPhase phase);
  /// Map bytes published (keyframes, or change sets) and received from peers (explore's link log).
  [[nodiscard]] std::pair<std::uint64_t, std::uint64_t> map_bytes() const;
  void record_link_sample();
  /// Explore with method og / om: the own frame's points and the peers' change sets into grid_, the grid
  /// the planner copies (the GMM robot fills it from keyframes through the grid worker).
  void add_own_points(const geometry::Pose& optical_in_map, const sensors::PointCloud& points);
  void add_peer_voxels(std::span<const occupancy::KeyedLogOdds> voxels);

  RobotOptions options_;
  /// Explore input: where the robot is at any team time (explorer_loop.hpp commits, all read); else null.
  std::shared_ptr<MotionTimeline> motion_;
  std::unique_ptr<FrameSource> source_;
  sensors::PinholeCamera camera_;
  gmm::GmmFitter fitter_;
  sensors::KeyframeSelector selector_;
  occupancy::OccupancyGrid grid_;
  std::unique_ptr<occupancy::OccupancyGrid> own_grid_;  ///< only own keyframes (record_own_only)
  std::mt19937_64 rng_;
  gmm::GaussianMixture map_;  ///< every keyframe (own and peers'), in this robot's map frame
  /// Raytraces keyframes into grid_ / own_grid_ off the frame loop (declared after them: stops first).
  std::unique_ptr<GridWorker> grid_worker_;

  // Counters and timings (main thread, except where atomic).
  std::uint64_t frames_ = 0, frames_late_ = 0, frames_skipped_ = 0, keyframes_made_ = 0;
  std::uint64_t unknown_peer_keyframes_ = 0;
  std::vector<double> fit_ms_, peer_latency_ms_;
  /// Per processed frame: wall time and main-thread CPU time of process_frame, and how late it started
  /// against the frame's due time (the input's pace).
  std::vector<double> frame_wall_ms_, frame_cpu_ms_, frame_start_lag_ms_;
  std::chrono::steady_clock::time_point start_;
  double input_done_wall_s_ = 0.0, input_done_cpu_s_ = 0.0;
  std::atomic<RobotPhase> phase_{RobotPhase::kMapping};

  // Peers: written by DDS threads (status) and the main thread (applied), under peers_mutex_.
  mutable std::mutex peers_mutex_;
  std::map<std::uint32_t, PeerProgress> peers_;

  // Incoming peer keyframes, handed from the DDS thread to the main thread.
  std::mutex queue_mutex_;
  std::condition_variable queue_changed_;
  std::deque<PeerKeyframe> queue_;
  std::atomic<bool> stop_{false};

  // Latest body pose in the map frame, for the odometry thread.
  std::mutex pose_mutex_;
  geometry::Pose body_pose_;
  Eigen::Vector3d velocity_ = Eigen::Vector3d::Zero();
  double last_frame_time_s_ = -1.0;
  std::atomic<std::uint64_t> odometry_published_{0}, odometry_failures_{0};
  /// Own odometry deadlines missed while the odometry thread ran (those after it stopped are not a stall).
  std::atomic<std::uint64_t> offered_misses_at_stop_{0};
  std::atomic<bool> odometry_stopped_{false};
  std::atomic<bool> peer_change_pending_{false};  ///< a peer was lost, left or came back: write stats.json
  std::atomic<std::uint64_t> status_published_{0};
  /// Serialised sizes (+ 4 encapsulation bytes, as bytes_published) of the peers' keyframes taken (DDS
  /// thread).
  std::atomic<std::uint64_t> peer_keyframe_bytes_{0};
  std::atomic<std::uint64_t> own_frames_in_grid_{0};  ///< explore og / om: own frames raytraced into grid_
  /// Explore input with a coverage_log: own rays' observed voxels and map bytes (coverage_recorder.hpp).
  std::unique_ptr<CoverageRecorder> coverage_;
  /// Fed from DDS threads, asked by the main thread (thread-safe itself); null when the watch is off.
  std::unique_ptr<qos::StallWatch> stall_watch_;
  std::uint64_t server_returns_seen_ = 0;  ///< main thread: returns of the discovery server acted on

  // DDS entities, in creation order (destroyed in reverse).
  std::unique_ptr<qos::Participant> participant_;
  std::unique_ptr<KeyframePublisher> keyframes_out_;
  std::unique_ptr<KeyframeSubscriber> keyframes_in_;
  /// Explore input: the planning thread and the trajectory exchange (explorer_loop.hpp); else null.
  std::unique_ptr<ExplorerLoop> explorer_;
  std::unique_ptr<qos::TopicWriter<speleo::Odometry, speleo::OdometryPubSubType>> odometry_out_;
  std::unique_ptr<qos::TopicWriter<speleo::RobotStatus, speleo::RobotStatusPubSubType>> status_out_;
  std::unique_ptr<PeerMonitor> peer_monitor_;  ///< odometry and status readers, per-peer liveliness
  /// method og / om: own baseline map, change sets out, peers' in (baseline_agent.hpp); null for gmm.
  std::unique_ptr<BaselineAgent> baseline_;
  std::thread odometry_thread_;
};

}  // namespace speleo::robot_agent
