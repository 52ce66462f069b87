#include "speleo/io/ply_writer.hpp"

#include <bit>
#include <cstring>
#include <stdexcept>
#include <string>

#include "speleo/io/atomic_file.hpp"

namespace speleo::io {
namespace {

void append_float_le(std::string& out, float value) {
  std::uint32_t bits = std::bit_cast<std::uint32_t>(value);
  if constexpr (std::endian::native == std::endian::big) bits = __builtin_bswap32(bits);
  char bytes[4];
  std::memcpy(bytes, &bits, 4);
  out.append(bytes, 4);
}

}  // namespace

std::string encode_ply(const sensors::PointCloud& cloud, const std::vector<Rgb>* colours) {
  if (colours != nullptr && colours->size() != cloud.size()) {
    throw std::invalid_argument("write_ply: " + std::to_string(colours->size()) + " colours for " +
                                std::to_string(cloud.size()) + " points");
  }
  std::string out =
      "ply\n"
      "format binary_little_endian 1.0\n"
      "comment written by speleo\n"
      "element vertex " +
      std::to_string(cloud.size()) +
      "\n"
      "property float x\n"
      "property float y\n"
      "property float z\n";
  if (colours != nullptr) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out += "end_header\n";
  const std::size_t stride = colours != nullptr ? 15 : 12;
  out.reserve(out.size() + cloud.size() * stride);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    append_float_le(out, cloud[i].x());
    append_float_le(out, cloud[i].y());
    append_float_le(out, cloud[i].z());
    if (colours != nullptr) {
      const Rgb& c = (*colours)[i];
      out.push_back(static_cast<char>(c[0]));
      out.push_back(static_cast<char>(c[1]));
      out.push_back(static_cast<char>(c[2]));
    }
  }
  return out;
}

void write_ply(const std::filesystem::path& path, const sensors::PointCloud& cloud,
               const std::vector<Rgb>* colours) {
  if (colours != nullptr && colours->size() != cloud.size()) {
    throw std::invalid_argument(path.string() + ": " + std::to_string(colours->size()) + " colours for " +
                                std::to_string(cloud.size()) + " points");
  }
  write_file_atomic(path, encode_ply(cloud, colours));
}

}  // namespace speleo::io
