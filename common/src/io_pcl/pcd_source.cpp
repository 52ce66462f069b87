#include <pcl/io/pcd_io.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cloud_sources.hpp"
#include "speleo/io/read_error.hpp"
#include "speleo/wire/little_endian.hpp"

namespace speleo::io::detail {
namespace {

// Guards against absurd headers before anything is allocated (a 16384x16384 cloud of 64-byte points is
// 16 GiB; real scans are far below this).
constexpr std::uint64_t kMaxPoints = std::uint64_t{1} << 28;
constexpr std::uint64_t kMaxBodyBytes = std::uint64_t{1} << 32;
constexpr std::size_t kMaxHeaderBytes = std::size_t{1} << 20;

enum class PcdData { kAscii, kBinary, kBinaryCompressed };

struct PcdHeader {
  std::vector<std::string> fields;
  std::vector<unsigned> sizes;
  std::vector<char> types;
  std::vector<unsigned> counts;
  std::uint64_t width = 0;
  std::uint64_t height = 1;
  std::uint64_t points = 0;
  bool has_width = false;
  bool has_points = false;
  PcdData data = PcdData::kAscii;
  std::uint64_t data_offset = 0;                        ///< byte offset of the first body byte
  Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();  ///< VIEWPOINT's translation (the sensor origin)

