/// @file grid_file.cpp
/// @brief grid.bin writer and reader (layout in grid_file.hpp).

#include "speleo/robot_agent/grid_file.hpp"

#include <bit>
#include <cstring>

#include "speleo/io/atomic_file.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::robot_agent {
namespace {

constexpr char kMagic[8] = {'S', 'P', 'L', 'G', 'R', 'I', 'D', '1'};
constexpr std::size_t kHeaderBytes = 80;

template <typename T>
void put(std::string& out, const T& v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

template <typename T>
[[nodiscard]] T get(const std::string& in, std::size_t offset) {
  T v;
  std::memcpy(&v, in.data() + offset, sizeof(T));
  return v;
}

}  // namespace

Eigen::Vector3d GridFile::centre(std::uint32_t index) const {
  const std::uint32_t x = index % dims[0];
  const std::uint32_t y = (index / dims[0]) % dims[1];
  const std::uint32_t z = index / (dims[0] * dims[1]);
  return origin + (Eigen::Vector3d(x, y, z) + Eigen::Vector3d::Constant(0.5)) * resolution;
}

std::vector<Eigen::Vector3d> GridFile::occupied_centres() const {
  std::vector<Eigen::Vector3d> out;
  for (const occupancy::CellChange& c : cells) {
    if (c.log_odds >= occupied_log_odds) out.push_back(centre(c.index));
  }
  return out;
}

std::string encode_grid_file(const occupancy::OccupancyGrid& grid, std::uint32_t robot_id) {
  static_assert(std::endian::native == std::endian::little, "grid.bin is little endian");
  std::string out;
  out.append(kMagic, sizeof(kMagic));
  put<std::uint32_t>(out, 1);
  put<std::uint32_t>(out, robot_id);
  put<double>(out, grid.resolution());
  const Eigen::Vector3d origin = grid.origin();
  for (int i = 0; i < 3; ++i) put<double>(out, origin[i]);
  for (int i = 0; i < 3; ++i) put<std::uint32_t>(out, grid.dims()[i]);
  put<float>(out, grid.occupied_log_odds());
  put<float>(out, grid.free_log_odds());
  put<float>(out, 0.0f);
  const std::span<const float> values = grid.values();
  std::uint64_t n = 0;
  for (float v : values) n += v != 0.0f ? 1 : 0;
  put<std::uint64_t>(out, n);
  out.reserve(kHeaderBytes + 8 * n);
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (values[i] == 0.0f) continue;
    put<std::uint32_t>(out, static_cast<std::uint32_t>(i));
    put<float>(out, values[i]);
  }
  return out;
}

void write_grid_file(const std::filesystem::path& path, const occupancy::OccupancyGrid& grid,
                     std::uint32_t robot_id) {
  io::write_file_atomic(path, encode_grid_file(grid, robot_id));
}

GridFile read_grid_file(const std::filesystem::path& path) {
  const std::string in = io::read_file(path);
  if (in.size() < kHeaderBytes || std::memcmp(in.data(), kMagic, sizeof(kMagic)) != 0)
    throw io::ReadError(path, "not a Speleo grid file (magic SPLGRID1)");
  if (get<std::uint32_t>(in, 8) != 1) throw io::ReadError(path, "version: expected 1");
  GridFile g;
  g.robot_id = get<std::uint32_t>(in, 12);
  g.resolution = get<double>(in, 16);
  for (int i = 0; i < 3; ++i) g.origin[i] = get<double>(in, 24 + 8 * i);
  for (int i = 0; i < 3; ++i) g.dims[i] = get<std::uint32_t>(in, 48 + 4 * i);
  g.occupied_log_odds = get<float>(in, 60);
  g.free_log_odds = get<float>(in, 64);
  const std::uint64_t n = get<std::uint64_t>(in, 72);
  if (!(g.resolution > 0.0)) throw io::ReadError(path, "resolution: must be > 0");
  if (in.size() != kHeaderBytes + 8 * n)
    throw io::ReadError(path, "size: " + std::to_string(in.size()) + " bytes, header says " +
                                  std::to_string(kHeaderBytes + 8 * n));
  const std::uint64_t cells = static_cast<std::uint64_t>(g.dims[0]) * g.dims[1] * g.dims[2];
  g.cells.resize(n);
  for (std::uint64_t i = 0; i < n; ++i) {
    g.cells[i].index = get<std::uint32_t>(in, kHeaderBytes + 8 * i);
    g.cells[i].log_odds = get<float>(in, kHeaderBytes + 8 * i + 4);
    if (g.cells[i].index >= cells)
      throw io::ReadError(path, "cell " + std::to_string(i) + ": index out of range");
  }
  return g;
}

}  // namespace speleo::robot_agent
