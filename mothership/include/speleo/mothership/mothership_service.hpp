#pragma once
/// @file mothership_service.hpp
/// @brief speleo-mothership's DDS side: subscribes to speleo/keyframes (every robot, found at run time,
/// transient-local history through speleo_keyframe_reader) and speleo/odometry, feeds the fusion core,
/// exports on a period and on demand, and offers map products to the relay on speleo/map_products.
///
/// Map products (speleo::MapProduct, source_id = mothership.id, product_id 0, 1, 2, ... per run):
///  - DATA_KEYFRAME: one per fused keyframe, payload = speleo::gmm::encode_compact of the keyframe in the
///    mission frame (68 + 17 K bytes, one chunk), robot_id / robot_sequence = the keyframe's, priority
///    products.keyframe_priority, deadline_ns = stamp_ns + products.keyframe_deadline_s.
///  - DATA_MAP_SUMMARY: every products.summary_period_s, payload = map.sgmm (map_codec.hpp) split into
///    60,000-byte chunks (chunk_index / chunk_count, total_bytes), robot_id 0, robot_sequence = the number of
///    fused keyframes, priority products.summary_priority, deadline stamp + products.summary_deadline_s.
/// Products are written from their own thread (a full writer history blocks for up to 1 s; fusion never
/// waits).
///
/// Fusion runs on its own thread: the keyframe reader's listener only wakes it; it takes every sample the
/// reader holds (up to 1,024 at a time) and hands them to FusionCore::offer_batch as one batch, which
/// journals them with one write and one fdatasync (group commit) before any of them is fused, counted,
/// exported or offered to the relay. While a sync runs, new samples wait in the reader and make the next
/// batch, so the batch grows with the load and the disk bounds latency, not throughput. Durability contract
/// (fusion_core.hpp): a kill -9 loses nothing that an export or a product showed as fused; the batch in
/// flight is re-delivered by the robots' transient-local writer history when the mothership restarts.
///
/// Stall watch (method gmm, dds.stall_timeout_s > 0): the service also reads speleo/robot_status; when a
/// robot reports more keyframes published than the mothership holds, its status is fresh and none of its
/// keyframes arrived for the timeout, the keyframe reader is recreated (summary.json
/// service.keyframe_reader_recreations) and the robots' writers serve their history to the new one;
/// duplicates are dropped by sequence number. This is how the mothership recovers from a robot link outage
/// longer than the discovery lease (qos/stall_detector.hpp tells the Fast DDS 2.9 story).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "speleo/mothership/exporter.hpp"
#include "speleo/mothership/fusion_core.hpp"
#include "speleo/mothership/mothership_options.hpp"
#include "speleo/qos/stall_watch.hpp"

namespace speleo::mothership {

/// @brief Counters of the DDS side (summary.json "service").
struct ServiceCounters {
  std::uint64_t samples = 0;
  std::uint64_t fused = 0;
  std::uint64_t duplicates = 0;
  std::uint64_t rejected = 0;
  std::uint64_t journal_failures = 0;
  std::uint64_t batches = 0;        ///< group commits (offer_batch calls)
  std::uint64_t largest_batch = 0;  ///< samples in the largest one
  std::uint64_t odometry_samples = 0;
  std::uint64_t products_written = 0;
  std::uint64_t product_chunks_written = 0;
  std::uint64_t product_write_failures = 0;
  std::uint64_t exports = 0;
  std::uint64_t export_failures = 0;
  std::uint64_t keyframe_reader_recreations = 0;  ///< stall watch (qos/stall_detector.hpp)
};

class MothershipService {
 public:
  /// Replays the journal, creates the DDS entities, writes a first export.
  /// @throws std::runtime_error / std::invalid_argument when something cannot be set up.
  explicit MothershipService(const MothershipOptions& options);
  ~MothershipService();
  MothershipService(const MothershipService&) = delete;
  MothershipService& operator=(const MothershipService&) = delete;

  /// Runs until request_stop(); exports every period, on request_export(), and once more at the end.
  /// Returns the exit code (0, or 1 when the final export failed).
  [[nodiscard]] int run();
  void request_stop();
  void request_export();

  [[nodiscard]] ServiceCounters counters() const;

 private:
  class Dds;  // the DDS entities (mothership_service.cpp), kept out of this header
  struct Product;

  void keyframes_available();  // the reader's listener: wake the fusion thread
  void fusion_loop();
  void on_robot_status(std::uint32_t robot_id, std::uint64_t keyframes_published);
  /// The fusion thread, at least once a second: recreates the keyframe reader when a robot is stalled.
  void watch_for_stalls();
  void on_keyframes(const std::vector<IncomingKeyframe>& batch);
  void on_odometry(std::uint32_t robot_id, std::uint64_t stamp_ns,
                   const Eigen::Vector3f& position_robot_frame);
  [[nodiscard]] bool export_now();
  void queue_keyframe_product(const IncomingKeyframe& kf, const gmm::KeyframeGmm& mission);
  void queue_summary_product(const CoreSnapshot& snapshot);
  /// method og / om: one baseline change set (or OG chunk) for the relay, with the keyframes' priority and
  /// deadline (baseline_receiver.hpp).
  void queue_baseline_product(bool octomap, std::uint32_t robot_id, std::uint64_t sequence,
                              std::vector<std::uint8_t> payload);
  void product_loop();
  [[nodiscard]] ServiceState service_state() const;

  MothershipOptions options_;
  FusionCore core_;
  Exporter exporter_;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();

  mutable std::mutex mutex_;  // counters, trajectories, flags
  std::condition_variable wake_;
  bool stop_ = false;
  bool export_requested_ = false;
  ServiceCounters counters_;
  std::map<std::uint32_t, std::vector<TrajectoryPoint>> trajectories_;

  std::mutex product_mutex_;
  std::condition_variable product_wake_;
  std::deque<std::unique_ptr<Product>> products_;
  bool product_stop_ = false;
  std::uint64_t next_product_id_ = 0;

  std::mutex fusion_mutex_;
  std::condition_variable fusion_wake_;
  bool keyframes_pending_ = false;
  bool fusion_stop_ = false;
  std::optional<qos::StallWatch> stall_;  ///< method gmm with dds.stall_timeout_s > 0 (thread-safe)

  std::unique_ptr<Dds> dds_;
  std::thread product_thread_;
  std::thread fusion_thread_;
};

}  // namespace speleo::mothership
