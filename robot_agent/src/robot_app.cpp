/// @file robot_app.cpp
/// @brief The robot agent: frames -> GMM -> keyframes -> topic; peers' keyframes -> transform -> merge ->
/// local grid; odometry at 10 Hz; stats and the final grid on disk.

#include "speleo/robot_agent/robot_app.hpp"

#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numeric>

#include <nlohmann/json.hpp>

#include "speleo/io/atomic_file.hpp"
#include "speleo/io/gmm_json.hpp"
#include "speleo/io/ply_writer.hpp"
#include "speleo/occupancy/gmm_update.hpp"
#include "speleo/robot_agent/explore_source.hpp"
#include "speleo/robot_agent/grid_file.hpp"
#include "speleo/sim/depth_camera.hpp"

namespace speleo::robot_agent {
namespace {

using Clock = std::chrono::steady_clock;

[[nodiscard]] double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

[[nodiscard]] std::uint64_t unix_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

/// Process CPU time (user + system, every thread), seconds.
[[nodiscard]] double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

/// This thread's CPU time (CLOCK_THREAD_CPUTIME_ID), milliseconds.
[[nodiscard]] double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

/// mean, p50, p95, p99, max of a sample (zeros when empty).
[[nodiscard]] nlohmann::json summary(std::vector<double> v) {
  if (v.empty()) return {{"count", 0}, {"mean", 0.0}, {"p50", 0.0}, {"p95", 0.0}, {"p99", 0.0}, {"max", 0.0}};
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) {
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
  };
  return {
      {"count", v.size()}, {"mean", std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size())},
      {"p50", at(0.5)},    {"p95", at(0.95)},
      {"p99", at(0.99)},   {"max", v.back()}};
}

[[nodiscard]] occupancy::OccupancyGridOptions grid_options(const LocalGridOptions& g,
                                                           const Eigen::Vector3d& c) {
  occupancy::OccupancyGridOptions o;
  o.resolution = g.resolution;
  for (int i = 0; i < 3; ++i) o.dims[i] = static_cast<std::uint32_t>(std::ceil(g.size_m[i] / g.resolution));
  o.centre = c;
  return o;
}

[[nodiscard]] const char* to_string(RobotPhase p) {
  switch (p) {
    case RobotPhase::kMapping:
      return "mapping";
    case RobotPhase::kInputDone:
      return "input_done";
    case RobotPhase::kSettled:
      return "settled";
  }
  return "unknown";
}

[[nodiscard]] geometry::Pose to_map_frame(const RobotOptions& o, const geometry::Pose& in_world) {
  return o.start_transform.inverse() * in_world;
}

/// Explore input: the start pose ([x, y, z, yaw], mission frame) as a hover state in the robot's map frame.
[[nodiscard]] planning::FlatState explore_start(const RobotOptions& o) {
  const auto& s = o.input.explore.start;
  const geometry::Pose map = to_map_frame(o, geometry::Pose::from_xyz_rpy(s[0], s[1], s[2], 0.0, 0.0, s[3]));
  planning::FlatState f;
  f.position = map.translation();
  f.yaw = std::atan2(map.rotation()(1, 0), map.rotation()(0, 0));
  return f;
}

[[nodiscard]] std::unique_ptr<FrameSource> frame_source_of(const RobotOptions& o,
                                                           const std::shared_ptr<MotionTimeline>& motion) {
  if (o.input.kind != InputKind::kExplore) return make_frame_source(o.input, o.camera);
  return std::make_unique<ExploreSource>(o.input.explore, o.camera, o.start_transform, motion,
                                         TeamClock{o.input.explore.time_scale});
}

}  // namespace

