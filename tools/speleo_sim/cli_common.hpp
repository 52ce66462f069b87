#pragma once
/// @file cli_common.hpp
/// @brief Options shared by the speleo-sim commands: the world, the camera, and small parsers.

#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "speleo/geometry/pose.hpp"
#include "speleo/sensors/pinhole_camera.hpp"
#include "speleo/sim/depth_camera.hpp"
#include "speleo/sim/world.hpp"

namespace speleo::sim::cli {

/// `--world W [--skip-missing] [--planes] [--model-path DIR]...`
struct WorldArgs {
  std::string world = "procedural";
  bool skip_missing = false;
  bool planes = false;
  std::vector<std::string> model_path;

  void add_to(CLI::App& app);
  [[nodiscard]] World load() const;
};

/// `--camera fx,fy,cx,cy --size WxH --min-range --max-range --noise off|on --seed`
struct CameraArgs {
  std::string camera;  ///< empty: Kinect's field of view at --size
  std::string size = "320x240";
  double min_range = 0.1;
  double max_range = 10.0;
  std::string noise = "off";
  std::uint64_t seed = 1;

  void add_to(CLI::App& app, bool with_noise = true);
  [[nodiscard]] DepthCameraOptions options() const;
};

/// "x,y,z,roll,pitch,yaw" (exactly six numbers). @throws std::invalid_argument naming @p option.
[[nodiscard]] geometry::Pose parse_pose(const std::string& text, const std::string& option = "--pose");
/// "WxH". @throws std::invalid_argument.
void parse_size(const std::string& text, int& width, int& height);
/// Comma-separated numbers, exactly @p count. @throws std::invalid_argument naming @p option.
[[nodiscard]] std::vector<double> parse_numbers(const std::string& text, std::size_t count,
                                                const std::string& option, const std::string& what);
/// @throws std::invalid_argument when @p max_range cannot be stored at @p depth_scale in 16 bits.
void check_depth_scale(double depth_scale, double max_range);

}  // namespace speleo::sim::cli
