/// @file occupied_outputs.cpp
/// @brief write_occupied_outputs: the fused baseline map's occupied voxels as PLY centres and CSV keys.

#include "speleo/baselines/occupied_outputs.hpp"

#include <sstream>
#include <string>

#include "speleo/io/atomic_file.hpp"
#include "speleo/io/ply_writer.hpp"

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

}  // namespace speleo::baselines