RobotApp::RobotApp(RobotOptions options)
    : options_(std::move(options)),
      motion_(options_.input.kind == InputKind::kExplore
                  ? std::make_shared<MotionTimeline>(explore_start(options_))
                  : nullptr),
      source_(frame_source_of(options_, motion_)),
      camera_(source_->intrinsics()),
      fitter_([&] {
        gmm::EmOptions em;
        em.components = options_.components;
        em.max_iterations = options_.max_iterations;
        em.seed = options_.em_seed;
        return em;
      }()),
      selector_([&] {
        sensors::KeyframeSelectorOptions ko;
        ko.lambda = options_.lambda;
        return ko;
      }()),
      grid_(grid_options(options_.grid, Eigen::Vector3d::Zero())),
      rng_(0x5eed0000u + options_.robot_id) {
  options_.validate();
  if (options_.input.kind == InputKind::kExplore && options_.input.explore.coverage_log)
    coverage_ = std::make_unique<CoverageRecorder>(*options_.input.explore.coverage_log);
  if (options_.grid.record_own_only)
    own_grid_ =
        std::make_unique<occupancy::OccupancyGrid>(grid_options(options_.grid, Eigen::Vector3d::Zero()));
  {
    occupancy::GmmUpdateOptions uo;
    uo.max_range = options_.grid.max_range;
    grid_worker_ = std::make_unique<GridWorker>(grid_, own_grid_.get(), rng_, uo);
  }
  for (const PeerOptions& p : options_.peers) {
    PeerProgress progress;
    progress.to_own_frame = options_.start_transform.inverse() * p.start_transform;  // T_ij = T_i^-1 T_j
    peers_.emplace(p.id, progress);
  }
  std::filesystem::create_directories(options_.output_dir);

  participant_ = std::make_unique<qos::Participant>(options_.dds);
  KeyframePublisherOptions po;
  po.robot_id = options_.robot_id;
  po.use_link_budget = options_.dds.link_budget.has_value();
  if (po.use_link_budget && options_.dds.link_budget->pacing) {
    po.pacing = qos::pacer_options(*options_.dds.link_budget);
    po.wire_cost = qos::wire_cost(*options_.dds.link_budget);
  }
  po.outbox = options_.output_dir / "outbox.sgo";
  keyframes_out_ = std::make_unique<KeyframePublisher>(*participant_, po);
  restore_own_keyframes();
  KeyframeSubscriberOptions so;
  so.ignore_robot_id = options_.robot_id;
  if (options_.stall_timeout_s > 0.0 && options_.baseline.method == baselines::MapMethod::kGmm) {
    qos::StallOptions stall;
    stall.timeout =
        std::chrono::milliseconds(std::max<std::int64_t>(1, std::llround(options_.stall_timeout_s * 1e3)));
    stall_watch_ = std::make_unique<qos::StallWatch>(stall, "peer");
    // A robot that is no peer never has a status in the watch, so it is never stalled.
    so.on_sample = [this](std::uint32_t id, std::uint64_t distinct) {
      stall_watch_->on_samples(id, distinct, Clock::now());
    };
  }
  keyframes_in_ = std::make_unique<KeyframeSubscriber>(
      *participant_, so, [this](const idl::ReceivedKeyframe& kf, const speleo::Keyframe& msg) {
        peer_keyframe_bytes_ += speleo::Keyframe::getCdrSerializedSize(msg) + 4;  // as bytes_published
        on_peer_keyframe(kf);
      });
  odometry_out_ = std::make_unique<qos::TopicWriter<speleo::Odometry, speleo::OdometryPubSubType>>(
      *participant_, idl::kOdometry);
  status_out_ = std::make_unique<qos::TopicWriter<speleo::RobotStatus, speleo::RobotStatusPubSubType>>(
      *participant_, idl::kRobotStatus);
  if (motion_) {
    ExplorerLoopOptions eo;
    eo.planner = options_.planner;
    eo.duration_s = options_.input.explore.duration_s;
    eo.clock = TeamClock{options_.input.explore.time_scale};
    eo.map_in_mission = options_.start_transform;
    std::map<std::uint32_t, ExchangePeer> peers;
    std::vector<planning::RobotRank> team = {eo.planner.explorer.rank};
    for (const PeerOptions& p : options_.peers) {
      peers[p.id] = {planning::RobotRank{p.priority, p.id},
                     options_.start_transform.inverse() * p.start_transform};
      team.push_back(peers[p.id].rank);
    }
    if (eo.planner.stagger) {  // plan in turn, not at once (explorer.hpp, "Planning slots")
      eo.planner.explorer.replan_phase = planning::staggered_phase(eo.planner.explorer.rank, team,
                                                                   eo.planner.explorer.planner.replan_period);
    }
    // Plans on a copy of the local grid once it holds an own keyframe (taken under the worker's lock).
    explorer_ = std::make_unique<ExplorerLoop>(
        eo, explore_start(options_), motion_, *participant_, options_.robot_id, std::move(peers),
        [this](occupancy::OccupancyGrid& copy) {
          if (grid_worker_->stats().own_update_ms.empty() && own_frames_in_grid_ == 0) return false;
          const auto hold = grid_worker_->lock();
          copy = grid_;
          return true;
        });
  }
  std::vector<std::uint32_t> peer_ids;
  for (const PeerOptions& p : options_.peers) peer_ids.push_back(p.id);
  peer_monitor_ = std::make_unique<PeerMonitor>(
      *participant_, options_.robot_id, peer_ids, [this](const speleo::RobotStatus& s) { on_peer_status(s); },
      [this](std::uint32_t peer, PeerChange change) { on_peer_change(peer, change); });
  if (options_.baseline.method != baselines::MapMethod::kGmm) {
    // A peer's change set counts as its keyframe does: applied here, settling as for GMMs.
    BaselineAgent::PeerVoxelsHandler into_grid;
    if (explorer_) {  // explore: a peer's voxels into the grid this robot plans on, as the fast mode's og
      into_grid = [this](std::uint32_t, std::span<const occupancy::KeyedLogOdds> voxels) {
        add_peer_voxels(voxels);
      };
    }
    baseline_ = std::make_unique<BaselineAgent>(
        *participant_, options_,
        [this](std::uint32_t peer) {
          {
            const std::lock_guard lock(peers_mutex_);
            if (const auto it = peers_.find(peer); it != peers_.end()) ++it->second.applied;
          }
          { const std::lock_guard lock(queue_mutex_); }
          queue_changed_.notify_all();
        },
        std::move(into_grid));
  }
}

