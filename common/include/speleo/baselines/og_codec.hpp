#pragma once
/// @file og_codec.hpp
/// @brief The occupancy-grid (OG) baseline's change-set wire form, as the paper counts it (§3.1): 8 N + 24
/// bytes for N changed voxels.
///
/// Byte layout (all little-endian, no padding, no magic; N comes from the length):
///
/// | offset     | size | field                                                                        |
/// |------------|------|------------------------------------------------------------------------------|
/// | 0          | 12   | grid dimensions, 3 uint32: dims x, y, z (voxels)                             |
/// | 12         | 12   | grid origin, 3 float32: lower corner of cell (0, 0, 0), metres               |
/// | 24 + 8 i   | 4    | cell i: linear index in the window, uint32 (x fastest), strictly ascending   |
/// | 28 + 8 i   | 4    | cell i: log-odds, float32 (the cell's current value, not a delta)            |
///
/// What the 24 bytes do NOT carry: the voxel edge (resolution) and the lattice anchor of the sender's grid
/// (ChangeSet::resolution, ChangeSet::lattice_anchor), nor the sensor model (hit/miss/clamp log-odds). The
/// paper treats these as fixed for a mission; in Speleo they are part of the mission configuration that
/// every robot and the mothership load before flight (OgWireConfig). The receiver recovers the window's
/// lattice offset from the float origin: offset = round((origin - anchor) / resolution), which is exact as
/// long as |origin - anchor| < resolution * 2^22 (about 100 km at 0.025 m); the decoder refuses an origin
/// more than a quarter voxel off the lattice.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "speleo/occupancy/occupancy_grid.hpp"
#include "speleo/occupancy/sparse_occupancy_map.hpp"

namespace speleo::baselines {

/// Bytes of the OG change-set metadata: 3 uint32 dims + 3 float32 origin.
inline constexpr std::size_t kOgHeaderBytes = 24;
/// Bytes per changed voxel: uint32 index + float32 log-odds.
inline constexpr std::size_t kOgCellBytes = 8;

/// @brief Size of the OG change set of @p n voxels: 8 n + 24 bytes.
[[nodiscard]] constexpr std::size_t og_bytes(std::size_t n) {
  return kOgCellBytes * n + kOgHeaderBytes;
}

/// Cells of one OG packet as the paper sends them: og_bytes(181) = 1,472 bytes, one UDP datagram.
inline constexpr std::size_t kOgPacketCells = 181;

/// @brief What sender and receiver agree on before the mission (not on the wire).
struct OgWireConfig {
  double resolution = 0.1;                                   ///< voxel edge, metres
  Eigen::Vector3d lattice_anchor = Eigen::Vector3d::Zero();  ///< see occupancy::OccupancyGridOptions
};

/// @brief Outcome of decoding untrusted bytes: a change set, or a one-line reason it was refused.
struct OgDecodeResult {
  std::optional<occupancy::ChangeSet> value;  ///< set on success
  std::string error;                          ///< empty on success

  [[nodiscard]] bool ok() const { return value.has_value(); }
  [[nodiscard]] explicit operator bool() const { return ok(); }
};

/// @brief Encodes @p changes in the layout above: exactly og_bytes(changes.cells.size()) bytes.
/// @throws std::invalid_argument when the indices are not strictly ascending or not below the window's
/// voxel count, or the origin is not finite in float32.
[[nodiscard]] std::vector<std::uint8_t> encode_og_change_set(const occupancy::ChangeSet& changes);

/// @brief Decodes the layout above with the mission's @p config. Never reads out of bounds and never throws
/// on bad bytes: refuses a length that is not 8 N + 24, a zero dimension or one whose product exceeds 2^32,
/// a non-finite origin or one off the lattice, indices out of range or not strictly ascending, and
/// non-finite log-odds. The result carries config's resolution and anchor.
[[nodiscard]] OgDecodeResult decode_og_change_set(std::span<const std::uint8_t> bytes,
                                                  const OgWireConfig& config);

/// @brief The cells of @p changes as lattice keys (offset + the index's x, y, z; x fastest) with their
/// values, in index order.
[[nodiscard]] std::vector<occupancy::KeyedLogOdds> keyed_voxels(const occupancy::ChangeSet& changes);

}  // namespace speleo::baselines
