/// @file grid_worker.cpp
/// @brief The grid update thread and its bounded queue.

#include "speleo/robot_agent/grid_worker.hpp"

#include <algorithm>

namespace speleo::robot_agent {

using Clock = std::chrono::steady_clock;

GridWorker::GridWorker(occupancy::OccupancyGrid& grid, occupancy::OccupancyGrid* own_grid,
                       std::mt19937_64& rng, occupancy::GmmUpdateOptions options, std::size_t capacity)
    : grid_(grid),
      own_grid_(own_grid),
      rng_(rng),
      options_(options),
      capacity_(std::max<std::size_t>(1, capacity)) {
  thread_ = std::thread([this] { run(); });
}

GridWorker::~GridWorker() {
  {
    const std::lock_guard l(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  thread_.join();
}

void GridWorker::recentre(const Eigen::Vector3d& centre) {
  Job j;
  j.is_recentre = true;
  j.centre = centre;
  push(std::move(j));
}

void GridWorker::update(const gmm::KeyframeGmm& keyframe, const geometry::Pose& to_own_frame, bool own) {
  Job j;
  j.keyframe = keyframe;
  j.to_own_frame = to_own_frame;
  j.own = own;
  push(std::move(j));
}

void GridWorker::push(Job job) {
  std::unique_lock l(mutex_);
  if (queue_.size() >= capacity_) {
    ++stats_.full_waits;
    changed_.wait(l, [&] { return queue_.size() < capacity_ || stop_; });
  }
  job.queued = Clock::now();
  queue_.push_back(std::move(job));
  stats_.max_depth = std::max(stats_.max_depth, queue_.size());
  l.unlock();
  changed_.notify_all();
}

void GridWorker::drain() {
  std::unique_lock l(mutex_);
  changed_.wait(l, [&] { return (queue_.empty() && !busy_) || stop_; });
}

bool GridWorker::idle() const {
  const std::lock_guard l(mutex_);
  return queue_.empty() && !busy_;
}

GridWorkerStats GridWorker::stats() const {
  const std::lock_guard l(mutex_);
  return stats_;
}

void GridWorker::run() {
  while (true) {
    Job job;
    {
      std::unique_lock l(mutex_);
      changed_.wait(l, [&] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping with nothing left
      job = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
      stats_.queue_wait_ms.push_back(
          std::chrono::duration<double, std::milli>(Clock::now() - job.queued).count());
    }
    changed_.notify_all();  // room for a waiting push
    const auto t0 = Clock::now();
    {
      const std::lock_guard g(grid_mutex_);
      if (job.is_recentre) {
        grid_.recentre(job.centre);
        if (own_grid_) own_grid_->recentre(job.centre);
      } else {
        (void)occupancy::update_from_keyframe(grid_, job.keyframe, job.to_own_frame, rng_, options_);
        if (job.own && own_grid_)
          (void)occupancy::update_from_keyframe(*own_grid_, job.keyframe, job.to_own_frame, rng_, options_);
      }
    }
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    {
      const std::lock_guard l(mutex_);
      busy_ = false;
      ++stats_.jobs_done;
      if (!job.is_recentre) (job.own ? stats_.own_update_ms : stats_.peer_update_ms).push_back(ms);
    }
    changed_.notify_all();
  }
}

}  // namespace speleo::robot_agent