RobotApp::~RobotApp() {
  explorer_.reset();  // its thread and its DDS entities, first
  request_stop();
  if (odometry_thread_.joinable()) odometry_thread_.join();
  // Readers first (no callback may reach a half-destroyed object), then writers, then the participant.
  baseline_.reset();
  peer_monitor_.reset();
  keyframes_in_.reset();
  status_out_.reset();
  odometry_out_.reset();
  keyframes_out_.reset();
  participant_.reset();
}

void RobotApp::request_stop() {
  stop_ = true;
  { const std::lock_guard lock(queue_mutex_); }
  queue_changed_.notify_all();
}

int RobotApp::run(bool exit_when_settled) {
  start_ = Clock::now();
  if (explorer_) explorer_->start();
  odometry_thread_ = std::thread([this] { odometry_loop(); });
  publish_status();
  Frame frame;
  auto next_status = start_ + std::chrono::seconds(1);
  bool written_settled = false;
  while (!stop_) {
    bool have_frame = false;
    Clock::time_point frame_due = Clock::time_point::max();
    if (phase_ == RobotPhase::kMapping) {
      if (source_->next(frame)) {
        have_frame = true;
        frame_due =
            start_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(frame.time_s));
      } else {
        input_done_wall_s_ = std::chrono::duration<double>(Clock::now() - start_).count();
        input_done_cpu_s_ = process_cpu_s();
        set_phase(RobotPhase::kInputDone);
      }
    }
    // Until the frame is due (forever once the input is done): apply peers' keyframes as they come,
    // publish the status heartbeat, and settle.
    while (!stop_) {
      drain_peer_keyframes();
      const auto now = Clock::now();
      if (now >= next_status) {
        watch_peer_stalls();
        renew_after_server_return();
        publish_status();
        io::write_file_atomic(options_.output_dir / "stats.json", stats_json());  // live view, 1 Hz
        record_link_sample();
        next_status += std::chrono::seconds(1);
      }
      if (peer_change_pending_.exchange(false)) {
        publish_status();
        io::write_file_atomic(options_.output_dir / "stats.json", stats_json());
      }
      if (phase_ == RobotPhase::kInputDone && settled()) set_phase(RobotPhase::kSettled);
      if (phase_ == RobotPhase::kSettled && !written_settled) {
        write_outputs();
        written_settled = true;
        std::cout << "robot " << options_.robot_id << ": settled" << std::endl;
        if (exit_when_settled) stop_ = true;
      }
      if (have_frame && now >= frame_due) break;
      std::unique_lock lock(queue_mutex_);
      queue_changed_.wait_until(lock, std::min(next_status, frame_due),
                                [&] { return stop_ || !queue_.empty() || peer_change_pending_; });
    }
    if (stop_) break;
    const auto started = Clock::now();
    if (started - frame_due > std::chrono::milliseconds(50)) ++frames_late_;
    frame_start_lag_ms_.push_back(std::chrono::duration<double, std::milli>(started - frame_due).count());
    const double cpu0 = thread_cpu_ms();
    process_frame(frame);
    frame_cpu_ms_.push_back(thread_cpu_ms() - cpu0);
    frame_wall_ms_.push_back(ms_since(started));
  }
  stop_ = true;
  if (explorer_) explorer_->stop();
  if (odometry_thread_.joinable()) odometry_thread_.join();
  offered_misses_at_stop_ = odometry_out_->listener().events().offered_deadline_missed;
  odometry_stopped_ = true;
  drain_peer_keyframes();
  write_outputs();
  return 0;
}

void RobotApp::set_phase(RobotPhase phase) {
  phase_ = phase;
  publish_status();
}

