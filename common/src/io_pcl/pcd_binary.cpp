#include <pcl/PCLPointCloud2.h>

#include <string>

#include "pcd_body.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::io::detail {
namespace {

/// PCL's datatype code for a field of PCD type @p type ('F', 'I', 'U') and @p size bytes.
std::uint8_t pcl_datatype(char type, unsigned size) {
  using F = pcl::PCLPointField;
  if (type == 'F') return size == 4 ? F::FLOAT32 : F::FLOAT64;
  const bool s = type == 'I';
  switch (size) {
    case 1:
      return s ? F::INT8 : F::UINT8;
    case 2:
      return s ? F::INT16 : F::UINT16;
    case 4:
      return s ? F::INT32 : F::UINT32;
    default:
      return s ? F::INT64 : F::UINT64;
  }
}

}  // namespace

pcl::PCLPointCloud2 pcd_blob_layout(const PcdHeader& h) {
  pcl::PCLPointCloud2 blob;
  std::uint32_t offset = 0;
  for (std::size_t i = 0; i < h.fields.size(); ++i) {
    pcl::PCLPointField f;
    f.name = h.fields[i];
    f.offset = offset;
    f.datatype = pcl_datatype(h.types[i], h.sizes[i]);
    f.count = h.counts[i];
    blob.fields.push_back(f);
    offset += h.sizes[i] * h.counts[i];
  }
  blob.width = static_cast<std::uint32_t>(h.width);
  blob.height = static_cast<std::uint32_t>(h.height);
  blob.point_step = offset;
  blob.row_step = offset * blob.width;
  return blob;
}

pcl::PCLPointCloud2 read_pcd_binary(const std::filesystem::path& path, const PcdHeader& h, std::istream& in,
                                    std::uint64_t file_size) {
  const std::uint64_t available = file_size >= h.data_offset ? file_size - h.data_offset : 0;
  if (available < h.body_bytes()) {
    throw ReadError(path, "data: truncated: " + std::to_string(available) +
                              " bytes of binary data, POINTS x point size needs " +
                              std::to_string(h.body_bytes()));
  }
  pcl::PCLPointCloud2 blob = pcd_blob_layout(h);
  blob.data.resize(static_cast<std::size_t>(h.body_bytes()));
  in.clear();
  in.seekg(static_cast<std::streamoff>(h.data_offset));
  if (!in ||
      !in.read(reinterpret_cast<char*>(blob.data.data()), static_cast<std::streamsize>(blob.data.size())))
    throw ReadError(path, "data: cannot read the binary body");
  return blob;
}

}  // namespace speleo::io::detail
