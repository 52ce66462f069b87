#pragma once
/// @file grid_file.hpp
/// @brief The file a robot leaves its final local occupancy grid in (grid.bin), and its reader.
///
/// Layout, little endian, no padding:
/// | offset | type | field |
/// |---|---|---|
/// | 0 | char[8] | magic `SPLGRID1` |
/// | 8 | uint32 | version (1) |
/// | 12 | uint32 | robot id |
/// | 16 | float64 | resolution, metres |
/// | 24 | float64[3] | origin: min corner of cell (0, 0, 0) in the robot's map frame, metres |
/// | 48 | uint32[3] | dims: cells along x, y, z |
/// | 60 | float32[3] | occupied / free log-odds thresholds (occupied when l >= [0], free when l < [1]), [2] =
/// 0 | | 72 | uint64 | N, the number of cells that follow | | 80 | N x {uint32 index, float32 log_odds} |
/// every *observed* cell (log-odds != 0), ascending index, where index = x + dims_x * (y + dims_y * z) and
/// the cell's centre is origin + ((x, y, z) + 0.5) * resolution |
///
/// Size: 80 + 8 N bytes (the occupancy-grid change set's 8 N + 24 form plus a header). Unknown cells are
/// not stored.

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include <Eigen/Core>

#include "speleo/occupancy/occupancy_grid.hpp"

namespace speleo::robot_agent {

/// @brief A grid file's contents.
struct GridFile {
  std::uint32_t robot_id = 0;
  double resolution = 0.0;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::array<std::uint32_t, 3> dims = {0, 0, 0};
  float occupied_log_odds = 0.0f;
  float free_log_odds = 0.0f;
  std::vector<occupancy::CellChange> cells;  ///< observed cells, ascending index

  /// Centre of the cell with linear index @p index, metres (robot map frame).
  [[nodiscard]] Eigen::Vector3d centre(std::uint32_t index) const;
  /// Centres of the occupied cells.
  [[nodiscard]] std::vector<Eigen::Vector3d> occupied_centres() const;
};

/// @brief The bytes of @p grid's file (see the file comment).
[[nodiscard]] std::string encode_grid_file(const occupancy::OccupancyGrid& grid, std::uint32_t robot_id);
/// @brief Writes @p grid atomically. @throws std::runtime_error naming the file.
void write_grid_file(const std::filesystem::path& path, const occupancy::OccupancyGrid& grid,
                     std::uint32_t robot_id);
/// @brief Reads a grid file. @throws io::ReadError naming the file and what is wrong (magic, size, index).
[[nodiscard]] GridFile read_grid_file(const std::filesystem::path& path);

}  // namespace speleo::robot_agent