void RobotApp::process_frame(Frame& frame) {
  ++frames_;
  const geometry::Pose optical = to_map_frame(options_, frame.optical_in_world);
  const geometry::Pose body = sim::DepthCamera::body_pose(optical);
  {
    const std::lock_guard lock(pose_mutex_);
    const double dt = frame.time_s - last_frame_time_s_;
    if (last_frame_time_s_ >= 0.0 && dt > 0.0)
      velocity_ = (body.translation() - body_pose_.translation()) / dt;
    last_frame_time_s_ = frame.time_s;
    body_pose_ = body;
  }
  grid_worker_->recentre(body.translation());

  const sensors::PointCloud points = camera_.to_points(frame.depth);
  if (coverage_) {
    coverage_->add_frame(frame.index, frame.team_s, TeamClock{options_.input.explore.time_scale}.now(),
                         frame.optical_in_world, points);
  }
  if (baseline_) {  // og / om: raw points into the baseline map, one change set per frame; no GMM
    baseline_->process_frame(frame.optical_in_world, points);
    if (explorer_) add_own_points(optical, points);
    return;
  }
  if (points.size() < static_cast<std::size_t>(4 * options_.components)) {
    ++frames_skipped_;  // too few returns to learn K components from (facing open space, or a wall at < min)
    return;
  }
  const auto t0 = Clock::now();
  gmm::FitResult fit = fitter_.fit(points);
  fit_ms_.push_back(ms_since(t0));
  const sensors::Frustum frustum(source_->intrinsics(), optical);
  if (!selector_.consider(frustum).is_keyframe) return;
  ++keyframes_made_;
  gmm::KeyframeGmm kf{fit.mixture.transformed(optical), optical};
  if (!keyframes_out_->publish(kf))
    std::cerr << "robot " << options_.robot_id
              << ": keyframe not written (refused by DDS, or held back by its outbox)" << std::endl;
  add_keyframe(kf, true, geometry::Pose(), kf);
}

void RobotApp::add_keyframe(const gmm::KeyframeGmm& kf_own_frame, bool own,
                            const geometry::Pose& to_own_frame, const gmm::KeyframeGmm& kf_source_frame) {
  map_ = map_.empty() ? kf_own_frame.mixture : gmm::merge({map_, kf_own_frame.mixture});
  grid_worker_->update(kf_source_frame, to_own_frame, own);  // raytraced on the worker thread, in order
}

void RobotApp::restore_own_keyframes() {
  // A restart: the keyframes the outbox gave back (published again by the publisher) rebuild the own map
  // and grid as they were.
  const std::vector<speleo::Keyframe>& back = keyframes_out_->replayed();
  for (const speleo::Keyframe& msg : back) {
    const idl::KeyframeCheck check = idl::from_message(msg);
    if (!check) continue;  // it was made here; cannot happen short of a changed build
    add_keyframe(check.value->keyframe, true, geometry::Pose(), check.value->keyframe);
  }
  if (!back.empty())
    std::cout << "robot " << options_.robot_id << ": restarted with " << back.size()
              << " keyframes from its outbox, next sequence number " << keyframes_out_->next_sequence_number()
              << std::endl;
  keyframes_out_->release_replayed();
}

void RobotApp::on_peer_keyframe(const idl::ReceivedKeyframe& kf) {
  {
    const std::lock_guard lock(queue_mutex_);
    queue_.push_back({kf, Clock::now()});
  }
  queue_changed_.notify_all();
}

void RobotApp::drain_peer_keyframes() {
  while (true) {
    PeerKeyframe item;
    {
      const std::lock_guard lock(queue_mutex_);
      if (queue_.empty()) return;
      item = std::move(queue_.front());
      queue_.pop_front();
    }
    const std::uint32_t id = item.keyframe.header.robot_id;
    geometry::Pose to_own;
    {
      const std::lock_guard lock(peers_mutex_);
      const auto it = peers_.find(id);
      if (it == peers_.end()) {
        ++unknown_peer_keyframes_;  // not in this mission's peer list: no relative transform to apply
        continue;
      }
      to_own = it->second.to_own_frame;
    }
    // Eq. 1 on the mixture and the sensor pose: into this robot's map frame.
    const gmm::KeyframeGmm& src = item.keyframe.keyframe;
    const gmm::KeyframeGmm mine{src.mixture.transformed(to_own), to_own * src.sensor_pose};
    add_keyframe(mine, false, to_own, src);
    peer_latency_ms_.push_back(ms_since(item.received_at));
    const std::lock_guard lock(peers_mutex_);
    ++peers_[id].applied;
  }
}

