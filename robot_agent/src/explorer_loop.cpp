/// @file explorer_loop.cpp
/// @brief The planning thread of an exploring robot.

#include "speleo/robot_agent/explorer_loop.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include "speleo/io/atomic_file.hpp"
#include "speleo/robot_agent/plan_lateness.hpp"

namespace speleo::robot_agent {
namespace {

using Clock = std::chrono::steady_clock;

[[nodiscard]] double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

/// count, mean, p50, max (zeros when empty).
[[nodiscard]] nlohmann::json summary(std::vector<double> v) {
  if (v.empty()) return {{"count", 0}, {"mean", 0.0}, {"p50", 0.0}, {"max", 0.0}};
  std::sort(v.begin(), v.end());
  return {{"count", v.size()},
          {"mean", std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size())},
          {"p50", v[v.size() / 2]},
          {"max", v.back()}};
}

/// count, p50, p99, max (nearest rank; zeros when empty).
[[nodiscard]] nlohmann::json spread(const std::vector<double>& v) {
  return {{"count", v.size()},
          {"p50", percentile(v, 0.5)},
          {"p99", percentile(v, 0.99)},
          {"max", v.empty() ? 0.0 : *std::max_element(v.begin(), v.end())}};
}

[[nodiscard]] planning::FlatState at_time(planning::FlatState s, double t) {
  s.time = t;
  return s;
}

}  // namespace

ExplorerLoop::ExplorerLoop(ExplorerLoopOptions options, const planning::FlatState& start,
                           std::shared_ptr<MotionTimeline> motion, qos::Participant& participant,
                           std::uint32_t own_id, std::map<std::uint32_t, ExchangePeer> peers,
                           GridSnapshot snapshot)
    : options_(std::move(options)),
      motion_(std::move(motion)),
      exchange_(participant, own_id, std::move(peers), motion_, options_.clock),
      snapshot_(std::move(snapshot)),
      explorer_(at_time(start, options_.clock.now()), options_.planner.explorer) {
  if (!(options_.duration_s > 0.0)) throw std::invalid_argument("explore: duration_s must be > 0");
  if (!(options_.tick_s > 0.0)) throw std::invalid_argument("explore: tick_s must be > 0");
}

ExplorerLoop::~ExplorerLoop() {
  stop();
}

void ExplorerLoop::start() {
  if (thread_.joinable()) return;
  end_time_ = options_.clock.now() + options_.duration_s;
  thread_ = std::thread([this] { run(); });
  recorder_ = std::thread([this] { run_recorder(); });
}

void ExplorerLoop::stop() {
  {
    const std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  if (recorder_.joinable()) recorder_.join();
}

void ExplorerLoop::run_recorder() {
  const auto tick =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.tick_s));
  for (auto next = Clock::now(); true; next += tick) {
    {
      std::unique_lock lock(mutex_);
      if (wake_.wait_until(lock, next, [&] { return stop_; })) return;
    }
    if (Clock::now() > next + tick) next = Clock::now();  // starved of CPU: do not burst
    record(options_.clock.now());
  }
}

void ExplorerLoop::run() {
  const auto tick =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.tick_s));
  for (auto next = Clock::now(); true; next += tick) {
    {
      std::unique_lock lock(mutex_);
      if (wake_.wait_until(lock, next, [&] { return stop_; })) return;
    }
    if (Clock::now() > next + tick) next = Clock::now();  // fell behind (a long plan): do not burst
    const double now = options_.clock.now();
    if (now < end_time_) {
      cycle(now);
    } else {
      const std::lock_guard lock(mutex_);
      finished_ = true;
    }
  }
}

void ExplorerLoop::record(double team_now) {
  const planning::FlatState s = motion_->state_at(team_now);
  const geometry::Pose world = options_.map_in_mission * s.body_pose();
  const Eigen::Matrix3d& r = world.rotation();
  Sample sample{TeamClock::unix_s(), team_now, world.translation(), std::atan2(r(1, 0), r(0, 0))};
  const std::lock_guard lock(mutex_);
  if (!flown_.empty()) distance_m_ += (sample.position - flown_.back().position).norm();
  flown_.push_back(sample);
}