  [[nodiscard]] std::uint64_t point_bytes() const {
    std::uint64_t n = 0;
    for (std::size_t i = 0; i < sizes.size(); ++i) n += std::uint64_t{sizes[i]} * counts[i];
    return n;
  }
  [[nodiscard]] std::uint64_t values_per_point() const {
    std::uint64_t n = 0;
    for (unsigned c : counts) n += c;
    return n;
  }
};

std::vector<std::string> split(const std::string& line) {
  std::istringstream ss(line);
  std::vector<std::string> out;
  for (std::string t; ss >> t;) out.push_back(t);
  return out;
}

std::uint64_t parse_count(const std::filesystem::path& path, const std::string& key, const std::string& token,
                          std::uint64_t max) {
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(token.c_str(), &end, 10);
  if (token.empty() || token[0] == '-' || *end != '\0' || errno != 0 || v > max) {
    throw ReadError(
        path, "header: " + key + ": '" + token + "' is not a whole number in 0.." + std::to_string(max));
  }
  return v;
}

// Strips a trailing '\r' (files written on Windows).
void chomp(std::string& line) {
  if (!line.empty() && line.back() == '\r') line.pop_back();
}

PcdHeader parse_header(const std::filesystem::path& path, std::ifstream& in) {
  PcdHeader h;
  bool has_size = false;
  bool has_type = false;
  bool has_count = false;
  std::string line;
  std::size_t consumed = 0;
  bool saw_data = false;
  while (std::getline(in, line)) {
    consumed += line.size() + 1;
    if (consumed > kMaxHeaderBytes) throw ReadError(path, "header: longer than 1 MiB (not a PCD file?)");
    chomp(line);
    const auto tokens = split(line);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    const std::string& key = tokens[0];
    const std::vector<std::string> values(tokens.begin() + 1, tokens.end());
    if (key == "VERSION") {
      continue;
    } else if (key == "FIELDS" || key == "COLUMNS") {
      h.fields = values;
    } else if (key == "SIZE") {
      has_size = true;
      for (const auto& v : values) {
        const auto s = parse_count(path, key, v, 8);
        if (s != 1 && s != 2 && s != 4 && s != 8)
          throw ReadError(path, "header: SIZE: " + v + " is not 1, 2, 4 or 8");
        h.sizes.push_back(static_cast<unsigned>(s));
      }
    } else if (key == "TYPE") {
      has_type = true;
      for (const auto& v : values) {
        if (v != "F" && v != "I" && v != "U")
          throw ReadError(path, "header: TYPE: '" + v + "' is not F, I or U");
        h.types.push_back(v[0]);
      }
    } else if (key == "COUNT") {
      has_count = true;
      for (const auto& v : values) {
        const auto c = parse_count(path, key, v, 1u << 20);
        if (c == 0) throw ReadError(path, "header: COUNT: 0 is not allowed");
        h.counts.push_back(static_cast<unsigned>(c));
      }
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      if (values.size() != 1) throw ReadError(path, "header: " + key + ": expected one number");
      const auto v = parse_count(path, key, values[0], kMaxPoints);
      if (key == "WIDTH") {
        h.width = v;
        h.has_width = true;
      } else if (key == "HEIGHT") {
        h.height = v;
      } else {
        h.points = v;
        h.has_points = true;
      }
    } else if (key == "VIEWPOINT") {
      if (values.size() != 7) throw ReadError(path, "header: VIEWPOINT: expected 7 numbers");
      for (int i = 0; i < 3; ++i) {
        char* end = nullptr;
        const float v = std::strtof(values[static_cast<std::size_t>(i)].c_str(), &end);
        if (*end != '\0' || !std::isfinite(v))
          throw ReadError(path, "header: VIEWPOINT: '" + values[static_cast<std::size_t>(i)] +
                                    "' is not a finite number");
        h.viewpoint[i] = v;
      }
    } else if (key == "DATA") {
      if (values.size() != 1)
        throw ReadError(path, "header: DATA: expected ascii, binary or binary_compressed");
      if (values[0] == "ascii") {
        h.data = PcdData::kAscii;
      } else if (values[0] == "binary") {
        h.data = PcdData::kBinary;
      } else if (values[0] == "binary_compressed") {
        h.data = PcdData::kBinaryCompressed;
      } else {
        throw ReadError(path, "header: DATA: '" + values[0] + "' is not ascii, binary or binary_compressed");
      }
      saw_data = true;
      break;
    } else {
      throw ReadError(path, "header: unknown keyword '" + key + "' (not a PCD file?)");
    }
  }
  if (!saw_data) throw ReadError(path, "header: no DATA line (not a PCD file, or truncated in its header)");
  h.data_offset = consumed;

  if (h.fields.empty()) throw ReadError(path, "header: FIELDS: missing or empty");
  if (!has_size || h.sizes.size() != h.fields.size()) {
    throw ReadError(path, "header: SIZE: " + std::to_string(h.sizes.size()) + " entries for " +
                              std::to_string(h.fields.size()) + " fields");
  }
  if (!has_type || h.types.size() != h.fields.size()) {
    throw ReadError(path, "header: TYPE: " + std::to_string(h.types.size()) + " entries for " +
                              std::to_string(h.fields.size()) + " fields");
  }
  if (!has_count) h.counts.assign(h.fields.size(), 1);
  if (h.counts.size() != h.fields.size()) {
    throw ReadError(path, "header: COUNT: " + std::to_string(h.counts.size()) + " entries for " +
                              std::to_string(h.fields.size()) + " fields");
  }
  for (std::size_t i = 0; i < h.fields.size(); ++i) {
    if (h.types[i] == 'F' && h.sizes[i] != 4 && h.sizes[i] != 8) {
      throw ReadError(
          path, "header: field '" + h.fields[i] + "': a float of " + std::to_string(h.sizes[i]) + " bytes");
    }
  }
  if (!h.has_width) throw ReadError(path, "header: WIDTH: missing");
  if (!h.has_points) h.points = h.width * h.height;
  if (h.width * h.height != h.points) {
    throw ReadError(path, "header: WIDTH x HEIGHT (" + std::to_string(h.width) + " x " +
                              std::to_string(h.height) + ") differs from POINTS (" +
                              std::to_string(h.points) + ")");
  }
  if (h.points * h.point_bytes() > kMaxBodyBytes) {
    throw ReadError(path, "header: " + std::to_string(h.points) + " points of " +
                              std::to_string(h.point_bytes()) + " bytes exceed the 4 GiB limit");
  }
  return h;
}

bool is_number(const std::string& token) {
  char* end = nullptr;
  (void)std::strtod(token.c_str(), &end);
  return !token.empty() && *end == '\0';
}

void check_ascii_body(const std::filesystem::path& path, std::ifstream& in, const PcdHeader& h) {
  const std::uint64_t per_point = h.values_per_point();
  std::uint64_t n = 0;
  std::string line;
  while (std::getline(in, line)) {
    chomp(line);
    const auto tokens = split(line);
    if (tokens.empty()) continue;
    if (n == h.points) {
      throw ReadError(path, "data: more points than the header's POINTS " + std::to_string(h.points));
    }
    if (tokens.size() != per_point) {
      throw ReadError(path, "data: point " + std::to_string(n) + " has " + std::to_string(tokens.size()) +
                                " values, the header declares " + std::to_string(per_point) +
                                " (truncated?)");
    }
    for (const auto& t : tokens) {
      if (!is_number(t)) {
        throw ReadError(path, "data: point " + std::to_string(n) + ": '" + t + "' is not a number");
      }
    }
    ++n;
  }
  if (n != h.points) {
    throw ReadError(path, "data: truncated: " + std::to_string(n) + " of " + std::to_string(h.points) +
                              " points present");
  }
}

void check_binary_body(const std::filesystem::path& path, std::ifstream& in, const PcdHeader& h,
                       std::uint64_t file_size) {
  const std::uint64_t available = file_size >= h.data_offset ? file_size - h.data_offset : 0;
  const std::uint64_t expected = h.points * h.point_bytes();
  if (h.data == PcdData::kBinary) {
    if (available < expected) {
      throw ReadError(path, "data: truncated: " + std::to_string(available) +
                                " bytes of binary data, POINTS x point size needs " +
                                std::to_string(expected));
    }
    return;
  }
  // binary_compressed: uint32 compressed size, uint32 uncompressed size, then LZF data.
  if (available < 8) throw ReadError(path, "data: truncated: no compressed-size words after the header");
  std::uint8_t words[8];
  in.clear();
  in.seekg(static_cast<std::streamoff>(h.data_offset));
  if (!in.read(reinterpret_cast<char*>(words), 8))
    throw ReadError(path, "data: cannot read the compressed-size words");
  const std::uint64_t compressed = wire::load_u32(words);
  const std::uint64_t uncompressed = wire::load_u32(words + 4);
  if (uncompressed != expected) {
    throw ReadError(path, "data: uncompressed size " + std::to_string(uncompressed) +
                              " differs from POINTS x point size " + std::to_string(expected));
  }
  if (available - 8 < compressed) {
    throw ReadError(path, "data: truncated: " + std::to_string(available - 8) + " of " +
                              std::to_string(compressed) + " compressed bytes present");
  }
}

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

/// The body of a DATA binary file (already checked to be long enough), read without PCL: PCL 1.13's reader
/// crashed on fuzzed files that this header parser had accepted (a use-after-free in PCDReader::readHeader,
/// a SEGV in PCDReader::read; docs/fuzzing.md), so binary files, the common case, no longer go through it.
pcl::PCLPointCloud2 read_binary_body(const std::filesystem::path& path, const PcdHeader& h) {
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
  blob.data.resize(static_cast<std::size_t>(h.points * h.point_bytes()));
  std::ifstream in(path, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(h.data_offset));
  if (!in ||
      !in.read(reinterpret_cast<char*>(blob.data.data()), static_cast<std::streamsize>(blob.data.size())))
    throw ReadError(path, "data: cannot read the binary body");
  return blob;
}

}  // namespace

LoadedCloud load_pcd(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ReadError(path, "cannot open for reading");
  const PcdHeader header = parse_header(path, in);
  std::error_code ec;
  const auto file_size = std::filesystem::file_size(path, ec);
  if (ec) throw ReadError(path, "cannot stat: " + ec.message());
  if (header.data == PcdData::kAscii) {
    check_ascii_body(path, in, header);
  } else {
    check_binary_body(path, in, header, file_size);
  }
  in.close();

  if (header.data == PcdData::kBinary) {
    LoadedCloud out;
    out.cloud = from_pcl_blob(read_binary_body(path, header), path);
    out.sensor_origin = header.viewpoint;
    return out;
  }
  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin = Eigen::Vector4f::Zero();
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
  int version = 0;
  int rc = -1;
  try {
    pcl::PCDReader reader;
    rc = reader.read(path.string(), blob, origin, orientation, version);
  } catch (const std::exception& e) {
    throw ReadError(path, std::string("PCL: ") + e.what());
  }
  if (rc < 0) throw ReadError(path, "PCL could not read the file (code " + std::to_string(rc) + ")");
  if (std::uint64_t{blob.width} * blob.height != header.points) {
    throw ReadError(path, "PCL read " + std::to_string(std::uint64_t{blob.width} * blob.height) +
                              " points, the header declares " + std::to_string(header.points));
  }
  LoadedCloud out;
  out.cloud = from_pcl_blob(blob, path);
  out.sensor_origin = origin.head<3>();
  return out;
}

}  // namespace speleo::io::detail
