/// @file baseline_agent.cpp
/// @brief BaselineAgent: raw points -> own OG / OM map -> change sets out; peers' change sets -> fusion.

#include "speleo/robot_agent/baseline_agent.hpp"

#include <algorithm>
#include <chrono>
#include <numeric>
#include <stdexcept>

#include "speleo/baselines/occupied_outputs.hpp"

namespace speleo::robot_agent {
namespace {

using Clock = std::chrono::steady_clock;

[[nodiscard]] occupancy::OccupancyGridOptions map_options(double resolution) {
  occupancy::OccupancyGridOptions o;  // OctoMap's sensor model, lattice anchored at 0 (mission frame)
  o.resolution = resolution;
  return o;
}

[[nodiscard]] nlohmann::json summary(std::vector<double> v) {
  if (v.empty()) return {{"count", 0}, {"mean", 0.0}, {"p50", 0.0}, {"p95", 0.0}, {"max", 0.0}};
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) {
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
  };
  return {{"count", v.size()},
          {"mean", std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size())},
          {"p50", at(0.5)},
          {"p95", at(0.95)},
          {"max", v.back()}};
}

}  // namespace

BaselineAgent::BaselineAgent(qos::Participant& participant, const RobotOptions& options,
                             AppliedHandler on_applied, PeerVoxelsHandler on_peer_voxels)
    : options_(options),
      on_applied_(std::move(on_applied)),
      on_peer_voxels_(std::move(on_peer_voxels)),
      own_(map_options(options.baseline.resolution)),
      fusion_(baselines::default_fusion_model()) {
  if (options_.baseline.method == baselines::MapMethod::kGmm)
    throw std::invalid_argument("baseline agent: method must be og or om");
  insert_.max_range = options_.grid.max_range;
  BaselinePublisherOptions po;
  po.robot_id = options_.robot_id;
  po.method = options_.baseline.method;
  po.resolution = options_.baseline.resolution;
  po.use_link_budget = options_.dds.link_budget.has_value();
  po.queue_limit_s = options_.baseline.queue_limit_s;
  publisher_ = std::make_unique<BaselinePublisher>(participant, po);
  BaselineSubscriberOptions so;
  so.method = options_.baseline.method;
  so.resolution = options_.baseline.resolution;
  so.ignore_robot_id = options_.robot_id;
  subscriber_ = std::make_unique<BaselineSubscriber>(
      participant, so,
      [this](std::uint32_t robot, std::span<const occupancy::KeyedLogOdds> v, bool complete) {
        on_peer_chunk(robot, v, complete);
      });
}

BaselineAgent::~BaselineAgent() {
  subscriber_.reset();
  publisher_.reset();
}

