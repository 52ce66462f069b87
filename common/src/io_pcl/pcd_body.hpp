#pragma once
/// @file pcd_body.hpp
/// @brief Internal to io_pcl: Speleo's own decoders of the three PCD body forms (PCL 1.13's reader crashed
/// on fuzzed files, docs/fuzzing.md). Each fills a PCL blob laid out as the header says (point after
/// point, fields in header order, no padding) that from_pcl_blob() then reads x y z from; NaN and infinite
/// values are kept as they are, for the caller's validity pass.

#include <cstdint>
#include <filesystem>
#include <istream>

#include "pcd_header.hpp"

namespace pcl {
struct PCLPointCloud2;
}  // namespace pcl

namespace speleo::io::detail {

/// A blob with the header's fields, width, height and steps, and no data yet.
[[nodiscard]] pcl::PCLPointCloud2 pcd_blob_layout(const PcdHeader& h);

/// DATA binary: POINTS x point size bytes right after the header. @p in is at the first body byte.
/// @throws ReadError naming @p path when the file is shorter than that.
[[nodiscard]] pcl::PCLPointCloud2 read_pcd_binary(const std::filesystem::path& path, const PcdHeader& h,
                                                  std::istream& in, std::uint64_t file_size);

/// DATA binary_compressed: uint32 compressed size, uint32 uncompressed size (which must be POINTS x point
/// size), then that many bytes of LZF which expand to every point's first field, then every point's
/// second field, and so on. @p in is at the first body byte.
/// @throws ReadError naming @p path on a size word that disagrees with the header or the file, or a corrupt
///         LZF stream (nothing is allocated for a size the stream cannot expand to).
[[nodiscard]] pcl::PCLPointCloud2 read_pcd_compressed(const std::filesystem::path& path, const PcdHeader& h,
                                                      std::istream& in, std::uint64_t file_size);

/// DATA ascii: one point per line (blank lines skipped), SUM(COUNT) whitespace-separated values in field
/// order, each read strictly as its field's TYPE and SIZE (floats also as nan and [+-]inf).
/// @throws ReadError naming @p path, the line, the point and the field: a wrong number of values, text
///         that is not a number of the field's type, a value outside the type's range, or fewer or more
///         points than POINTS.
[[nodiscard]] pcl::PCLPointCloud2 read_pcd_ascii(const std::filesystem::path& path, const PcdHeader& h,
                                                 std::istream& in, std::uint64_t file_size);

}  // namespace speleo::io::detail
