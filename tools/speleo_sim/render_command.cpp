// speleo-sim render: one depth frame from a camera body pose.
#include <iostream>
#include <memory>

#include "cli_common.hpp"
#include "commands.hpp"
#include "speleo/io/ply_writer.hpp"
#include "speleo/io/png_depth.hpp"
#include "speleo/sim/depth_camera.hpp"

namespace speleo::sim::cli {
namespace {

struct RenderArgs {
  WorldArgs world;
  CameraArgs camera;
  std::string pose;
  double depth_scale = 1000.0;
  std::string output;
  std::string cloud;
};

void run(const RenderArgs& a) {
  const geometry::Pose pose = parse_pose(a.pose);
  const DepthCameraOptions options = a.camera.options();
  check_depth_scale(a.depth_scale, options.intrinsics.max_range);
  const World world = a.world.load();
  const RayScene scene(world.mesh);
  const DepthCamera camera(scene, options);
  const sensors::DepthImage image = camera.render(pose);
  io::write_depth_png(a.output, image, a.depth_scale);
  if (!a.cloud.empty()) {
    const sensors::OrganisedCloud cloud =
        sensors::PinholeCamera(options.intrinsics).to_organised_cloud(image);
    io::write_ply(a.cloud, cloud.valid_points());
  }
  float lo = 0, hi = 0;
  bool any = false;
  for (float z : image.depth_m) {
    if (z <= 0.0f) continue;
    lo = any ? std::min(lo, z) : z;
    hi = any ? std::max(hi, z) : z;
    any = true;
  }
  std::cout << "wrote " << a.output << ": " << image.width << "x" << image.height << ", "
            << image.valid_count() << " pixels with a return";
  if (any) std::cout << ", depth " << lo << ".." << hi << " m";
  std::cout << ", depth scale " << a.depth_scale << " per m\n";
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* sub = app.add_subcommand(
      "render",
      "Render one 16-bit depth PNG. The pose is the camera body (x forward, y left, z up; roll-pitch-yaw in "
      "radians); the image is in the optical frame (z forward, x right, y down).");
  args->world.add_to(*sub);
  args->camera.add_to(*sub);
  sub->add_option("--pose", args->pose, "Camera body pose x,y,z,roll,pitch,yaw (m, rad)")->required();
  sub->add_option("--depth-scale", args->depth_scale, "PNG units per metre (1000 = mm; TUM uses 5000)")
      ->capture_default_str();
  sub->add_option("--output", args->output, "Depth PNG to write")->required();
  sub->add_option("--cloud", args->cloud, "Also write the valid points (optical frame) as a binary PLY");
  sub->callback([args] { run(*args); });
}

}  // namespace speleo::sim::cli
