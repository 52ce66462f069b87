/// @file occupied_outputs.cpp
/// @brief write_occupied_outputs: the fused baseline map's occupied voxels as PLY centres and CSV keys.

#include "speleo/baselines/occupied_outputs.hpp"

#include <charconv>
#include <cstdlib>
#include <sstream>
#include <string>

#include "speleo/io/atomic_file.hpp"
#include "speleo/io/ply_writer.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::baselines {
namespace {

void append_keys(std::ostringstream& out, const std::string& map, const VoxelSet& set) {
  for (const std::uint64_t k : set.keys) {
    const occupancy::VoxelKey v = unpack_key(k);
    out << map << ',' << v.x() << ',' << v.y() << ',' << v.z() << '\n';
  }
}

}  // namespace

std::size_t write_occupied_outputs(const ChangeSetFusion& fusion, double resolution,
                                   const std::filesystem::path& dir) {
  const VoxelSet fused = fusion.occupied();
  sensors::PointCloud centres;
  centres.reserve(fused.size());
  for (const std::uint64_t k : fused.keys) {
    const occupancy::VoxelKey v = unpack_key(k);
    centres.push_back(((v.cast<double>() + Eigen::Vector3d::Constant(0.5)) * resolution).cast<float>());
  }
  io::write_ply(dir / "baseline_occupied.ply", centres);
  std::ostringstream out;
  out << "map,x,y,z\n";
  append_keys(out, "fused", fused);
  for (const auto& source : fusion.voxels_per_source())
    append_keys(out, std::to_string(source.first), fusion.occupied_of(source.first));
  io::write_file_atomic(dir / "baseline_occupied_keys.csv", out.str());
  return fused.size();
}

OccupiedKeys read_occupied_keys(const std::filesystem::path& file) {
  OccupiedKeys out;
  std::istringstream in(io::read_file(file));
  std::string line;
  if (!std::getline(in, line) || line != "map,x,y,z") throw io::ReadError(file, "header: expected map,x,y,z");
  std::size_t row = 1;
  while (std::getline(in, line)) {
    ++row;
    const std::size_t c = line.find(',');
    std::int32_t xyz[3] = {};
    std::string_view rest = std::string_view(line).substr(c == std::string::npos ? line.size() : c + 1);
    bool ok = c != std::string::npos;
    for (int i = 0; i < 3 && ok; ++i) {
      const auto [end, ec] = std::from_chars(rest.data(), rest.data() + rest.size(), xyz[i]);
      ok = ec == std::errc() && std::abs(xyz[i]) <= kMaxPackedKey &&
           (i == 2 ? end == rest.data() + rest.size() : end != rest.data() + rest.size() && *end == ',');
      if (ok && i < 2) rest.remove_prefix(static_cast<std::size_t>(end - rest.data()) + 1);
    }
    if (!ok) throw io::ReadError(file, "row " + std::to_string(row) + ": expected map,x,y,z");
    const std::uint64_t key = pack_key(xyz[0], xyz[1], xyz[2]);
    const std::string map = line.substr(0, c);
    if (map == "fused") {
      out.fused.keys.push_back(key);
      continue;
    }
    std::uint32_t id = 0;
    const auto [end, ec] = std::from_chars(map.data(), map.data() + map.size(), id);
    if (ec != std::errc() || end != map.data() + map.size())
      throw io::ReadError(file, "row " + std::to_string(row) + ": map must be fused or a robot id");
    out.by_source[id].keys.push_back(key);
  }
  out.fused.normalise();
  for (auto& [id, keys] : out.by_source) keys.normalise();
  return out;
}

}  // namespace speleo::baselines
