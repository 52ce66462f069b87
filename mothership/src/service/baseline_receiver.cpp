/// @file baseline_receiver.cpp
/// @brief BaselineReceiver: robots' change-set chunks -> validated, fused global baseline map -> exports
/// and relay products (see baseline_receiver.hpp).

#include "speleo/mothership/baseline_receiver.hpp"

#include <octomap/OcTree.h>

#include <iostream>
#include <sstream>

#include "speleo/baselines/occupied_outputs.hpp"
#include "speleo/io/atomic_file.hpp"

namespace speleo::mothership {

BaselineReceiver::BaselineReceiver(qos::Participant& participant, baselines::MapMethod method,
                                   double resolution, ProductSink sink)
    : method_(method), resolution_(resolution), sink_(std::move(sink)), assembler_(resolution) {
  reader_ = std::make_unique<qos::ChangeSetReader>(
      participant, method_, [this](const auto& chunk) { on_chunk(chunk); }, "baseline receiver");
}

BaselineReceiver::~BaselineReceiver() {
  reader_.reset();
}

template <typename Msg>
void BaselineReceiver::on_chunk(const Msg& chunk) {
  constexpr bool kOctomap = std::is_same_v<Msg, speleo::OctomapChangeSet>;
  bool emit = false;
  std::vector<std::uint8_t> payload;
  std::uint64_t sequence = chunk.sequence_number();
  {
    const std::lock_guard lock(mutex_);
    const idl::ChunkOutcome o = assembler_.accept(chunk);
    ++chunks_by_robot_[chunk.robot_id()];
    if (!o.accepted) {
      ++rejected_by_reason_[o.error];
      om_bytes_.erase(chunk.robot_id());
      std::cerr << "speleo-mothership: change set chunk " << chunk.sequence_number() << " of robot "
                << chunk.robot_id() << " refused: " << o.error << std::endl;
      return;
    }
    fusion_.apply(chunk.robot_id(), o.voxels);
    ++version_;
    if constexpr (kOctomap) {
      std::vector<std::uint8_t>& b = om_bytes_[chunk.robot_id()];
      if (chunk.chunk_index() == 0) b.clear();
      b.insert(b.end(), chunk.data().begin(), chunk.data().end());
      if (o.set_complete) {
        payload = std::move(b);
        om_bytes_.erase(chunk.robot_id());
        sequence -= chunk.chunk_index();
        emit = true;
      }
    } else {
      payload = idl::og_chunk_bytes(chunk);
      emit = true;
    }
  }
  if (emit && sink_) sink_(kOctomap, chunk.robot_id(), sequence, std::move(payload));
}

namespace {

/// octomap::OcTree binary stream of @p voxels (values set at the voxel centres, inner nodes updated).
[[nodiscard]] std::string encode_bt(const std::vector<occupancy::KeyedLogOdds>& voxels, double resolution) {
  octomap::OcTree tree(resolution);
  for (const occupancy::KeyedLogOdds& v : voxels) {
    const Eigen::Vector3d c = (v.key.cast<double>() + Eigen::Vector3d::Constant(0.5)) * resolution;
    tree.setNodeValue(
        octomap::point3d(static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z())),
        v.log_odds, true);
  }
  tree.updateInnerOccupancy();
  std::ostringstream out;
  tree.writeBinary(out);
  return out.str();
}

}  // namespace

void BaselineReceiver::export_to(const std::filesystem::path& dir) const {
  const std::lock_guard lock(mutex_);
  if (exported_version_ == version_) return;  // nothing new since the last export
  exported_version_ = version_;
  ++exports_;
  io::write_file_atomic(dir / "map.bt", encode_bt(fusion_.fused_voxels(), resolution_));
  fused_occupied_ = baselines::write_occupied_outputs(fusion_, resolution_, dir);
}

nlohmann::json BaselineReceiver::summary_json() const {
  const std::lock_guard lock(mutex_);
  const idl::AssemblerStats& s = assembler_.stats();
  const std::map<std::uint32_t, std::size_t> voxels = fusion_.voxels_per_source();
  nlohmann::json robots = nlohmann::json::array();
  for (const auto& [id, chunks] : chunks_by_robot_) {
    const auto sets = s.sets_completed_by_robot.find(id);
    const auto bytes = s.bytes_by_robot.find(id);
    const auto v = voxels.find(id);
    robots.push_back({{"robot_id", id},
                      {"chunks_received", chunks},
                      {"change_sets_received", sets == s.sets_completed_by_robot.end() ? 0 : sets->second},
                      {"bytes_received", bytes == s.bytes_by_robot.end() ? 0 : bytes->second},
                      {"voxels", v == voxels.end() ? 0 : v->second}});
  }
  return {{"method", std::string(baselines::to_string(method_))},
          {"resolution", resolution_},
          {"frame", "mission"},
          {"robots", robots},
          {"chunks_received", s.chunks_received},
          {"chunks_rejected", s.chunks_rejected},
          {"rejected_by_reason", rejected_by_reason_},
          {"change_sets_received", s.sets_completed},
          {"change_sets_dropped", s.sets_dropped},
          {"bytes_received", s.bytes},
          {"fused_occupied", fused_occupied_},  // as of the last export_to
          {"exports", exports_},
          {"files", {"map.bt", "baseline_occupied.ply", "baseline_occupied_keys.csv"}}};
}

}  // namespace speleo::mothership
