#include "speleo/sim/flight.hpp"

#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

#include "speleo/io/atomic_file.hpp"
#include "speleo/io/png_depth.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::sim {
namespace {

double wrap_angle(double a) {
  a = std::fmod(a + std::numbers::pi, 2.0 * std::numbers::pi);
  if (a < 0) a += 2.0 * std::numbers::pi;
  return a - std::numbers::pi;
}

double as_number(const std::filesystem::path& file, const YAML::Node& node, const std::string& field) {
  try {
    const double v = node.as<double>();
    if (!std::isfinite(v)) throw io::ReadError(file, field + ": not a finite number");
    return v;
  } catch (const YAML::Exception&) {
    throw io::ReadError(file, field + ": expected a number");
  }
}

std::string stamp_name(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", t);
  return buf;
}

}  // namespace

void FlightLimits::validate() const {
  auto check = [](double v, double paper, const char* name) {
    if (!(std::isfinite(v) && v > 0.0 && v <= paper + 1e-12)) {
      std::ostringstream os;
      os << "flight limits: " << name << " must be in (0, " << paper << "], got " << v;
      throw std::invalid_argument(os.str());
    }
  };
  check(max_speed_xy, 2.0, "max_speed_xy");
  check(max_speed_unknown, 1.0, "max_speed_unknown");
  check(max_speed_z, 0.25, "max_speed_z");
  check(max_yaw_rate, 0.5, "max_yaw_rate");
}

FlightPlan read_flight_plan(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw io::ReadError(path, "file not found");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path.string());
  } catch (const YAML::Exception& e) {
    throw io::ReadError(path, std::string("YAML: ") + e.what());
  }
  if (!root.IsMap()) throw io::ReadError(path, "top level: expected a map with 'waypoints'");
  FlightPlan plan;
  if (const YAML::Node l = root["limits"]) {
    if (!l.IsMap()) throw io::ReadError(path, "limits: expected a map");
    for (const auto& kv : l) {
      const std::string key = kv.first.as<std::string>();
      const double v = as_number(path, kv.second, "limits/" + key);
      if (key == "max_speed_xy")
        plan.limits.max_speed_xy = v;
      else if (key == "max_speed_unknown")
        plan.limits.max_speed_unknown = v;
      else if (key == "max_speed_z")
        plan.limits.max_speed_z = v;
      else if (key == "max_yaw_rate")
        plan.limits.max_yaw_rate = v;
      else
        throw io::ReadError(path, "limits/" + key + ": unknown limit");
    }
    try {
      plan.limits.validate();
    } catch (const std::invalid_argument& e) {
      throw io::ReadError(path, std::string("limits: ") + e.what());
    }
  }
  if (const YAML::Node p = root["camera_pitch"]) plan.camera_pitch = as_number(path, p, "camera_pitch");
  const YAML::Node wps = root["waypoints"];
  if (!wps || !wps.IsSequence() || wps.size() == 0) {
    throw io::ReadError(path, "waypoints: expected a non-empty list");
  }
  for (std::size_t i = 0; i < wps.size(); ++i) {
    const YAML::Node w = wps[i];
    const std::string field = "waypoints[" + std::to_string(i) + "]";
    Waypoint wp;
    if (w.IsSequence()) {
      if (w.size() != 3 && w.size() != 4) {
        throw io::ReadError(
            path, field + ": expected 3 or 4 numbers (x y z [yaw]), got " + std::to_string(w.size()));
      }
      for (int k = 0; k < 3; ++k) wp.position[k] = as_number(path, w[static_cast<std::size_t>(k)], field);
      if (w.size() == 4) wp.yaw = as_number(path, w[3], field + "/yaw");
    } else if (w.IsMap()) {
      for (const char* key : {"x", "y", "z"}) {
        if (!w[key]) throw io::ReadError(path, field + "/" + key + ": missing");
      }
      wp.position =
          Eigen::Vector3d(as_number(path, w["x"], field + "/x"), as_number(path, w["y"], field + "/y"),
                          as_number(path, w["z"], field + "/z"));
      if (w["yaw"]) wp.yaw = as_number(path, w["yaw"], field + "/yaw");
      if (w["unknown"]) {
        try {
          wp.toward_unknown = w["unknown"].as<bool>();
        } catch (const YAML::Exception&) {
          throw io::ReadError(path, field + "/unknown: expected true or false");
        }
      }
    } else {
      throw io::ReadError(path, field + ": expected [x, y, z, yaw] or {x:, y:, z:, yaw:}");
    }
    plan.waypoints.push_back(wp);
  }
  return plan;
}