void RobotApp::on_peer_status(const speleo::RobotStatus& s) {
  if (s.robot_id() == options_.robot_id) return;
  bool wake = false;
  {
    const std::lock_guard lock(peers_mutex_);
    const auto it = peers_.find(s.robot_id());
    if (it == peers_.end()) return;
    if (stall_watch_) stall_watch_->on_status(s.robot_id(), s.keyframes_published(), Clock::now());
    if (s.state() == speleo::ROBOT_STOPPED && !it->second.input_done) {
      it->second.input_done = true;
      it->second.final_published = s.keyframes_published();
      wake = true;
    }
  }
  if (wake) {
    { const std::lock_guard lock(queue_mutex_); }
    queue_changed_.notify_all();
  }
}

void RobotApp::on_peer_change(std::uint32_t peer, PeerChange change) {
  std::cout << "robot " << options_.robot_id << ": peer " << peer << " " << to_string(change)
            << (change == PeerChange::kLost ? " (odometry liveliness lease expired)" : "") << std::endl;
  peer_change_pending_ = true;
  { const std::lock_guard lock(queue_mutex_); }
  queue_changed_.notify_all();
}

void RobotApp::watch_peer_stalls() {
  if (!stall_watch_) return;
  const std::optional<std::string> why = stall_watch_->take_stalled(Clock::now());
  if (!why) return;
  std::cout << "robot " << options_.robot_id << ": no keyframe for " << options_.stall_timeout_s << " s from "
            << *why << ": recreating the keyframe reader" << std::endl;
  keyframes_in_->recreate_reader();
}

void RobotApp::renew_after_server_return() {
  const qos::ServerWatch* watch = participant_->server_watch();
  if (watch == nullptr || watch->returns() == server_returns_seen_) return;
  server_returns_seen_ = watch->returns();
  // The peers re-matched this robot's writer from scratch while it kept its old proxies of their readers
  // (server_watch.hpp): a new writer, and the history again, leave no stale proxy on either side.
  const std::size_t n = keyframes_out_->renew_writer();
  std::cout << "robot " << options_.robot_id << ": the discovery server is back after a loss ("
            << watch->losses() << " so far): renewed the keyframe writer, " << n << " keyframes written again"
            << std::endl;
}

bool RobotApp::settled() const {
  const std::lock_guard lock(peers_mutex_);
  for (const auto& [id, p] : peers_) {
    if (peer_monitor_->peer(id).lost) continue;  // a lost peer publishes nothing more: do not wait for it
    if (!p.input_done || p.applied < p.final_published) return false;
  }
  if (baseline_ && !baseline_->idle()) return false;  // own change sets not all out and acknowledged
  return grid_worker_->idle();                        // every applied keyframe is in the grid
}

std::uint64_t RobotApp::deadline_misses() const {
  const std::uint64_t offered = odometry_stopped_
                                    ? offered_misses_at_stop_.load()
                                    : odometry_out_->listener().events().offered_deadline_missed;
  return offered + peer_monitor_->deadline_misses();
}

void RobotApp::publish_status() {
  const KeyframePublisherStats ks = keyframes_out_->stats();
  const KeyframeSubscriberStats rs = keyframes_in_->stats();
  speleo::RobotStatus s;
  s.robot_id(options_.robot_id);
  s.stamp_ns(unix_ns());
  s.state(phase_ == RobotPhase::kMapping ? speleo::ROBOT_MAPPING : speleo::ROBOT_STOPPED);
  s.keyframes_published(ks.keyframes_published);
  s.bytes_published(ks.bytes_published);
  if (baseline_) {  // og / om: change sets take the keyframes' place (peers settle on this count)
    const BaselinePublisherStats bs = baseline_->publisher_stats();
    s.keyframes_published(bs.change_sets_made);
    s.bytes_published(bs.bytes_published);
  }
  s.peer_keyframes_received(rs.received);
  std::uint64_t applied = 0;
  {
    const std::lock_guard lock(peers_mutex_);
    for (const auto& [id, p] : peers_) applied += p.applied;
  }
  s.peer_keyframes_applied(applied);
  s.sequence_gaps(rs.sequence_gaps);
  s.deadline_misses(deadline_misses());
  s.message(to_string(phase_.load()));
  if (status_out_->write(s)) ++status_published_;
  io::write_file_atomic(
      options_.output_dir / "status.json",
      nlohmann::json{{"robot_id", options_.robot_id}, {"state", to_string(phase_.load())}}.dump() + "\n");
}

