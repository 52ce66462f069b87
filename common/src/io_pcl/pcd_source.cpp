#include <pcl/PCLPointCloud2.h>

#include <fstream>
#include <system_error>

#include "cloud_sources.hpp"
#include "pcd_body.hpp"
#include "pcd_header.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::io::detail {

// Every PCD body is decoded by Speleo, not by pcl::PCDReader: PCL 1.13's reader had a use-after-free in
// readHeader and a SEGV in read on fuzzed files (docs/fuzzing.md). Only PCL's blob type is kept, as the
// common form from_pcl_blob() takes x y z from.
LoadedCloud load_pcd(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ReadError(path, "cannot open for reading");
  const PcdHeader header = parse_pcd_header(path, in);
  std::error_code ec;
  const auto file_size = std::filesystem::file_size(path, ec);
  if (ec) throw ReadError(path, "cannot stat: " + ec.message());
  pcl::PCLPointCloud2 blob;
  switch (header.data) {
    case PcdData::kAscii:
      blob = read_pcd_ascii(path, header, in, file_size);
      break;
    case PcdData::kBinary:
      blob = read_pcd_binary(path, header, in, file_size);
      break;
    case PcdData::kBinaryCompressed:
      blob = read_pcd_compressed(path, header, in, file_size);
      break;
  }
  LoadedCloud out;
  out.cloud = from_pcl_blob(blob, path);
  out.sensor_origin = header.viewpoint;
  return out;
}

}  // namespace speleo::io::detail
