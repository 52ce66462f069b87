// speleo-sim map: a top-down picture of a world, optionally with a flight drawn on it.
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli_common.hpp"
#include "commands.hpp"
#include "speleo/sim/top_map.hpp"
#include "speleo/sim/tum_dataset.hpp"

namespace speleo::sim::cli {
namespace {

struct MapArgs {
  WorldArgs world;
  std::string output;
  std::string flight;
  double resolution = 0.0;
};

void run(const MapArgs& a) {
  std::vector<Eigen::Vector3d> path;
  if (!a.flight.empty()) {
    std::filesystem::path f = a.flight;
    if (std::filesystem::is_directory(f)) f /= "groundtruth.txt";
    for (const auto& p : read_tum_trajectory(f)) path.push_back(p.pose.translation());
  }
  const World w = a.world.load();
  TopMapOptions o;
  o.resolution_m = a.resolution;
  TopMap map = render_top_map(w.mesh, o);
  if (!path.empty()) draw_path(map, path);
  write_png(a.output, map.image);
  std::cout << "wrote " << a.output << ": " << map.image.width << "x" << map.image.height << " px, "
            << map.resolution_m << " m/px, floor height " << map.z_min << " (blue) .. " << map.z_max
            << " m (red)";
  if (!path.empty()) std::cout << ", flight of " << path.size() << " poses";
  std::cout << "\n";
}

}  // namespace

void add_map_command(CLI::App& app) {
  auto args = std::make_shared<MapArgs>();
  CLI::App* sub = app.add_subcommand("map", "Top-down height-coded PNG of a world (north up)");
  args->world.add_to(*sub);
  sub->add_option("--output", args->output, "PNG to write")->required();
  sub->add_option("--flight", args->flight, "groundtruth.txt (TUM) or a dataset folder to draw");
  sub->add_option("--resolution", args->resolution, "Metres per pixel (default: longer side 1024 px)");
  sub->callback([args] { run(*args); });
}

}  // namespace speleo::sim::cli
