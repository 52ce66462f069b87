#include "cli_common.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace speleo::sim::cli {

void WorldArgs::add_to(CLI::App& app) {
  app.add_option("--world", world,
                 "World: a Gazebo .world/.sdf, a mesh (.dae .obj .ply .stl), or procedural[:seed=N,length=M,"
                 "branches=B,chambers=C,min_width=W,max_width=W,roughness=R,cell=H]")
      ->capture_default_str();
  app.add_flag("--skip-missing", skip_missing, "Load an SDF world's other models when some are missing");
  app.add_flag("--planes", planes, "Include SDF <plane> geometry (ground planes) as quads of their <size>");
  app.add_option("--model-path", model_path,
                 "Extra folders searched for model:// URIs (before the defaults)");
}

World WorldArgs::load() const {
  WorldLoadOptions o;
  o.skip_missing = skip_missing;
  o.include_planes = planes;
  for (const auto& p : model_path) o.model_path.emplace_back(p);
  return load_world(world, o);
}

void CameraArgs::add_to(CLI::App& app, bool with_noise) {
  app.add_option("--camera", camera,
                 "Intrinsics fx,fy,cx,cy in pixels (default: Kinect's field of view at --size)");
  app.add_option("--size", size, "Image size WxH")->capture_default_str();
  app.add_option("--min-range", min_range, "Nearest depth returned, m")->capture_default_str();
  app.add_option("--max-range", max_range, "Farthest depth returned, m")->capture_default_str();
  if (with_noise) {
    app.add_option("--noise", noise, "Sensor noise, grazing and random dropouts: off|on")
        ->check(CLI::IsMember({"off", "on"}))
        ->capture_default_str();
    app.add_option("--seed", seed, "Noise seed")->capture_default_str();
  }
}

DepthCameraOptions CameraArgs::options() const {
  DepthCameraOptions o;
  auto& k = o.intrinsics;
  parse_size(size, k.width, k.height);
  if (camera.empty()) {
    // Kinect (525 px focal length at 640x480), scaled like CameraIntrinsics::decimated().
    k.fx = 525.0 * k.width / 640.0;
    k.fy = 525.0 * k.height / 480.0;
    k.cx = 319.5 * k.width / 640.0;
    k.cy = 239.5 * k.height / 480.0;
  } else {
    const auto v = parse_numbers(camera, 4, "--camera", "fx,fy,cx,cy");
    k.fx = v[0];
    k.fy = v[1];
    k.cx = v[2];
    k.cy = v[3];
  }
  k.min_range = min_range;
  k.max_range = max_range;
  k.validate();
  o.noise.enabled = noise == "on";
  o.noise.seed = seed;
  return o;
}

std::vector<double> parse_numbers(const std::string& text, std::size_t count, const std::string& option,
                                  const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(v)) {
      throw std::invalid_argument(option + ": '" + item + "' is not a number (expected " + what + ")");
    }
    out.push_back(v);
  }
  if (out.size() != count) {
    throw std::invalid_argument(option + ": expected " + std::to_string(count) + " numbers " + what +
                                ", got " + std::to_string(out.size()));
  }
  return out;
}

geometry::Pose parse_pose(const std::string& text, const std::string& option) {
  const auto v = parse_numbers(text, 6, option, "x,y,z,roll,pitch,yaw");
  return geometry::Pose::from_xyz_rpy(v[0], v[1], v[2], v[3], v[4], v[5]);
}

void parse_size(const std::string& text, int& width, int& height) {
  const auto x = text.find('x');
  char* e1 = nullptr;
  char* e2 = nullptr;
  if (x != std::string::npos) {
    const std::string w = text.substr(0, x), h = text.substr(x + 1);
    const long wv = std::strtol(w.c_str(), &e1, 10), hv = std::strtol(h.c_str(), &e2, 10);
    if (!w.empty() && !h.empty() && *e1 == '\0' && *e2 == '\0' && wv > 0 && hv > 0 && wv <= 16384 &&
        hv <= 16384) {
      width = static_cast<int>(wv);
      height = static_cast<int>(hv);
      return;
    }
  }
  throw std::invalid_argument("--size: '" + text + "' is not WxH with 1..16384 pixels a side");
}

void check_depth_scale(double depth_scale, double max_range) {
  if (!(std::isfinite(depth_scale) && depth_scale > 0.0)) {
    throw std::invalid_argument("--depth-scale: must be a positive number");
  }
  if (max_range * depth_scale > 65535.0) {
    std::ostringstream os;
    os << "--max-range " << max_range << " m cannot be stored in a 16-bit PNG at --depth-scale "
       << depth_scale << " (at most " << 65535.0 / depth_scale << " m)";
    throw std::invalid_argument(os.str());
  }
}

}  // namespace speleo::sim::cli