std::vector<StampedPose> plan_trajectory(const FlightPlan& plan, double rate_hz, double start_time) {
  if (plan.waypoints.empty()) throw std::invalid_argument("flight: no waypoints");
  if (!(std::isfinite(rate_hz) && rate_hz > 0.0 && rate_hz <= 1000.0)) {
    throw std::invalid_argument("flight: rate must be in (0, 1000] Hz");
  }
  plan.limits.validate();
  const auto& wps = plan.waypoints;
  const std::size_t n = wps.size();
  // Resolve yaws: given, else along the next leg, else along the previous one, else 0.
  std::vector<double> yaw(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    if (wps[i].yaw) {
      yaw[i] = *wps[i].yaw;
      continue;
    }
    const Eigen::Vector3d* from = nullptr;
    const Eigen::Vector3d* to = nullptr;
    if (i + 1 < n && (wps[i + 1].position - wps[i].position).head<2>().norm() > 1e-9) {
      from = &wps[i].position;
      to = &wps[i + 1].position;
    } else if (i > 0 && (wps[i].position - wps[i - 1].position).head<2>().norm() > 1e-9) {
      from = &wps[i - 1].position;
      to = &wps[i].position;
    }
    yaw[i] = from ? std::atan2(to->y() - from->y(), to->x() - from->x()) : (i > 0 ? yaw[i - 1] : 0.0);
  }
  // Leg durations.
  std::vector<double> leg_start(n, 0.0);
  std::vector<double> dyaw(n, 0.0);
  for (std::size_t i = 1; i < n; ++i) {
    const Eigen::Vector3d d = wps[i].position - wps[i - 1].position;
    dyaw[i] = wrap_angle(yaw[i] - yaw[i - 1]);
    const double vxy = wps[i].toward_unknown ? plan.limits.max_speed_unknown : plan.limits.max_speed_xy;
    const double t = std::max({d.head<2>().norm() / vxy, std::abs(d.z()) / plan.limits.max_speed_z,
                               std::abs(dyaw[i]) / plan.limits.max_yaw_rate});
    leg_start[i] = leg_start[i - 1] + t;
  }
  const double total = leg_start[n - 1];
  auto pose_at = [&](double t) {
    std::size_t i = 1;
    while (i < n - 1 && leg_start[i] < t) ++i;
    double px, py, pz, yw;
    if (n == 1) {
      px = wps[0].position.x();
      py = wps[0].position.y();
      pz = wps[0].position.z();
      yw = yaw[0];
    } else {
      const double len = leg_start[i] - leg_start[i - 1];
      const double s = len > 0.0 ? std::clamp((t - leg_start[i - 1]) / len, 0.0, 1.0) : 1.0;
      const Eigen::Vector3d p = wps[i - 1].position + s * (wps[i].position - wps[i - 1].position);
      px = p.x();
      py = p.y();
      pz = p.z();
      yw = wrap_angle(yaw[i - 1] + s * dyaw[i]);
    }
    return geometry::Pose::from_xyz_rpy(px, py, pz, 0.0, plan.camera_pitch, yw);
  };
  std::vector<StampedPose> out;
  const double dt = 1.0 / rate_hz;
  const auto samples = static_cast<std::size_t>(std::floor(total / dt + 1e-9));
  for (std::size_t k = 0; k <= samples; ++k) out.push_back({start_time + k * dt, pose_at(k * dt)});
  if (total - samples * dt > 1e-6) out.push_back({start_time + total, pose_at(total)});
  return out;
}

void record_dataset(const std::filesystem::path& folder, const DepthCamera& camera,
                    const std::vector<StampedPose>& body_poses, const RecordOptions& options) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(folder, ec) && !options.overwrite) {
    throw std::runtime_error(folder.string() + ": already exists (pass overwrite / --force to replace it)");
  }
  const fs::path parent = folder.has_parent_path() ? folder.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec))
    throw std::runtime_error(folder.string() + ": parent folder does not exist");
  std::random_device rd;
  std::string tmp_name = ".";
  tmp_name += folder.filename().string();
  tmp_name += ".tmp-";
  tmp_name += std::to_string(getpid());
  tmp_name += "-";
  tmp_name += std::to_string(rd());
  const fs::path tmp = parent / tmp_name;
  try {
    fs::create_directories(tmp / "depth");
    std::string depth_list =
        "# depth maps\n# file: speleo-sim fly, world " + options.world_spec + "\n# timestamp filename\n";
    std::vector<StampedPose> optical;
    sensors::DepthImage img;
    for (std::size_t i = 0; i < body_poses.size(); ++i) {
      camera.render(body_poses[i].pose, i, img);
      const std::string name = "depth/" + stamp_name(body_poses[i].timestamp) + ".png";
      io::write_depth_png(tmp / name, img, options.depth_scale);
      depth_list += stamp_name(body_poses[i].timestamp) + " " + name + "\n";
      optical.push_back({body_poses[i].timestamp, DepthCamera::optical_pose(body_poses[i].pose)});
    }
    io::write_file_atomic(tmp / "depth.txt", depth_list);
    io::write_file_atomic(tmp / "groundtruth.txt",
                          format_tum_trajectory(optical,
                                                "speleo-sim fly: pose of the optical frame (z forward, "
                                                "x right, y down) in the world"));
    const auto& k = camera.intrinsics();
    YAML::Emitter y;
    y << YAML::BeginMap << YAML::Key << "fx" << YAML::Value << k.fx << YAML::Key << "fy" << YAML::Value
      << k.fy << YAML::Key << "cx" << YAML::Value << k.cx << YAML::Key << "cy" << YAML::Value << k.cy
      << YAML::Key << "width" << YAML::Value << k.width << YAML::Key << "height" << YAML::Value << k.height
      << YAML::Key << "depth_scale" << YAML::Value << options.depth_scale << YAML::Key << "min_range"
      << YAML::Value << k.min_range << YAML::Key << "max_range" << YAML::Value << k.max_range << YAML::Key
      << "noise" << YAML::Value << camera.options().noise.enabled << YAML::Key << "world" << YAML::Value
      << options.world_spec << YAML::Key << "groundtruth_frame" << YAML::Value << "optical" << YAML::Key
      << "body_from_optical" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    const Eigen::Matrix3d r = DepthCamera::body_from_optical();
    for (int i = 0; i < 9; ++i) y << r(i / 3, i % 3);
    y << YAML::EndSeq << YAML::EndMap;
    io::write_file_atomic(tmp / "camera.yaml", std::string(y.c_str()) + "\n");
    if (fs::exists(folder, ec)) fs::remove_all(folder);
    fs::rename(tmp, folder);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

}  // namespace speleo::sim
