#include <pcl/PCLPointCloud2.h>

#include <cstring>
#include <string>

#include "cloud_sources.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::io::detail {
namespace {

std::string type_name(std::uint8_t datatype) {
  switch (datatype) {
    case pcl::PCLPointField::INT8:
      return "int8";
    case pcl::PCLPointField::UINT8:
      return "uint8";
    case pcl::PCLPointField::INT16:
      return "int16";
    case pcl::PCLPointField::UINT16:
      return "uint16";
    case pcl::PCLPointField::INT32:
      return "int32";
    case pcl::PCLPointField::UINT32:
      return "uint32";
    case pcl::PCLPointField::INT64:
      return "int64";
    case pcl::PCLPointField::UINT64:
      return "uint64";
    case pcl::PCLPointField::FLOAT32:
      return "float32";
    case pcl::PCLPointField::FLOAT64:
      return "float64";
    default:
      return "type " + std::to_string(datatype);
  }
}

struct Coordinate {
  std::size_t offset = 0;
  bool is_double = false;
};

Coordinate find_coordinate(const pcl::PCLPointCloud2& blob, const char* name,
                           const std::filesystem::path& path) {
  std::string present;
  for (const auto& f : blob.fields) {
    if (f.name == name) {
      if (f.datatype != pcl::PCLPointField::FLOAT32 && f.datatype != pcl::PCLPointField::FLOAT64) {
        throw ReadError(path, std::string("field '") + name + "': type " + type_name(f.datatype) +
                                  ", expected float (x, y, z must be floating point)");
      }
      if (f.count < 1) throw ReadError(path, std::string("field '") + name + "': count is 0");
      const std::size_t size = f.datatype == pcl::PCLPointField::FLOAT64 ? 8 : 4;
      if (static_cast<std::size_t>(f.offset) + size > blob.point_step) {
        throw ReadError(path, std::string("field '") + name + "': offset " + std::to_string(f.offset) +
                                  " lies outside the " + std::to_string(blob.point_step) + "-byte point");
      }
      return {f.offset, f.datatype == pcl::PCLPointField::FLOAT64};
    }
    present += (present.empty() ? "" : " ") + f.name;
  }
  throw ReadError(path, std::string("fields: no '") + name + "' field (the file has: " +
                            (present.empty() ? std::string("none") : present) + ")");
}

float coordinate_at(const std::uint8_t* point, const Coordinate& c) {
  if (c.is_double) {
    double d;
    std::memcpy(&d, point + c.offset, sizeof d);
    return static_cast<float>(d);
  }
  float f;
  std::memcpy(&f, point + c.offset, sizeof f);
  return f;
}

}  // namespace

sensors::OrganisedCloud from_pcl_blob(const pcl::PCLPointCloud2& blob, const std::filesystem::path& path) {
  const Coordinate cx = find_coordinate(blob, "x", path);
  const Coordinate cy = find_coordinate(blob, "y", path);
  const Coordinate cz = find_coordinate(blob, "z", path);
  const std::size_t width = blob.width;
  const std::size_t height = blob.height;
  const std::size_t n = width * height;
  if (n > 0) {
    if (blob.row_step < width * blob.point_step) {
      throw ReadError(path, "row step " + std::to_string(blob.row_step) + " is shorter than " +
                                std::to_string(width) + " points of " + std::to_string(blob.point_step) +
                                " bytes");
    }
    const std::size_t needed = (height - 1) * blob.row_step + width * blob.point_step;
    if (blob.data.size() < needed) {
      throw ReadError(path, "data: " + std::to_string(blob.data.size()) + " bytes for " +
                                std::to_string(width) + "x" + std::to_string(height) + " points that need " +
                                std::to_string(needed) + " (truncated?)");
    }
  }
  sensors::OrganisedCloud out;
  out.width = static_cast<int>(height > 1 ? width : n);
  out.height = static_cast<int>(height > 1 ? height : (n > 0 ? 1 : 0));
  out.points.resize(n);
  for (std::size_t v = 0; v < height; ++v) {
    const std::uint8_t* row = blob.data.data() + v * blob.row_step;
    for (std::size_t u = 0; u < width; ++u) {
      const std::uint8_t* point = row + u * blob.point_step;
      out.points[v * width + u] =
          Eigen::Vector3f(coordinate_at(point, cx), coordinate_at(point, cy), coordinate_at(point, cz));
    }
  }
  return out;
}

}  // namespace speleo::io::detail