void RobotApp::odometry_loop() {
  // Exactly the configured rate (10 Hz) on an absolute schedule; the QoS deadline (150 ms, see
  // speleo_qos.xml) allows half a period of wake-up jitter, so a miss means a pose really went missing.
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / options_.odometry_rate_hz));
  speleo::Odometry msg;
  msg.robot_id(options_.robot_id);
  std::uint64_t seq = 0;
  std::mutex m;
  std::condition_variable never;
  for (auto next = Clock::now(); !stop_; next += period) {
    {
      std::unique_lock lock(m);
      // Woken only by the schedule; stop_ is checked every period.
      never.wait_until(lock, next, [&] { return stop_.load(); });
    }
    if (stop_) break;
    geometry::Pose body;
    Eigen::Vector3d v;
    if (motion_) {  // explore: where the committed motion has the robot now
      const planning::FlatState now = motion_->state_at(TeamClock{options_.input.explore.time_scale}.now());
      body = now.body_pose();
      v = body.rotation().transpose() * now.velocity;
    } else {
      const std::lock_guard lock(pose_mutex_);
      body = body_pose_;
      v = body.rotation().transpose() * velocity_;
    }
    msg.sequence_number(seq++);
    msg.stamp_ns(unix_ns());
    msg.pose(body.to_wire());
    msg.twist(
        {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z()), 0.f, 0.f, 0.f});
    if (odometry_out_->write(msg)) {
      ++odometry_published_;
    } else {
      ++odometry_failures_;
    }
  }
}

void RobotApp::add_own_points(const geometry::Pose& optical_in_map, const sensors::PointCloud& points) {
  // The fast mode's og robot: every pixel_stride^2-th valid point of its own frame raytraced into the grid
  // it plans on (the GMM robot's grid is built from its keyframes instead).
  constexpr std::size_t kEvery = 4;
  const Eigen::Matrix3f r = optical_in_map.rotation().cast<float>();
  const Eigen::Vector3f t = optical_in_map.translation().cast<float>();
  std::vector<Eigen::Vector3f> sparse;
  sparse.reserve(points.size() / kEvery + 1);
  for (std::size_t i = 0; i < points.size(); i += kEvery) sparse.push_back(r * points[i] + t);
  occupancy::InsertOptions insert;
  insert.max_range = options_.grid.max_range;
  const auto hold = grid_worker_->lock();
  (void)grid_.insert_points(t, sparse, insert);
  ++own_frames_in_grid_;
}

void RobotApp::add_peer_voxels(std::span<const occupancy::KeyedLogOdds> voxels) {
  // Change sets are keyed in the mission frame; this robot's grid lives in its map frame.
  const geometry::Pose to_map = options_.start_transform.inverse();
  const double res = options_.baseline.resolution;
  const auto hold = grid_worker_->lock();
  for (const occupancy::KeyedLogOdds& v : voxels) {  // each voxel's centre, placed in the cell holding it
    const Eigen::Vector3d centre = (v.key.cast<double>() + Eigen::Vector3d::Constant(0.5)) * res;
    if (const auto index = grid_.index_of(to_map.apply(centre))) grid_.set_log_odds(*index, v.log_odds);
  }
}

std::pair<std::uint64_t, std::uint64_t> RobotApp::map_bytes() const {
  if (baseline_) {
    return {baseline_->publisher_stats().bytes_published, baseline_->subscriber_stats().assembler.bytes};
  }
  return {keyframes_out_->stats().bytes_published, peer_keyframe_bytes_.load()};
}

void RobotApp::record_link_sample() {
  if (!coverage_) return;
  const auto [sent, received] = map_bytes();
  coverage_->add_link_sample(TeamClock{options_.input.explore.time_scale}.now(), sent, received);
}

namespace {

/// The keyframe writer's link shaper (null without one): what it was offered and sent, its worst backlog.
[[nodiscard]] nlohmann::json shaper_json(const qos::LinkShaper* shaper) {
  if (shaper == nullptr) return nullptr;
  const qos::LinkShaperStats s = shaper->stats();
  return {{"offered_bytes", s.offered_bytes},
          {"datagrams", s.datagrams},
          {"ip_bytes", s.ip_bytes},
          {"max_backlog_bytes", s.max_backlog_bytes},
          {"backlog_bytes", shaper->backlog_bytes()},
          {"send_failures", s.send_failures},
          {"dropped_at_stop", s.dropped_at_stop},
          {"duplicates_dropped", s.duplicates_dropped},
          {"heartbeats_replaced", s.heartbeats_replaced}};
}

}  // namespace

