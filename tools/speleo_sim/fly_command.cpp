// speleo-sim fly: a scripted flight recorded as a TUM RGB-D layout dataset.
#include <iostream>
#include <memory>

#include "cli_common.hpp"
#include "commands.hpp"
#include "speleo/sim/flight.hpp"

namespace speleo::sim::cli {
namespace {

struct FlyArgs {
  WorldArgs world;
  CameraArgs camera;
  std::string waypoints;
  double rate = 10.0;
  double depth_scale = 5000.0;
  double start_time = 0.0;
  std::string output;
  bool force = false;
};

void run(const FlyArgs& a) {
  const FlightPlan plan = read_flight_plan(a.waypoints);
  const DepthCameraOptions options = a.camera.options();
  check_depth_scale(a.depth_scale, options.intrinsics.max_range);
  const std::vector<StampedPose> poses = plan_trajectory(plan, a.rate, a.start_time);
  const World world = a.world.load();
  const RayScene scene(world.mesh);
  const DepthCamera camera(scene, options);
  RecordOptions ro;
  ro.depth_scale = a.depth_scale;
  ro.world_spec = a.world.world;
  ro.overwrite = a.force;
  record_dataset(a.output, camera, poses, ro);
  double length = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i) length += poses[i].pose.distance_to(poses[i - 1].pose);
  std::cout << "wrote " << a.output << ": " << poses.size() << " frames at " << a.rate << " Hz, "
            << (poses.back().timestamp - poses.front().timestamp) << " s, " << length << " m flown\n";
}

}  // namespace

void add_fly_command(CLI::App& app) {
  auto args = std::make_shared<FlyArgs>();
  CLI::App* sub = app.add_subcommand(
      "fly",
      "Fly through YAML waypoints (<= 2 m/s xy, <= 1 m/s toward unknown, <= 0.25 m/s z, <= 0.5 rad/s yaw) "
      "and write a TUM RGB-D layout folder: depth/*.png, depth.txt, groundtruth.txt, camera.yaml");
  args->world.add_to(*sub);
  args->camera.add_to(*sub);
  sub->add_option("--waypoints", args->waypoints, "Waypoint YAML (see speleo/sim/flight.hpp)")->required();
  sub->add_option("--rate", args->rate, "Frames per second of flight time")->capture_default_str();
  sub->add_option("--depth-scale", args->depth_scale, "PNG units per metre (TUM: 5000)")
      ->capture_default_str();
  sub->add_option("--start-time", args->start_time, "Timestamp of the first frame, s")->capture_default_str();
  sub->add_option("--output", args->output, "Dataset folder to create")->required();
  sub->add_flag("--force", args->force, "Replace an existing output folder");
  sub->callback([args] { run(*args); });
}

}  // namespace speleo::sim::cli