void BaselineAgent::process_frame(const geometry::Pose& optical_in_mission,
                                  const sensors::PointCloud& points) {
  const auto t0 = Clock::now();
  const Eigen::Matrix3f r = optical_in_mission.rotation().cast<float>();
  const Eigen::Vector3f t = optical_in_mission.translation().cast<float>();
  std::vector<Eigen::Vector3f> world;
  world.reserve(points.size());
  for (const Eigen::Vector3f& p : points) world.push_back(r * p + t);
  const occupancy::InsertStats s = own_.insert_points(t, world, insert_);
  std::vector<occupancy::KeyedLogOdds> changes = own_.last_changes();
  {
    const std::lock_guard lock(mutex_);
    fusion_.apply(options_.robot_id, changes);
    ++version_;
    ++frames_;
    rays_ += s.rays;
    insert_ms_.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  publisher_->publish(std::move(changes));
}

void BaselineAgent::on_peer_chunk(std::uint32_t robot, std::span<const occupancy::KeyedLogOdds> voxels,
                                  bool complete) {
  bool known = false;
  for (const PeerOptions& p : options_.peers) known = known || p.id == robot;
  {
    const std::lock_guard lock(mutex_);
    if (!known) {
      ++unknown_peer_chunks_;  // not in this mission's peer list
      return;
    }
    const auto t0 = Clock::now();
    fusion_.apply(robot, voxels);
    ++version_;
    apply_ms_.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    if (complete) ++applied_[robot];
  }
  if (on_peer_voxels_) on_peer_voxels_(robot, voxels);
  if (complete && on_applied_) on_applied_(robot);
}

std::map<std::uint32_t, std::uint64_t> BaselineAgent::applied() const {
  const std::lock_guard lock(mutex_);
  return applied_;
}

nlohmann::json BaselineAgent::stats_json() const {
  const BaselinePublisherStats ps = publisher_->stats();
  const BaselineSubscriberStats ss = subscriber_->stats();
  const std::lock_guard lock(mutex_);
  nlohmann::json per_peer = nlohmann::json::object();
  for (const auto& [id, n] : ss.assembler.sets_completed_by_robot) {
    const auto a = applied_.find(id);
    const auto b = ss.assembler.bytes_by_robot.find(id);
    per_peer[std::to_string(id)] = {
        {"change_sets_received", n},
        {"change_sets_applied", a == applied_.end() ? 0 : a->second},
        {"bytes_received", b == ss.assembler.bytes_by_robot.end() ? 0 : b->second}};
  }
  nlohmann::json voxels = nlohmann::json::object();
  for (const auto& [id, n] : fusion_.voxels_per_source()) voxels[std::to_string(id)] = n;
  const std::array<std::size_t, 3> own_counts = own_.counts();
  return {
      {"method", std::string(baselines::to_string(options_.baseline.method))},
      {"resolution", options_.baseline.resolution},
      {"frame", "mission"},
      {"frames", frames_},
      {"rays", rays_},
      {"change_sets_made", ps.change_sets_made},
      {"change_sets_published", ps.change_sets_published},
      {"chunks_published", ps.chunks_published},
      {"bytes_published", ps.bytes_published},
      {"wire_bytes", ps.wire_bytes},
      {"bytes_acknowledged", ps.bytes_acknowledged},
      {"bytes_queued", ps.bytes_queued},
      {"max_bytes_queued", ps.max_bytes_queued},
      {"voxels_published", ps.voxels_published},
      {"write_retries", ps.write_retries},
      {"write_failures", ps.write_failures},
      {"queue_limit_s", options_.baseline.queue_limit_s},
      {"packets_offered", ps.packets_offered},
      {"packets_dropped", ps.packets_dropped},
      {"bytes_offered", ps.bytes_offered},
      {"bytes_dropped", ps.bytes_dropped},
      {"voxels_dropped", ps.voxels_dropped},
      {"encode_ms", summary(ps.encode_ms)},
      {"insert_ms", summary(insert_ms_)},
      {"peer_apply_ms", summary(apply_ms_)},
      {"peer_chunks_received", ss.assembler.chunks_received},
      {"peer_chunks_rejected", ss.assembler.chunks_rejected},
      {"peer_chunks_rejected_by_reason", ss.rejected_by_reason},
      {"peer_change_sets_dropped", ss.assembler.sets_dropped},
      {"peer_bytes_received", ss.assembler.bytes},
      {"unknown_peer_chunks", unknown_peer_chunks_},
      {"peers", per_peer},
      {"own_map", {{"unknown", own_counts[0]}, {"free", own_counts[1]}, {"occupied", own_counts[2]}}},
      {"voxels_per_source", voxels},
      {"fused_occupied", fused_occupied_},  // as of the last write_outputs (sorting the map is not free)
      {"files", {"baseline_occupied.ply", "baseline_occupied_keys.csv"}},
  };
}

void BaselineAgent::write_outputs(const std::filesystem::path& dir) const {
  const std::lock_guard lock(mutex_);
  if (written_version_ == version_) return;  // nothing applied since the last write
  written_version_ = version_;
  fused_occupied_ = baselines::write_occupied_outputs(fusion_, options_.baseline.resolution, dir);
}

}  // namespace speleo::robot_agent