std::string RobotApp::stats_json() const {
  using nlohmann::json;
  const KeyframePublisherStats ks = keyframes_out_->stats();
  const KeyframeSubscriberStats rs = keyframes_in_->stats();
  const qos::WriterEvents ow = odometry_out_->listener().events();
  const qos::ReaderEvents orr = peer_monitor_->odometry_events();
  const std::map<std::uint32_t, PeerLiveness> liveness = peer_monitor_->peers();
  const double wall_s = std::chrono::duration<double>(Clock::now() - start_).count();
  const double cpu_s = process_cpu_s();
  json peers = json::object();
  std::uint64_t applied = 0;
  {
    const std::lock_guard lock(peers_mutex_);
    for (const auto& [id, p] : peers_) {
      applied += p.applied;
      json j = {{"applied", p.applied}, {"input_done", p.input_done}, {"final_published", p.final_published}};
      const auto l = liveness.find(id);
      const PeerLiveness pl = l == liveness.end() ? PeerLiveness{} : l->second;
      j["alive"] = pl.alive;
      j["lost"] = pl.lost;
      j["left"] = pl.left;
      j["times_lost"] = pl.times_lost;
      j["lost_at_unix_ms"] = pl.lost_at_unix_ms;
      j["odometry_received"] = pl.odometry_received;
      j["deadline_misses"] = pl.deadline_misses;
      j["deadline_misses_after_gone"] = pl.deadline_misses_after_gone;
      if (const auto it = rs.peers.find(id); it != rs.peers.end()) {
        j["received"] = it->second.received;
        j["distinct"] = it->second.distinct;
        j["duplicates"] = it->second.duplicates;
        j["sequence_gaps"] = it->second.gaps;
        j["out_of_order"] = it->second.out_of_order;
      } else {
        j["received"] = 0;
        j["distinct"] = 0;
        j["duplicates"] = 0;
      }
      peers[std::to_string(id)] = j;
    }
  }
  json rejected = json::object();
  for (std::size_t i = 1; i < idl::kKeyframeRejectionCount; ++i) {
    rejected[std::string(to_string(static_cast<idl::KeyframeRejection>(i)))] = rs.rejected_by_reason[i];
  }
  const GridWorkerStats gw = grid_worker_->stats();
  std::array<std::size_t, 3> counts{};
  {
    const auto hold = grid_worker_->lock();
    counts = grid_.counts();
  }
  json j = {
      {"robot_id", options_.robot_id},
      {"state", to_string(phase_.load())},
      {"frames", frames_},
      {"frames_total", source_->frame_count()},
      {"frames_late", frames_late_},
      {"frames_skipped", frames_skipped_},
      {"keyframes_made", keyframes_made_},
      {"keyframes_published", ks.keyframes_published},
      {"bytes_published", ks.bytes_published},
      {"keyframe_write_failures", ks.write_failures},
      {"keyframes_replayed", ks.replayed},
      {"keyframe_writer_renewals", ks.writer_renewals},
      {"keyframes_rewritten", ks.rewritten},
      {"discovery_server_losses",
       participant_ && participant_->server_watch() ? participant_->server_watch()->losses() : 0},
      {"outbox",
       {{"file", "outbox.sgo"},
        {"records", ks.outbox_records},
        {"append_failures", ks.outbox_failures},
        {"holds", ks.outbox_holds},
        {"held", ks.held}}},
      {"peer_keyframes_received", rs.received},
      {"peer_keyframes_applied", applied},
      {"peer_keyframes_rejected", rs.rejected},
      {"peer_keyframe_duplicates", rs.duplicates},
      {"peer_keyframes_refused_unbound", rs.refused_unbound},
      {"dds_samples_refused_unbound", participant_ ? participant_->refused_unbound() : 0},
      {"keyframe_reader_recreations", rs.reader_recreations},
      {"peer_keyframes_rejected_by_reason", rejected},
      {"unknown_peer_keyframes", unknown_peer_keyframes_},
      {"sequence_gaps", rs.sequence_gaps},
      {"deadline_misses", deadline_misses()},
      {"peers_lost", peer_monitor_->peers_lost()},
      {"odometry",
       {{"published", odometry_published_.load()},
        {"write_failures", odometry_failures_.load()},
        {"received", peer_monitor_->odometry_received()},
        {"offered_deadline_missed",
         odometry_stopped_ ? offered_misses_at_stop_.load() : ow.offered_deadline_missed},
        {"offered_deadline_missed_after_stop",
         odometry_stopped_ ? ow.offered_deadline_missed - offered_misses_at_stop_.load() : 0},
        {"requested_deadline_missed_live_peers", peer_monitor_->deadline_misses()},
        {"requested_deadline_missed_all", orr.requested_deadline_missed},
        {"rate_hz", options_.odometry_rate_hz},
        {"schedule_period_ms", 1000.0 / options_.odometry_rate_hz}}},
      {"status_published", status_published_.load()},
      {"peers", peers},
      {"frame_wall_ms", summary(frame_wall_ms_)},
      {"frame_cpu_ms", summary(frame_cpu_ms_)},
      {"frame_start_lag_ms", summary(frame_start_lag_ms_)},
      {"fit_ms", summary(fit_ms_)},
      {"own_grid_update_ms", summary(gw.own_update_ms)},
      {"peer_grid_update_ms", summary(gw.peer_update_ms)},
      {"grid_worker",
       {{"jobs_done", gw.jobs_done},
        {"queue_full_waits", gw.full_waits},
        {"max_queue_depth", gw.max_depth},
        {"queue_wait_ms", summary(gw.queue_wait_ms)}}},
      {"peer_apply_latency_ms", summary(peer_latency_ms_)},
      {"cpu",
       {{"wall_s", wall_s},
        {"process_cpu_s", cpu_s},
        {"share", wall_s > 0 ? cpu_s / wall_s : 0.0},
        {"input_wall_s", input_done_wall_s_},
        {"input_cpu_s", input_done_cpu_s_},
        {"input_share", input_done_wall_s_ > 0 ? input_done_cpu_s_ / input_done_wall_s_ : 0.0}}},
      {"grid",
       {{"resolution", grid_.resolution()},
        {"dims", {grid_.dims()[0], grid_.dims()[1], grid_.dims()[2]}},
        {"origin", {grid_.origin().x(), grid_.origin().y(), grid_.origin().z()}},
        {"unknown", counts[0]},
        {"free", counts[1]},
        {"occupied", counts[2]},
        {"file", "grid.bin"}}},
      {"explore", explorer_ ? explorer_->stats_json() : json(nullptr)},
      {"peer_bytes_received", map_bytes().second},
      {"coverage_log", coverage_ ? coverage_->stats_json() : json(nullptr)},
      {"gmm_map_components", map_.size()},
      {"dds",
       {{"domain_id", options_.dds.domain_id},
        {"transport", std::string(qos::to_string(options_.dds.transport.kind))},
        {"link_budget_bps", options_.dds.link_budget ? options_.dds.link_budget->bits_per_second() : 0.0},
        {"paced", options_.dds.link_budget && options_.dds.link_budget->pacing.has_value()},
        {"shaped", keyframes_out_ && keyframes_out_->stats().shaped},
        {"map_wire_bytes", keyframes_out_ ? keyframes_out_->stats().paced_wire_bytes : 0},
        {"shaper", shaper_json(participant_ ? participant_->shaper() : nullptr)},
        {"stall_timeout_s", stall_watch_ ? options_.stall_timeout_s : 0.0}}},
  };
  j["method"] = std::string(baselines::to_string(options_.baseline.method));
  if (baseline_) {
    const nlohmann::json b = baseline_->stats_json();
    j["change_sets_published"] = b["change_sets_published"];
    j["bytes_published"] = b["bytes_published"];
    j["bytes_queued"] = b["bytes_queued"];
    j["peer_change_sets_received"] = baseline_->subscriber_stats().assembler.sets_completed;
    j["peer_change_sets_applied"] = applied;
    j["baseline"] = b;
  }
  return j.dump(2) + "\n";
}

