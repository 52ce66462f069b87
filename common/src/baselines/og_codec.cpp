#include "speleo/baselines/og_codec.hpp"

#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "speleo/wire/little_endian.hpp"

namespace speleo::baselines {
namespace {

using wire::get_f32;
using wire::get_u32;
using wire::put_f32;
using wire::put_u32;

OgDecodeResult fail(const std::string& why) {
  return OgDecodeResult{std::nullopt, "OG change set: " + why};
}

std::uint64_t voxel_count(const occupancy::GridDims& dims) {
  return static_cast<std::uint64_t>(dims[0]) * dims[1] * dims[2];
}

}  // namespace

std::vector<std::uint8_t> encode_og_change_set(const occupancy::ChangeSet& changes) {
  const std::uint64_t count = voxel_count(changes.dims);
  std::vector<std::uint8_t> out;
  out.reserve(og_bytes(changes.cells.size()));
  for (std::uint32_t d : changes.dims) put_u32(out, d);
  for (int i = 0; i < 3; ++i) {
    const double origin = changes.lattice_anchor[i] + changes.offset[i] * changes.resolution;
    const auto f = static_cast<float>(origin);
    if (!std::isfinite(f))
      throw std::invalid_argument("encode_og_change_set: origin is not finite in float32");
    put_f32(out, f);
  }
  std::int64_t previous = -1;
  for (const occupancy::CellChange& c : changes.cells) {
    if (static_cast<std::int64_t>(c.index) <= previous)
      throw std::invalid_argument("encode_og_change_set: indices must be strictly ascending");
    if (c.index >= count) throw std::invalid_argument("encode_og_change_set: index out of the window");
    previous = c.index;
    put_u32(out, c.index);
    put_f32(out, c.log_odds);
  }
  return out;
}

OgDecodeResult decode_og_change_set(std::span<const std::uint8_t> bytes, const OgWireConfig& config) {
  if (!(std::isfinite(config.resolution) && config.resolution > 0.0) || !config.lattice_anchor.allFinite())
    return fail("bad receiver configuration (resolution or anchor)");
  if (bytes.size() < kOgHeaderBytes)
    return fail("truncated: " + std::to_string(bytes.size()) + " bytes, the metadata alone is 24");
  if ((bytes.size() - kOgHeaderBytes) % kOgCellBytes != 0)
    return fail("length " + std::to_string(bytes.size()) + " is not 8 N + 24");
  occupancy::ChangeSet out;
  out.resolution = config.resolution;
  out.lattice_anchor = config.lattice_anchor;
  for (int i = 0; i < 3; ++i) {
    out.dims[static_cast<std::size_t>(i)] = get_u32(bytes, 4 * static_cast<std::size_t>(i));
    if (out.dims[static_cast<std::size_t>(i)] == 0) return fail("zero grid dimension");
  }
  const std::uint64_t count = voxel_count(out.dims);
  if (count > std::numeric_limits<std::uint32_t>::max())
    return fail("grid of " + std::to_string(count) + " voxels does not fit a uint32 index");
  for (int i = 0; i < 3; ++i) {
    const float origin = get_f32(bytes, 12 + 4 * static_cast<std::size_t>(i));
    if (!std::isfinite(origin)) return fail("origin is not finite");
    const double k = (static_cast<double>(origin) - config.lattice_anchor[i]) / config.resolution;
    const double rounded = std::round(k);
    if (!(std::fabs(k - rounded) <= 0.25)) return fail("origin is not on the mission's voxel lattice");
    if (std::fabs(rounded) > occupancy::kMaxLatticeKey)
      return fail("origin is beyond the lattice's key range");
    out.offset[i] = static_cast<std::int32_t>(rounded);
  }
  const std::size_t n = (bytes.size() - kOgHeaderBytes) / kOgCellBytes;
  out.cells.reserve(n);
  std::int64_t previous = -1;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t at = kOgHeaderBytes + kOgCellBytes * i;
    const std::uint32_t index = get_u32(bytes, at);
    const float value = get_f32(bytes, at + 4);
    if (index >= count)
      return fail("cell " + std::to_string(i) + ": index " + std::to_string(index) + " out of range");
    if (static_cast<std::int64_t>(index) <= previous)
      return fail("cell " + std::to_string(i) + ": indices not strictly ascending");
    if (!std::isfinite(value)) return fail("cell " + std::to_string(i) + ": log-odds not finite");
    previous = index;
    out.cells.push_back({index, value});
  }
  return OgDecodeResult{std::move(out), {}};
}

std::vector<occupancy::KeyedLogOdds> keyed_voxels(const occupancy::ChangeSet& changes) {
  std::vector<occupancy::KeyedLogOdds> out;
  out.reserve(changes.cells.size());
  const occupancy::GridDims& dims = changes.dims;
  for (const occupancy::CellChange& c : changes.cells) {
    const std::uint32_t x = c.index % dims[0], y = (c.index / dims[0]) % dims[1],
                        z = c.index / dims[0] / dims[1];
    out.push_back(
        {changes.offset + occupancy::VoxelKey(static_cast<std::int32_t>(x), static_cast<std::int32_t>(y),
                                              static_cast<std::int32_t>(z)),
         c.log_odds});
  }
  return out;
}

}  // namespace speleo::baselines
