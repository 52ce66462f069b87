/// @file change_set_fusion.cpp
/// @brief ChangeSetFusion: per-source latest voxel values, fused by a clamped sum.

#include "speleo/baselines/change_set_fusion.hpp"

#include <algorithm>
#include <cstdlib>

namespace speleo::baselines {
namespace {

constexpr std::int32_t kPackable = (1 << 20) - 1;  // pack_key's bias

[[nodiscard]] bool packable(const occupancy::VoxelKey& k) {
  return std::abs(k.x()) <= kPackable && std::abs(k.y()) <= kPackable && std::abs(k.z()) <= kPackable;
}

}  // namespace

FusionModel default_fusion_model() {
  const occupancy::OccupancyGridOptions o;
  FusionModel f;
  f.clamp_min = occupancy::logodds(o.clamp_min);
  f.clamp_max = occupancy::logodds(o.clamp_max);
  f.occupied = occupancy::logodds(o.occupied_threshold);
  return f;
}

std::size_t ChangeSetFusion::apply(std::uint32_t source, std::span<const occupancy::KeyedLogOdds> voxels) {
  Values& values = sources_[source];
  std::size_t applied = 0;
  for (const occupancy::KeyedLogOdds& v : voxels) {
    if (!packable(v.key)) {
      ++refused_;
      continue;
    }
    values[pack_key(v.key.x(), v.key.y(), v.key.z())] = v.log_odds;
    ++applied;
  }
  return applied;
}

float ChangeSetFusion::fused(const occupancy::VoxelKey& key) const {
  if (!packable(key)) return 0.0f;
  const std::uint64_t k = pack_key(key.x(), key.y(), key.z());
  float sum = 0.0f;
  bool any = false;
  for (const auto& [id, values] : sources_) {
    if (const auto it = values.find(k); it != values.end()) {
      sum += it->second;
      any = true;
    }
  }
  return any ? std::clamp(sum, model_.clamp_min, model_.clamp_max) : 0.0f;
}

std::vector<occupancy::KeyedLogOdds> ChangeSetFusion::fused_voxels() const {
  std::unordered_map<std::uint64_t, float> sum;
  for (const auto& [id, values] : sources_) {
    for (const auto& [k, v] : values) sum[k] += v;
  }
  std::vector<std::uint64_t> keys;
  keys.reserve(sum.size());
  for (const auto& [k, v] : sum) keys.push_back(k);
  std::sort(keys.begin(), keys.end());  // packed (z, y, x) order is key_less order
  std::vector<occupancy::KeyedLogOdds> out;
  out.reserve(keys.size());
  for (std::uint64_t k : keys)
    out.push_back({unpack_key(k), std::clamp(sum[k], model_.clamp_min, model_.clamp_max)});
  return out;
}

VoxelSet ChangeSetFusion::occupied() const {
  VoxelSet s;
  for (const occupancy::KeyedLogOdds& v : fused_voxels()) {
    if (v.log_odds >= model_.occupied) s.keys.push_back(pack_key(v.key.x(), v.key.y(), v.key.z()));
  }
  s.normalise();
  return s;
}

VoxelSet ChangeSetFusion::occupied_of(std::uint32_t source) const {
  VoxelSet s;
  const auto it = sources_.find(source);
  if (it == sources_.end()) return s;
  for (const auto& [k, v] : it->second) {
    if (std::clamp(v, model_.clamp_min, model_.clamp_max) >= model_.occupied) s.keys.push_back(k);
  }
  s.normalise();
  return s;
}

std::map<std::uint32_t, std::size_t> ChangeSetFusion::voxels_per_source() const {
  std::map<std::uint32_t, std::size_t> out;
  for (const auto& [id, values] : sources_) out[id] = values.size();
  return out;
}

}  // namespace speleo::baselines
