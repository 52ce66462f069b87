/// @file change_set_message.cpp
/// @brief Baseline change sets <-> chunked IDL messages, and the receivers' checked reassembly.

#include "speleo/idl/change_set_message.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "speleo/baselines/octomap_baseline.hpp"
#include "speleo/baselines/og_codec.hpp"
#include "speleo/wire/little_endian.hpp"

namespace speleo::idl {
namespace {

[[nodiscard]] std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

[[nodiscard]] bool same_resolution(double a, double b) {
  return std::isfinite(a) && std::fabs(a - b) <= 1e-6 * b;
}

}  // namespace

std::vector<std::uint8_t> og_chunk_bytes(const speleo::OgChangeSet& c) {
  std::vector<std::uint8_t> out;
  out.reserve(baselines::og_bytes(c.cells().size()));
  for (int i = 0; i < 3; ++i) wire::put_u32(out, c.size()[static_cast<std::size_t>(i)]);
  for (int i = 0; i < 3; ++i) wire::put_f32(out, c.origin()[static_cast<std::size_t>(i)]);
  for (const speleo::OgCell& cell : c.cells()) {
    wire::put_u32(out, cell.index());
    wire::put_f32(out, cell.log_odds());
  }
  return out;
}

std::vector<speleo::OgChangeSet> og_change_set_messages(std::uint32_t robot_id, std::uint64_t first_sequence,
                                                        std::span<const occupancy::KeyedLogOdds> changes,
                                                        double resolution) {
  std::vector<speleo::OgChangeSet> out;
  if (changes.empty()) return out;
  occupancy::VoxelKey lo = changes.front().key, hi = lo;
  for (const auto& c : changes) {
    lo = lo.cwiseMin(c.key);
    hi = hi.cwiseMax(c.key);
  }
  std::array<std::uint32_t, 3> dims{};
  double cells = 1.0;
  for (int i = 0; i < 3; ++i) {
    dims[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(hi[i] - lo[i] + 1);
    cells *= dims[static_cast<std::size_t>(i)];
  }
  if (cells > static_cast<double>(std::numeric_limits<std::uint32_t>::max()))
    throw std::invalid_argument("og change set: window of more than 2^32 voxels");
  const std::size_t per = speleo::MAX_OG_CELLS;
  const std::size_t count = (changes.size() + per - 1) / per;
  const std::uint64_t stamp = now_ns();
  for (std::size_t chunk = 0; chunk < count; ++chunk) {
    speleo::OgChangeSet m;
    m.robot_id(robot_id);
    m.sequence_number(first_sequence + chunk);
    m.stamp_ns(stamp);
    m.origin({static_cast<float>(lo.x() * resolution), static_cast<float>(lo.y() * resolution),
              static_cast<float>(lo.z() * resolution)});
    m.resolution(static_cast<float>(resolution));
    m.size(dims);
    m.chunk_index(static_cast<std::uint32_t>(chunk));
    m.chunk_count(static_cast<std::uint32_t>(count));
    const std::size_t end = std::min(changes.size(), (chunk + 1) * per);
    std::vector<speleo::OgCell> cs;
    cs.reserve(end - chunk * per);
    for (std::size_t i = chunk * per; i < end; ++i) {
      const occupancy::VoxelKey l = changes[i].key - lo;
      speleo::OgCell cell;
      cell.index(static_cast<std::uint32_t>(l.x()) +
                 dims[0] * (static_cast<std::uint32_t>(l.y()) + dims[1] * static_cast<std::uint32_t>(l.z())));
      cell.log_odds(changes[i].log_odds);
      cs.push_back(cell);
    }
    m.cells(std::move(cs));
    out.push_back(std::move(m));
  }
  return out;
}

std::vector<speleo::OctomapChangeSet> octomap_change_set_messages(
    std::uint32_t robot_id, std::uint64_t first_sequence, std::span<const occupancy::KeyedLogOdds> changes,
    double resolution, std::size_t* stream_bytes) {
  std::vector<speleo::OctomapChangeSet> out;
  if (stream_bytes != nullptr) *stream_bytes = 0;
  if (changes.empty()) return out;
  baselines::OctoMapOptions o;
  o.resolution = resolution;
  baselines::OctoMapModel model(o);
  (void)model.set_voxels(changes);  // keys beyond OctoMap's range are refused by the tree (counted there)
  const std::vector<std::uint8_t> bytes = model.serialise();
  if (stream_bytes != nullptr) *stream_bytes = bytes.size();
  const std::size_t per = speleo::MAX_OCTOMAP_CHUNK_BYTES;
  const std::size_t count = (bytes.size() + per - 1) / per;
  const std::uint64_t stamp = now_ns();
  for (std::size_t chunk = 0; chunk < count; ++chunk) {
    speleo::OctomapChangeSet m;
    m.robot_id(robot_id);
    m.sequence_number(first_sequence + chunk);
    m.stamp_ns(stamp);
    m.resolution(static_cast<float>(resolution));
    m.chunk_index(static_cast<std::uint32_t>(chunk));
    m.chunk_count(static_cast<std::uint32_t>(count));
    const std::size_t begin = chunk * per, end = std::min(bytes.size(), begin + per);
    m.data(std::vector<std::uint8_t>(bytes.begin() + static_cast<std::ptrdiff_t>(begin),
                                     bytes.begin() + static_cast<std::ptrdiff_t>(end)));
    out.push_back(std::move(m));
  }
  return out;
}

std::size_t payload_bytes(const speleo::OgChangeSet& chunk) {
  return baselines::og_bytes(chunk.cells().size());
}

std::size_t payload_bytes(const speleo::OctomapChangeSet& chunk) {
  return chunk.data().size();
}

ChangeSetAssembler::ChangeSetAssembler(double resolution) : resolution_(resolution) {
  if (!(resolution > 0.0) || !std::isfinite(resolution))
    throw std::invalid_argument("change set assembler: resolution must be > 0");
}

std::string ChangeSetAssembler::advance(Partial& p, std::uint64_t sequence, std::uint32_t index,
                                        std::uint32_t count) {
  if (count == 0 || index >= count) return "chunk_index / chunk_count out of range";
  if (index == 0) {
    if (p.open) ++stats_.sets_dropped;  // the previous set never completed
    p = Partial{};
    p.open = true;
    p.count = count;
  } else if (!p.open || index != p.next_index || count != p.count || sequence != p.next_sequence) {
    return "chunk out of order (a chunk of its change set is missing)";
  }
  p.next_index = index + 1;
  p.next_sequence = sequence + 1;
  return "";
}

ChunkOutcome ChangeSetAssembler::refuse(Partial& p, std::string error) {
  ++stats_.chunks_rejected;
  if (p.open) ++stats_.sets_dropped;
  p = Partial{};
  ChunkOutcome o;
  o.error = std::move(error);
  return o;
}

ChunkOutcome ChangeSetAssembler::accept(const speleo::OgChangeSet& chunk) {
  ++stats_.chunks_received;
  Partial& p = og_[chunk.robot_id()];
  if (!same_resolution(chunk.resolution(), resolution_))
    return refuse(p, "resolution differs from the mission's");
  if (std::string e = advance(p, chunk.sequence_number(), chunk.chunk_index(), chunk.chunk_count());
      !e.empty())
    return refuse(p, e);
  baselines::OgWireConfig config;
  config.resolution = resolution_;
  const baselines::OgDecodeResult d = baselines::decode_og_change_set(og_chunk_bytes(chunk), config);
  if (!d) return refuse(p, d.error);
  ChunkOutcome o;
  o.accepted = true;
  o.voxels = baselines::keyed_voxels(*d.value);
  const std::size_t bytes = payload_bytes(chunk);
  stats_.bytes += bytes;
  stats_.bytes_by_robot[chunk.robot_id()] += bytes;
  if (p.next_index == p.count) {
    o.set_complete = true;
    ++stats_.sets_completed;
    ++stats_.sets_completed_by_robot[chunk.robot_id()];
    p = Partial{};
  }
  return o;
}

ChunkOutcome ChangeSetAssembler::accept(const speleo::OctomapChangeSet& chunk) {
  ++stats_.chunks_received;
  Partial& p = om_[chunk.robot_id()];
  if (!same_resolution(chunk.resolution(), resolution_))
    return refuse(p, "resolution differs from the mission's");
  if (std::string e = advance(p, chunk.sequence_number(), chunk.chunk_index(), chunk.chunk_count());
      !e.empty())
    return refuse(p, e);
  p.bytes.insert(p.bytes.end(), chunk.data().begin(), chunk.data().end());
  const std::size_t bytes = payload_bytes(chunk);
  stats_.bytes += bytes;
  stats_.bytes_by_robot[chunk.robot_id()] += bytes;
  ChunkOutcome o;
  o.accepted = true;
  if (p.next_index < p.count) return o;
  const baselines::OctoMapDecodeResult d = baselines::decode_octomap(p.bytes);
  if (!d) return refuse(p, "bad .ot stream: " + d.error);
  if (!same_resolution(d.value->resolution(), resolution_)) return refuse(p, ".ot resolution differs");
  o.voxels = d.value->voxel_values();
  o.set_complete = true;
  ++stats_.sets_completed;
  ++stats_.sets_completed_by_robot[chunk.robot_id()];
  p = Partial{};
  return o;
}

}  // namespace speleo::idl
