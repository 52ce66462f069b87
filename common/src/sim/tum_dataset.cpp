#include "speleo/sim/tum_dataset.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "speleo/io/png_depth.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::sim {
namespace {

/// Non-comment, non-blank lines with their 1-based numbers.
std::vector<std::pair<int, std::string>> data_lines(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw io::ReadError(path, "file not found");
  std::ifstream in(path);
  if (!in) throw io::ReadError(path, "cannot open for reading");
  std::vector<std::pair<int, std::string>> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const auto b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    out.emplace_back(n, line);
  }
  return out;
}

std::vector<double> numbers(const std::filesystem::path& path, int line_no, const std::string& line,
                            std::size_t expected, const char* what) {
  std::istringstream in(line);
  std::vector<double> out;
  std::string tok;
  while (in >> tok) {
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0' || !std::isfinite(v)) {
      throw io::ReadError(path, "line " + std::to_string(line_no) + ": '" + tok + "' is not a number");
    }
    out.push_back(v);
  }
  if (out.size() != expected) {
    throw io::ReadError(path, "line " + std::to_string(line_no) + ": expected " + std::to_string(expected) +
                                  " numbers (" + what + "), got " + std::to_string(out.size()));
  }
  return out;
}

}  // namespace

std::vector<StampedPose> read_tum_trajectory(const std::filesystem::path& path) {
  std::vector<StampedPose> out;
  for (const auto& [n, line] : data_lines(path)) {
    const auto v = numbers(path, n, line, 8, "timestamp tx ty tz qx qy qz qw");
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (q.norm() < 1e-6) throw io::ReadError(path, "line " + std::to_string(n) + ": zero quaternion");
    out.push_back({v[0], geometry::Pose::from_translation_quaternion(Eigen::Vector3d(v[1], v[2], v[3]), q)});
  }
  return out;
}

std::string format_tum_trajectory(const std::vector<StampedPose>& poses, const std::string& comment) {
  std::string out = "# ground truth trajectory\n# " + comment + "\n# timestamp tx ty tz qx qy qz qw\n";
  char buf[256];
  for (const auto& p : poses) {
    const Eigen::Quaterniond q = p.pose.quaternion().normalized();
    const Eigen::Vector3d& t = p.pose.translation();
    std::snprintf(buf, sizeof buf, "%.6f %.6f %.6f %.6f %.7f %.7f %.7f %.7f\n", p.timestamp, t.x(), t.y(),
                  t.z(), q.x(), q.y(), q.z(), q.w());
    out += buf;
  }
  return out;
}

sensors::DepthImage TumDataset::load_depth(std::size_t i) const {
  return io::read_depth_png(frames.at(i).depth_file, depth_scale);
}

TumDataset read_tum_dataset(const std::filesystem::path& folder, const TumReadOptions& options) {
  TumDataset ds;
  ds.folder = folder;
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec)) throw io::ReadError(folder, "dataset: not a folder");
  const auto camera_file = folder / "camera.yaml";
  if (std::filesystem::exists(camera_file, ec)) {
    try {
      const YAML::Node y = YAML::LoadFile(camera_file.string());
      auto num = [&](const char* key) {
        if (!y[key]) throw io::ReadError(camera_file, std::string(key) + ": missing");
        return y[key].as<double>();
      };
      ds.intrinsics.fx = num("fx");
      ds.intrinsics.fy = num("fy");
      ds.intrinsics.cx = num("cx");
      ds.intrinsics.cy = num("cy");
      ds.intrinsics.width = static_cast<int>(num("width"));
      ds.intrinsics.height = static_cast<int>(num("height"));
      if (y["min_range"]) ds.intrinsics.min_range = num("min_range");
      if (y["max_range"]) ds.intrinsics.max_range = num("max_range");
      ds.depth_scale = y["depth_scale"] ? num("depth_scale") : options.depth_scale;
    } catch (const YAML::Exception& e) {
      throw io::ReadError(camera_file, std::string("YAML: ") + e.what());
    }
    try {
      ds.intrinsics.validate();
    } catch (const std::invalid_argument& e) {
      throw io::ReadError(camera_file, e.what());
    }
  } else if (options.intrinsics) {
    ds.intrinsics = *options.intrinsics;
    ds.depth_scale = options.depth_scale;
  } else {
    throw io::ReadError(camera_file, "not found, and no intrinsics were given for this dataset");
  }
  if (!(ds.depth_scale > 0.0)) throw io::ReadError(camera_file, "depth_scale: must be positive");
  const auto depth_list = folder / "depth.txt";
  for (const auto& [n, line] : data_lines(depth_list)) {
    std::istringstream in(line);
    std::string stamp, name, extra;
    in >> stamp >> name;
    if (name.empty() || (in >> extra)) {
      throw io::ReadError(depth_list, "line " + std::to_string(n) + ": expected 'timestamp filename'");
    }
    char* end = nullptr;
    const double t = std::strtod(stamp.c_str(), &end);
    if (*end != '\0' || !std::isfinite(t)) {
      throw io::ReadError(depth_list, "line " + std::to_string(n) + ": '" + stamp + "' is not a timestamp");
    }
    TumFrame f;
    f.timestamp = t;
    f.depth_file = folder / name;
    if (!std::filesystem::exists(f.depth_file, ec)) {
      throw io::ReadError(depth_list,
                          "line " + std::to_string(n) + ": " + f.depth_file.string() + " not found");
    }
    ds.frames.push_back(f);
  }
  const auto gt_file = folder / "groundtruth.txt";
  if (std::filesystem::exists(gt_file, ec)) {
    std::vector<StampedPose> gt = read_tum_trajectory(gt_file);
    std::sort(gt.begin(), gt.end(), [](const auto& a, const auto& b) { return a.timestamp < b.timestamp; });
    for (TumFrame& f : ds.frames) {
      auto it = std::lower_bound(gt.begin(), gt.end(), f.timestamp,
                                 [](const StampedPose& p, double t) { return p.timestamp < t; });
      const StampedPose* best = nullptr;
      for (auto cand : {it, it == gt.begin() ? it : std::prev(it)}) {
        if (cand == gt.end()) continue;
        if (!best || std::abs(cand->timestamp - f.timestamp) < std::abs(best->timestamp - f.timestamp))
          best = &*cand;
      }
      if (best && std::abs(best->timestamp - f.timestamp) <= options.max_time_difference) f.pose = best->pose;
    }
  }
  return ds;
}

}  // namespace speleo::sim