void ExplorerLoop::cycle(double team_now) {
  const double ahead = team_now + options_.planner.lead_s;
  if (ahead > explorer_.time()) (void)explorer_.advance(ahead - explorer_.time());
  if (!explorer_.replan_due()) return;
  if (!snapshot_(grid_copy_)) {
    const std::lock_guard lock(mutex_);
    ++waits_for_map_;
    return;
  }
  const std::vector<planning::PeerTrajectory> peers = exchange_.peers();
  const std::vector<double> ages = exchange_.plan_ages(team_now);
  const double oldest_slot = explorer_.next_replan_time();
  const auto wall0 = Clock::now();
  const double cpu0 = thread_cpu_ms();
  const planning::ExplorerCycle& c =
      explorer_.replan(grid_copy_, peers, options_.planner.seed + explorer_.stats().cycles);
  const double cpu_ms = thread_cpu_ms() - cpu0;
  const double wall_ms = std::chrono::duration<double, std::milli>(Clock::now() - wall0).count();
  const double done = options_.clock.now();
  if (c.adopted) motion_->commit(explorer_.committed_primitive(), explorer_.committed_stopping());
  // Every cycle, so the 1 s deadline sees a live planner; samples 0.1 s apart (the primitives' spacing).
  (void)exchange_.publish(sample_committed(*motion_, done, 0.1, speleo::MAX_TRAJECTORY_WAYPOINTS));
  const std::lock_guard lock(mutex_);
  if (c.adopted && done > ahead) ++late_;
  const PlanRound round =
      plan_round(oldest_slot, options_.planner.explorer.planner.replan_period, explorer_.time(), done);
  lateness_s_.push_back(round.lateness_s);
  peer_plan_age_s_.insert(peer_plan_age_s_.end(), ages.begin(), ages.end());
  skipped_slots_ += round.skipped;
  plan_wall_ms_.push_back(wall_ms);
  plan_cpu_ms_.push_back(cpu_ms);
  explorer_stats_ = explorer_.stats();
}

nlohmann::json ExplorerLoop::stats_json() const {
  const TrajectoryExchangeStats x = exchange_.stats();
  nlohmann::json by_peer = nlohmann::json::object();
  for (const auto& [id, n] : x.received_by_peer) by_peer[std::to_string(id)] = n;
  const std::lock_guard lock(mutex_);
  const planning::ExplorerStats& e = explorer_stats_;
  return {
      {"plans", e.cycles},
      {"plans_adopted", e.adopted},
      {"plan_failures", e.fallbacks},
      {"plans_late", late_},
      {"waits_for_map", waits_for_map_},
      {"inter_robot_rejections", e.inter_robot_rejected},
      {"trajectories_published", x.published},
      {"trajectory_write_failures", x.write_failures},
      {"trajectories_received", x.received},
      {"trajectories_received_by_peer", by_peer},
      {"trajectories_rejected", x.rejected},
      {"peer_odometry_received", x.odometry_received},
      // null until a peer's odometry arrived
      {"min_peer_distance_m", std::isfinite(x.min_peer_distance_m) ? nlohmann::json(x.min_peer_distance_m)
                                                                   : nlohmann::json(nullptr)},
      {"distance_flown_m", distance_m_},
      {"finished", finished_},
      {"duration_s", options_.duration_s},
      {"time_scale", options_.clock.scale},
      {"budget", options_.planner.explorer.planner.budget},
      {"priority", options_.planner.explorer.rank.priority},
      {"robot_radius", options_.planner.explorer.inter_robot.robot_radius},
      {"plan_wall_ms", summary(plan_wall_ms_)},
      {"plan_cpu_ms", summary(plan_cpu_ms_)},
      // Each round against its 1 Hz slot (plan_lateness.hpp), team seconds.
      {"plan_lateness_s", spread(lateness_s_)},
      {"plan_slots_skipped", skipped_slots_},
      // Team-clock phase of the planning slots (planner `stagger`); null: slots from the robot's start.
      {"replan_phase_s", options_.planner.explorer.replan_phase
                             ? nlohmann::json(*options_.planner.explorer.replan_phase)
                             : nlohmann::json(nullptr)},
      // At each cycle, how old each peer's newest known plan was; and each plan's trip to this robot.
      {"peer_plan_age_s", spread(peer_plan_age_s_)},
      {"trajectory_latency_s", spread(x.latency_s)},
      {"replan_period_s", options_.planner.explorer.planner.replan_period},
      {"lead_s", options_.planner.lead_s},
      {"flown_file", "flown.csv"},
  };
}

void ExplorerLoop::write_flown(const std::filesystem::path& file) const {
  std::ostringstream out;
  out.precision(17);
  out << "unix_s,team_s,x,y,z,yaw\n";
  {
    const std::lock_guard lock(mutex_);
    for (const Sample& s : flown_) {
      out << s.unix_s << ',' << s.team_s << ',' << s.position.x() << ',' << s.position.y() << ','
          << s.position.z() << ',' << s.yaw << '\n';
    }
  }
  io::write_file_atomic(file, out.str());
}

}  // namespace speleo::robot_agent
