#pragma once
/// @file grid_worker.hpp
/// @brief The local occupancy grid updates (GMM sampling + raytracing, ~50-70 ms per keyframe) on their own
/// thread, fed by a bounded queue, so that the frame loop (GMM fit, keyframe test, publish) keeps the
/// input's pace. Jobs (recentre, keyframe update) run in the order they were pushed. When the queue is full
/// push() waits for room (back-pressure on the frame loop) and counts the wait: nothing is dropped.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "speleo/gmm/keyframe.hpp"
#include "speleo/occupancy/gmm_update.hpp"
#include "speleo/occupancy/occupancy_grid.hpp"

namespace speleo::robot_agent {

/// @brief Counters of the worker (a snapshot).
struct GridWorkerStats {
  std::uint64_t jobs_done = 0;
  std::uint64_t full_waits = 0;  ///< pushes that waited for room
  std::size_t max_depth = 0;     ///< deepest the queue got
  std::vector<double> own_update_ms, peer_update_ms, queue_wait_ms;
};

/// @brief Owns the update thread; the grids and the generator stay the caller's but are touched only under
/// lock() while the worker runs.
class GridWorker {
 public:
  /// @p own_grid may be null (no own-only grid).
  GridWorker(occupancy::OccupancyGrid& grid, occupancy::OccupancyGrid* own_grid, std::mt19937_64& rng,
             occupancy::GmmUpdateOptions options, std::size_t capacity = 32);
  ~GridWorker();
  GridWorker(const GridWorker&) = delete;
  GridWorker& operator=(const GridWorker&) = delete;

  /// Queues a recentring of both grids on @p centre.
  void recentre(const Eigen::Vector3d& centre);
  /// Queues raytracing @p keyframe (in its source frame) moved by @p to_own_frame; @p own: this robot's own
  /// keyframe (also goes into the own-only grid).
  void update(const gmm::KeyframeGmm& keyframe, const geometry::Pose& to_own_frame, bool own);
  /// Waits until every queued job is done.
  void drain();
  [[nodiscard]] bool idle() const;
  /// Holds the grids still (for reading or writing them from another thread).
  [[nodiscard]] std::unique_lock<std::mutex> lock() const { return std::unique_lock(grid_mutex_); }
  [[nodiscard]] GridWorkerStats stats() const;

 private:
  struct Job {
    bool is_recentre = false;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    gmm::KeyframeGmm keyframe;
    geometry::Pose to_own_frame;
    bool own = false;
    std::chrono::steady_clock::time_point queued;
  };
  void push(Job job);
  void run();

  occupancy::OccupancyGrid& grid_;
  occupancy::OccupancyGrid* own_grid_;
  std::mt19937_64& rng_;
  occupancy::GmmUpdateOptions options_;
  std::size_t capacity_;
  mutable std::mutex grid_mutex_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Job> queue_;
  bool busy_ = false;
  bool stop_ = false;
  GridWorkerStats stats_;
  std::thread thread_;
};

}  // namespace speleo::robot_agent
