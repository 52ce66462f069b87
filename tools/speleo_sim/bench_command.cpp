// speleo-sim bench: single-threaded depth rendering speed.
#include <nlohmann/json.hpp>

#include <time.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <numbers>

#include "cli_common.hpp"
#include "commands.hpp"
#include "speleo/sim/ground_truth.hpp"

namespace speleo::sim::cli {
namespace {

struct BenchArgs {
  WorldArgs world;
  CameraArgs camera;
  int frames = 300;
  int poses = 64;
  bool json = false;
};

using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}
/// CPU time of this thread: unlike wall time, not inflated when other processes share the cores.
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void run(const BenchArgs& a) {
  if (a.frames < 1 || a.poses < 1) throw std::invalid_argument("--frames and --poses must be >= 1");
  const DepthCameraOptions options = a.camera.options();
  const auto t0 = Clock::now();
  const World world = a.world.load();
  const auto t1 = Clock::now();
  const RayScene scene(world.mesh);
  const auto t2 = Clock::now();
  // Views from inside the cave, yaw spread round the circle and a little pitch: what a flight sees.
  const auto points = sample_interior_points(world, scene, static_cast<std::size_t>(a.poses), 1, 0.5);
  if (points.empty()) throw std::runtime_error("bench: found no point inside the world to render from");
  std::vector<geometry::Pose> poses;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double yaw = 2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(points.size());
    const double pitch = 0.2 * std::sin(1.7 * static_cast<double>(i));
    poses.push_back(
        geometry::Pose::from_xyz_rpy(points[i].x(), points[i].y(), points[i].z(), 0.0, pitch, yaw));
  }
  const DepthCamera camera(scene, options);
  sensors::DepthImage img;
  for (int i = 0; i < std::min(a.frames, 10); ++i)
    camera.render(poses[static_cast<std::size_t>(i) % poses.size()], i, img);
  std::size_t valid = 0;
  const auto t3 = Clock::now();
  const double c3 = thread_cpu_s();
  for (int i = 0; i < a.frames; ++i) {
    camera.render(poses[static_cast<std::size_t>(i) % poses.size()], static_cast<std::uint64_t>(i), img);
    valid += img.valid_count();
  }
  const auto t4 = Clock::now();
  const double cpu_s = thread_cpu_s() - c3;
  const double render_s = seconds(t3, t4);
  const double fps = a.frames / render_s;
  const double pixels = static_cast<double>(options.intrinsics.width) * options.intrinsics.height;
  const double valid_fraction = static_cast<double>(valid) / (pixels * a.frames);
  nlohmann::json j;
  j["world"] = world.source;
  j["triangles"] = world.mesh.triangle_count();
  j["width"] = options.intrinsics.width;
  j["height"] = options.intrinsics.height;
  j["max_range_m"] = options.intrinsics.max_range;
  j["noise"] = options.noise.enabled;
  j["frames"] = a.frames;
  j["views"] = poses.size();
  j["threads"] = 1;
  j["frames_per_s"] = fps;
  j["frames_per_cpu_s"] = a.frames / cpu_s;
  j["ms_per_frame"] = 1e3 * render_s / a.frames;
  j["mrays_per_s"] = fps * pixels / 1e6;
  j["valid_pixel_fraction"] = valid_fraction;
  j["load_s"] = seconds(t0, t1);
  j["bvh_build_s"] = seconds(t1, t2);
  if (a.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << world.source << ": " << world.mesh.triangle_count() << " triangles, "
              << options.intrinsics.width << "x" << options.intrinsics.height << ", " << a.frames
              << " frames from " << poses.size() << " views, 1 thread: " << fps << " frames/s ("
              << 1e3 * render_s / a.frames << " ms/frame, " << a.frames / cpu_s << " frames per CPU second, "
              << fps * pixels / 1e6 << " Mrays/s), " << 100.0 * valid_fraction << " % pixels with a return\n";
  }
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* sub =
      app.add_subcommand("bench", "Depth frames per second on one thread, from views inside the cave");
  args->world.add_to(*sub);
  args->camera.add_to(*sub);
  sub->add_option("--frames", args->frames, "Frames to time")->capture_default_str();
  sub->add_option("--poses", args->poses, "Distinct views cycled through")->capture_default_str();
  sub->add_flag("--json", args->json, "Print JSON");
  sub->callback([args] { run(*args); });
}

}  // namespace speleo::sim::cli
