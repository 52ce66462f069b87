// speleo-sim truth: ground-truth voxels and the coverage of a flight.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <iostream>
#include <memory>

#include "cli_common.hpp"
#include "commands.hpp"
#include "speleo/io/ply_writer.hpp"
#include "speleo/sim/coverage.hpp"
#include "speleo/sim/ground_truth.hpp"
#include "speleo/sim/tum_dataset.hpp"

namespace speleo::sim::cli {
namespace {

struct TruthArgs {
  WorldArgs world;
  CameraArgs camera;
  double resolution = 0.25;
  std::vector<std::string> seeds;
  std::string flight;
  std::size_t samples = 200000;
  std::string output;
  bool json = false;
};

void run(const TruthArgs& a) {
  const World world = a.world.load();
  const RayScene scene(world.mesh);
  GroundTruthOptions o;
  o.resolution_m = a.resolution;
  for (const auto& s : a.seeds) {
    const auto v = parse_numbers(s, 3, "--seed-point", "x,y,z");
    o.seeds.emplace_back(v[0], v[1], v[2]);
  }
  const VoxelGrid grid = ground_truth_voxels(world, scene, o);
  nlohmann::json j;
  j["world"] = world.source;
  j["resolution_m"] = grid.resolution_m;
  j["grid"] = {grid.size.x(), grid.size.y(), grid.size.z()};
  j["occupied_voxels"] = grid.count(VoxelState::occupied);
  j["free_voxels"] = grid.count(VoxelState::free);
  j["free_volume_m3"] = grid.volume(VoxelState::free);
  if (!a.flight.empty()) {
    std::filesystem::path f = a.flight;
    sensors::CameraIntrinsics k = a.camera.options().intrinsics;
    if (std::filesystem::is_directory(f)) {
      k = read_tum_dataset(f).intrinsics;
      f /= "groundtruth.txt";
    }
    CoverageTracker tracker(scene, sample_surface(world.mesh, a.samples), k);
    const auto poses = read_tum_trajectory(f);
    for (const auto& p : poses) tracker.add_view(DepthCamera::body_pose(p.pose));
    j["coverage"] = tracker.coverage();
    j["seen_area_m2"] = tracker.seen_area_m2();
    j["surface_area_m2"] = tracker.samples().total_area_m2;
    j["flight_poses"] = poses.size();
  }
  if (!a.output.empty()) {
    sensors::PointCloud pts;
    std::vector<io::Rgb> colours;
    for (int k = 0; k < grid.size.z(); ++k)
      for (int jy = 0; jy < grid.size.y(); ++jy)
        for (int i = 0; i < grid.size.x(); ++i) {
          const VoxelState s = grid.at(i, jy, k);
          if (s == VoxelState::outside) continue;
          pts.push_back(grid.centre(i, jy, k).cast<float>());
          colours.push_back(s == VoxelState::occupied ? io::Rgb{160, 160, 160} : io::Rgb{60, 120, 230});
        }
    io::write_ply(a.output, pts, &colours);
    j["output"] = a.output;
  }
  if (a.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    for (const auto& [key, value] : j.items()) std::cout << key << ": " << value.dump() << "\n";
  }
}

}  // namespace

void add_truth_command(CLI::App& app) {
  auto args = std::make_shared<TruthArgs>();
  CLI::App* sub = app.add_subcommand(
      "truth",
      "Ground-truth occupied and free voxels (free = enclosed and connected to a seed; see "
      "speleo/sim/ground_truth.hpp), and the surface coverage of a flight");
  args->world.add_to(*sub);
  args->camera.add_to(*sub, false);
  sub->add_option("--resolution", args->resolution, "Voxel size, m")->capture_default_str();
  sub->add_option("--seed-point", args->seeds, "A point x,y,z in the cave's free space (repeatable)");
  sub->add_option("--flight", args->flight,
                  "groundtruth.txt (optical poses) or a dataset folder: report coverage");
  sub->add_option("--samples", args->samples, "Surface points for coverage")->capture_default_str();
  sub->add_option("--output", args->output, "Write occupied (grey) and free (blue) voxel centres as PLY");
  sub->add_flag("--json", args->json, "Print JSON");
  sub->callback([args] { run(*args); });
}

}  // namespace speleo::sim::cli
