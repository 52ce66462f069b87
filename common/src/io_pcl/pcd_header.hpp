#pragma once
/// @file pcd_header.hpp
/// @brief Internal to io_pcl: a PCD file's header, parsed and checked for consistency by Speleo (no PCL),
/// and shared by the decoders of the three body forms.

#include <cstdint>
#include <filesystem>
#include <istream>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace speleo::io::detail {

/// Guards against absurd headers before anything is allocated (a 16384x16384 cloud of 64-byte points is
/// 16 GiB; real scans are far below this).
inline constexpr std::uint64_t kPcdMaxPoints = std::uint64_t{1} << 28;
inline constexpr std::uint64_t kPcdMaxBodyBytes = (std::uint64_t{1} << 32) - 1;  ///< what uint32 sizes hold
inline constexpr std::uint64_t kPcdMaxPointBytes = std::uint64_t{1} << 24;

enum class PcdData { kAscii, kBinary, kBinaryCompressed };

struct PcdHeader {
  std::vector<std::string> fields;
  std::vector<unsigned> sizes;
  std::vector<char> types;  ///< 'F', 'I' or 'U'
  std::vector<unsigned> counts;
  std::uint64_t width = 0;
  std::uint64_t height = 1;
  std::uint64_t points = 0;
  PcdData data = PcdData::kAscii;
  std::uint64_t data_offset = 0;                        ///< byte offset of the first body byte
  std::uint64_t data_line = 1;                          ///< line number (from 1) of the first body line
  Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();  ///< VIEWPOINT's translation (the sensor origin)

  /// Bytes of one point: the sum of SIZE x COUNT.
  [[nodiscard]] std::uint64_t point_bytes() const {
    std::uint64_t n = 0;
    for (std::size_t i = 0; i < sizes.size(); ++i) n += std::uint64_t{sizes[i]} * counts[i];
    return n;
  }
  /// Values of one point: the sum of COUNT.
  [[nodiscard]] std::uint64_t values_per_point() const {
    std::uint64_t n = 0;
    for (unsigned c : counts) n += c;
    return n;
  }
  /// Bytes of the whole body as binary: POINTS x point_bytes().
  [[nodiscard]] std::uint64_t body_bytes() const { return points * point_bytes(); }
};

/// Reads the header from the start of @p in up to and including its DATA line; @p in is left at the first
/// body byte. Every field is checked: lists of one length, sizes PCD allows, WIDTH x HEIGHT = POINTS, a
/// point of at most kPcdMaxPointBytes, a body of at most kPcdMaxBodyBytes.
/// @throws ReadError naming @p path and the header field.
[[nodiscard]] PcdHeader parse_pcd_header(const std::filesystem::path& path, std::istream& in);

}  // namespace speleo::io::detail