void RobotApp::write_outputs() {
  const std::filesystem::path& dir = options_.output_dir;
  grid_worker_->drain();
  if (explorer_) explorer_->write_flown(dir / "flown.csv");
  {
    const auto hold = grid_worker_->lock();
    write_grid_file(dir / "grid.bin", grid_, options_.robot_id);
    if (own_grid_) write_grid_file(dir / "grid_own.bin", *own_grid_, options_.robot_id);
    sensors::PointCloud occupied;
    for (std::uint32_t i = 0; i < grid_.size(); ++i) {
      if (grid_.occupancy(i) == occupancy::Occupancy::occupied)
        occupied.push_back(grid_.voxel_centre(i).cast<float>());
    }
    io::write_ply(dir / "grid_occupied.ply", occupied);
  }
  if (!map_.empty()) io::write_map_json(dir / "map.json", gmm::KeyframeGmm{map_, geometry::Pose()});
  if (baseline_) baseline_->write_outputs(dir);
  if (coverage_) {
    record_link_sample();
    coverage_->write(dir);
  }
  io::write_file_atomic(dir / "stats.json", stats_json());
  io::write_file_atomic(
      dir / "status.json",
      nlohmann::json{{"robot_id", options_.robot_id}, {"state", to_string(phase_.load())}}.dump() + "\n");
}

}  // namespace speleo::robot_agent
