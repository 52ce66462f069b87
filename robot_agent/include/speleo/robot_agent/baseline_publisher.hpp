#pragma once
/// @file baseline_publisher.hpp
/// @brief Publishes a robot's OG or OM change sets (one per depth frame with changes) on speleo/og_changes
/// or speleo/octomap_changes, chunked under the 64 KB datagram bound (idl/change_set_message.hpp), through
/// the same link-budget flow controller as the keyframes.
///
/// publish() only queues the frame's changed voxels; a worker thread builds the messages (the OM .ot
/// stream is built there, off the frame loop) and writes them. With a link budget the writer publishes
/// asynchronously and DDS holds what the budget has not let out yet: the publisher counts the bytes it
/// handed to DDS and, from wait_for_acknowledgments, the bytes every matched reader has acknowledged;
/// the difference (plus its own queue) is what is still queued.
///
/// Dropping beyond the budget (`baseline: {queue_limit_s: S}`, og only): by default every change set is
/// kept and waits behind the flow controller (reliable, KEEP_ALL). With a queue limit the publisher puts a
/// tc-tbf-like drop queue in front of DDS, as the exploration harness's fast mode does
/// (explore::LinkModel, drop discipline): each frame's change set is offered as the paper's 1,472-byte
/// packets (181 cells, 8 n + 24 bytes each) to a link draining at the flow controller's rate, with a queue
/// of rate x S bytes; the packets that do not fit are dropped (never sent, counted) and the rest is
/// published as usual. What DDS is handed thus never runs more than about S seconds ahead of the link.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <thread>
#include <vector>

#include "speleo/baselines/map_method.hpp"
#include "speleo/explore/link_model.hpp"
#include "speleo/occupancy/sparse_occupancy_map.hpp"
#include "speleo/qos/participant.hpp"

namespace speleo::robot_agent {

struct BaselinePublisherOptions {
  std::uint32_t robot_id = 0;
  baselines::MapMethod method = baselines::MapMethod::kOg;  ///< og or om
  double resolution = 0.1;
  bool use_link_budget = false;  ///< the participant's flow controller (asynchronous writer)
  /// > 0 (og, with use_link_budget): drop what would queue longer than this behind the budget (see above).
  double queue_limit_s = 0.0;
};

/// Counters (stats.json "baseline").
struct BaselinePublisherStats {
  std::uint64_t change_sets_made = 0;       ///< handed to publish() (non-empty)
  std::uint64_t change_sets_published = 0;  ///< every chunk written to DDS
  std::uint64_t chunks_published = 0;
  std::uint64_t bytes_published = 0;     ///< payload: OG 8 n + 24 per chunk, OM .ot bytes
  std::uint64_t wire_bytes = 0;          ///< CDR-serialised samples (+ 4-byte encapsulation)
  std::uint64_t bytes_acknowledged = 0;  ///< wire bytes every matched reader acknowledged
  std::uint64_t bytes_queued = 0;        ///< made but not yet acknowledged (own queue + DDS history)
  std::uint64_t max_bytes_queued = 0;
  std::uint64_t voxels_published = 0;
  std::uint64_t write_retries = 0;   ///< write() refused (history full) and retried
  std::uint64_t write_failures = 0;  ///< chunks given up on at shutdown
  /// The drop queue (queue_limit_s > 0): packets offered / dropped, their 8 n + 24 bytes, and the voxels
  /// dropped (never published).
  std::uint64_t packets_offered = 0, packets_dropped = 0;
  std::uint64_t bytes_offered = 0, bytes_dropped = 0;
  std::uint64_t voxels_dropped = 0;
  std::vector<double> encode_ms;  ///< per change set: building its messages
};

class BaselinePublisher {
 public:
  /// @throws std::invalid_argument for method gmm or use_link_budget without a budget,
  /// std::runtime_error when DDS refuses an entity.
  BaselinePublisher(qos::Participant& participant, const BaselinePublisherOptions& options);
  ~BaselinePublisher();
  BaselinePublisher(const BaselinePublisher&) = delete;
  BaselinePublisher& operator=(const BaselinePublisher&) = delete;

  /// Queues one frame's changed voxels (key_less order, mission lattice); empty: nothing is sent. With a
  /// queue limit, first drops the packets the drop queue refuses (a tail of @p changes).
  void publish(std::vector<occupancy::KeyedLogOdds> changes);
  /// Nothing queued here and everything written acknowledged by the matched readers.
  [[nodiscard]] bool idle() const;
  [[nodiscard]] BaselinePublisherStats stats() const;

 private:
  class Writer;  // the DDS writer of the method's topic (baseline_publisher.cpp)
  void loop();
  /// The drop queue: shortens @p changes to the packets it admits now (caller holds mutex_).
  void admit(std::vector<occupancy::KeyedLogOdds>& changes);
  [[nodiscard]] bool stop_requested() const {
    const std::lock_guard lock(mutex_);
    return stop_;
  }

  BaselinePublisherOptions options_;
  std::unique_ptr<Writer> writer_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::vector<occupancy::KeyedLogOdds>> queue_;
  std::uint64_t queued_voxel_bytes_ = 0;  // estimate of the queue's payload (8 B per voxel)
  bool busy_ = false;
  bool stop_ = false;
  std::uint64_t next_sequence_ = 0;
  std::optional<explore::LinkModel> drop_queue_;  // queue_limit_s > 0
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  std::uint64_t next_packet_ = 0;
  BaselinePublisherStats stats_;
  std::thread thread_;
};

}  // namespace speleo::robot_agent
