#include <pcl/io/ply_io.h>

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cloud_sources.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::io::detail {
namespace {

constexpr std::size_t kMaxHeaderBytes = std::size_t{1} << 20;
constexpr std::uint64_t kMaxElements = std::uint64_t{1} << 28;

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<std::string> properties;
  std::uint64_t fixed_bytes = 0;  ///< bytes per item when no property is a list
  bool has_list = false;
};

struct PlyHeader {
  std::string format;
  std::vector<PlyElement> elements;
  std::uint64_t data_offset = 0;
};

std::vector<std::string> split(const std::string& line) {
  std::istringstream ss(line);
  std::vector<std::string> out;
  for (std::string t; ss >> t;) out.push_back(t);
  return out;
}

// Size in bytes of a PLY scalar type, 0 when unknown.
unsigned scalar_bytes(const std::string& type) {
  static const std::map<std::string, unsigned> sizes = {
      {"char", 1},   {"int8", 1},    {"uchar", 1},  {"uint8", 1},  {"short", 2}, {"int16", 2},
      {"ushort", 2}, {"uint16", 2},  {"int", 4},    {"int32", 4},  {"uint", 4},  {"uint32", 4},
      {"float", 4},  {"float32", 4}, {"double", 8}, {"float64", 8}};
  const auto it = sizes.find(type);
  return it == sizes.end() ? 0 : it->second;
}

PlyHeader parse_header(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ReadError(path, "cannot open for reading");
  PlyHeader h;
  std::string line;
  std::size_t consumed = 0;
  bool first = true;
  bool ended = false;
  while (std::getline(in, line)) {
    consumed += line.size() + 1;
    if (consumed > kMaxHeaderBytes) throw ReadError(path, "header: longer than 1 MiB (not a PLY file?)");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (first) {
      if (line != "ply") throw ReadError(path, "header: does not start with 'ply' (not a PLY file)");
      first = false;
      continue;
    }
    const auto t = split(line);
    if (t.empty()) continue;
    if (t[0] == "comment" || t[0] == "obj_info") continue;
    if (t[0] == "format") {
      if (t.size() != 3 ||
          (t[1] != "ascii" && t[1] != "binary_little_endian" && t[1] != "binary_big_endian")) {
        throw ReadError(
            path, "header: format: '" + line + "' is not ascii / binary_little_endian / binary_big_endian");
      }
      h.format = t[1];
    } else if (t[0] == "element") {
      if (t.size() != 3) throw ReadError(path, "header: element: expected 'element <name> <count>'");
      char* end = nullptr;
      errno = 0;
      const unsigned long long n = std::strtoull(t[2].c_str(), &end, 10);
      if (t[2][0] == '-' || *end != '\0' || errno != 0 || n > kMaxElements) {
        throw ReadError(path, "header: element " + t[1] + ": count '" + t[2] +
                                  "' is not a whole number in 0.." + std::to_string(kMaxElements));
      }
      h.elements.push_back({t[1], n, {}, 0, false});
    } else if (t[0] == "property") {
      if (h.elements.empty()) throw ReadError(path, "header: property before any element");
      PlyElement& e = h.elements.back();
      if (t.size() == 5 && t[1] == "list") {
        if (scalar_bytes(t[2]) == 0 || scalar_bytes(t[3]) == 0) {
          throw ReadError(path,
                          "header: element " + e.name + ": list property '" + t[4] + "' has an unknown type");
        }
        e.has_list = true;
        e.properties.push_back(t[4]);
      } else if (t.size() == 3) {
        const unsigned bytes = scalar_bytes(t[1]);
        if (bytes == 0) {
          throw ReadError(path, "header: element " + e.name + ": property '" + t[2] + "' has unknown type '" +
                                    t[1] + "'");
        }
        e.fixed_bytes += bytes;
        e.properties.push_back(t[2]);
      } else {
        throw ReadError(path, "header: malformed property line '" + line + "'");
      }
    } else if (t[0] == "end_header") {
      ended = true;
      break;
    } else {
      throw ReadError(path, "header: unknown keyword '" + t[0] + "'");
    }
  }
  if (first) throw ReadError(path, "header: empty file (not a PLY file)");
  if (!ended) throw ReadError(path, "header: no end_header line (truncated in its header?)");
  if (h.format.empty()) throw ReadError(path, "header: no format line");
  h.data_offset = consumed;
  return h;
}

}  // namespace

LoadedCloud load_ply(const std::filesystem::path& path) {
  const PlyHeader header = parse_header(path);
  const PlyElement* vertex = nullptr;
  for (const auto& e : header.elements) {
    if (e.name == "vertex") vertex = &e;
  }
  if (vertex == nullptr) throw ReadError(path, "element: no 'vertex' element (a mesh without points?)");
  for (const char* name : {"x", "y", "z"}) {
    bool found = false;
    for (const auto& p : vertex->properties) found = found || p == name;
    if (!found) throw ReadError(path, std::string("element vertex: no '") + name + "' property");
  }
  if (header.format != "ascii") {
    // Every element up to the first one holding lists has a known size: the file must hold at least that.
    std::uint64_t needed = 0;
    for (const auto& e : header.elements) {
      if (e.has_list) break;
      needed += e.count * e.fixed_bytes;
    }
    std::error_code ec;
    const std::uint64_t size = std::filesystem::file_size(path, ec);
    if (ec) throw ReadError(path, "cannot stat: " + ec.message());
    const std::uint64_t available = size >= header.data_offset ? size - header.data_offset : 0;
    if (available < needed) {
      throw ReadError(path, "data: truncated: " + std::to_string(available) +
                                " bytes of binary data, the header needs " + std::to_string(needed));
    }
  }

  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin = Eigen::Vector4f::Zero();
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
  int version = 0;
  int rc = -1;
  try {
    pcl::PLYReader reader;
    rc = reader.read(path.string(), blob, origin, orientation, version);
  } catch (const std::exception& e) {
    throw ReadError(path, std::string("PCL: ") + e.what());
  }
  if (rc < 0)
    throw ReadError(path,
                    "PCL could not parse the file (corrupt or truncated; code " + std::to_string(rc) + ")");
  const std::uint64_t n = std::uint64_t{blob.width} * blob.height;
  if (n != vertex->count) {
    throw ReadError(path, "element vertex: PCL read " + std::to_string(n) + " points (" +
                              std::to_string(blob.width) + "x" + std::to_string(blob.height) +
                              "), the header declares " + std::to_string(vertex->count));
  }
  LoadedCloud out;
  out.cloud = from_pcl_blob(blob, path);
  out.sensor_origin = origin.head<3>();
  return out;
}

}  // namespace speleo::io::detail
