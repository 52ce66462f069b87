#include <pcl/PCLPointCloud2.h>

#include <cstring>
#include <string>
#include <vector>

#include "pcd_body.hpp"
#include "speleo/io/lzf.hpp"
#include "speleo/io/read_error.hpp"
#include "speleo/wire/little_endian.hpp"

namespace speleo::io::detail {
namespace {

struct CompressedSizes {
  std::uint64_t compressed = 0;
  std::uint64_t uncompressed = 0;
};

/// Reads the two size words at the start of the body and checks them against the header and the file.
CompressedSizes read_sizes(const std::filesystem::path& path, const PcdHeader& h, std::istream& in,
                           std::uint64_t file_size) {
  const std::uint64_t available = file_size >= h.data_offset ? file_size - h.data_offset : 0;
  if (available < 8) throw ReadError(path, "data: truncated: no compressed-size words after the header");
  std::uint8_t words[8];
  in.clear();
  in.seekg(static_cast<std::streamoff>(h.data_offset));
  if (!in.read(reinterpret_cast<char*>(words), 8))
    throw ReadError(path, "data: cannot read the compressed-size words");
  const CompressedSizes s{wire::load_u32(words), wire::load_u32(words + 4)};
  if (s.uncompressed != h.body_bytes()) {
    throw ReadError(path, "data: uncompressed size " + std::to_string(s.uncompressed) +
                              " differs from POINTS x point size " + std::to_string(h.body_bytes()));
  }
  if (available - 8 < s.compressed) {
    throw ReadError(path, "data: truncated: " + std::to_string(available - 8) + " of " +
                              std::to_string(s.compressed) + " compressed bytes present");
  }
  return s;
}

/// Moves field-major bytes (every point's field 0, then every point's field 1, ...) into the blob's
/// point-major layout.
void interleave(const std::vector<std::uint8_t>& planes, const PcdHeader& h, pcl::PCLPointCloud2& blob) {
  blob.data.resize(planes.size());
  const std::size_t n = static_cast<std::size_t>(h.points);
  const std::uint8_t* from = planes.data();
  for (std::size_t f = 0; f < blob.fields.size(); ++f) {
    const std::size_t bytes = std::size_t{h.sizes[f]} * h.counts[f];
    std::uint8_t* to = blob.data.data() + blob.fields[f].offset;
    for (std::size_t i = 0; i < n; ++i, from += bytes, to += blob.point_step) std::memcpy(to, from, bytes);
  }
}

}  // namespace

pcl::PCLPointCloud2 read_pcd_compressed(const std::filesystem::path& path, const PcdHeader& h,
                                        std::istream& in, std::uint64_t file_size) {
  const CompressedSizes sizes = read_sizes(path, h, in, file_size);
  std::vector<std::uint8_t> stream(static_cast<std::size_t>(sizes.compressed));
  if (!in.read(reinterpret_cast<char*>(stream.data()), static_cast<std::streamsize>(stream.size())))
    throw ReadError(path, "data: cannot read the compressed body");
  std::vector<std::uint8_t> planes;
  try {
    planes = lzf_decompress(stream, static_cast<std::size_t>(sizes.uncompressed));
  } catch (const LzfError& e) {
    throw ReadError(path, std::string("data: binary_compressed body: ") + e.what());
  }
  pcl::PCLPointCloud2 blob = pcd_blob_layout(h);
  interleave(planes, h, blob);
  return blob;
}

}  // namespace speleo::io::detail
