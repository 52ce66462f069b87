// speleo-occupancy-bench: OccupancyGrid::insert_points against octomap::OcTree::insertPointCloud
// (discretize = false) on the same rays, at the same resolution, in one process; thread CPU time.
//
// Two ray sets per resolution: the raw points of synthetic tunnel depth frames (320x240), and the paper's
// occupancy reconstruction: support-size points sampled from each frame's K-component GMM (timed with the
// sampling on our side, OctoMap given the same points ready-made). Every voxel of the window is then
// compared: OctoMap's node log-odds and occupied/free/unknown decision against ours.
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <octomap/OcTree.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "speleo/geometry/pose.hpp"
#include "speleo/gmm/em_fit.hpp"
#include "speleo/occupancy/gmm_sampler.hpp"
#include "speleo/occupancy/gmm_update.hpp"
#include "speleo/occupancy/occupancy_grid.hpp"
#include "speleo/sensors/pinhole_camera.hpp"
#include "speleo/sensors/synthetic_tunnel.hpp"

namespace {

using speleo::occupancy::OccupancyGrid;
using speleo::occupancy::VoxelKey;

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Frame {
  Eigen::Vector3f origin;
  std::vector<Eigen::Vector3f> points;
  speleo::gmm::GaussianMixture mixture;  // filled when the GMM scenario runs
  octomap::Pointcloud cloud;             // the points as OctoMap takes them
};

octomap::Pointcloud to_octomap(const std::vector<Eigen::Vector3f>& points) {
  octomap::Pointcloud cloud;
  cloud.reserve(points.size());
  for (const auto& p : points) cloud.push_back(p.x(), p.y(), p.z());
  return cloud;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// A window on the lattice anchored at 0 (OctoMap's boundaries) holding every point and origin.
OccupancyGrid make_grid(const std::vector<Frame>& frames, double resolution) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e30), hi = Eigen::Vector3d::Constant(-1e30);
  for (const Frame& f : frames) {
    lo = lo.cwiseMin(f.origin.cast<double>());
    hi = hi.cwiseMax(f.origin.cast<double>());
    for (const auto& p : f.points) {
      lo = lo.cwiseMin(p.cast<double>());
      hi = hi.cwiseMax(p.cast<double>());
    }
  }
  speleo::occupancy::OccupancyGridOptions o;
  o.resolution = resolution;
  const speleo::occupancy::Lattice lattice(resolution);
  const VoxelKey kmin = lattice.key(lo) - VoxelKey::Constant(2),
                 kmax = lattice.key(hi) + VoxelKey::Constant(2);
  for (int i = 0; i < 3; ++i) o.dims[i] = static_cast<std::uint32_t>(kmax[i] - kmin[i] + 1);
  OccupancyGrid grid(o);
  grid.move_to(kmin);
  return grid;
}

struct Decisions {
  std::size_t checked = 0;          ///< voxels known to OctoMap or to the grid
  std::size_t identical = 0;        ///< same occupied / free / unknown
  std::size_t identical_value = 0;  ///< same log-odds, bit for bit
  std::size_t outside = 0;          ///< OctoMap voxels outside the window (counted as mismatches)
  std::size_t occupied = 0, free = 0;
};

/// Every voxel of every OctoMap leaf (pruned leaves expanded) and every voxel the grid knows.
Decisions compare(const OccupancyGrid& grid, const octomap::OcTree& tree) {
  using speleo::occupancy::Occupancy;
  Decisions d;
  std::vector<std::uint8_t> seen(grid.size(), 0);
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const octomap::OcTreeKey base = it.getIndexKey();
    const int n = 1 << (tree.getTreeDepth() - it.getDepth());
    const float value = it->getLogOdds();
    const Occupancy theirs = tree.isNodeOccupied(*it) ? Occupancy::occupied : Occupancy::free;
    for (int dz = 0; dz < n; ++dz) {
      for (int dy = 0; dy < n; ++dy) {
        for (int dx = 0; dx < n; ++dx) {
          ++d.checked;
          d.occupied += theirs == Occupancy::occupied;
          d.free += theirs == Occupancy::free;
          const VoxelKey k(base[0] + dx - 32768, base[1] + dy - 32768, base[2] + dz - 32768);
          const auto idx = grid.index_of_key(k);
          if (!idx) {
            ++d.outside;
            continue;
          }
          seen[*idx] = 1;
          d.identical_value += grid.log_odds(*idx) == value;
          d.identical += grid.occupancy(*idx) == theirs;
        }
      }
    }
  }
  for (std::uint32_t i = 0; i < grid.size(); ++i) {
    if (seen[i] || grid.log_odds(i) == 0.0f) continue;
    ++d.checked;
    d.identical += grid.occupancy(i) == Occupancy::unknown;
  }
  return d;
}

struct Options {
  std::vector<double> resolutions = {0.05, 0.1, 0.2};
  int frames = 2;
  int repeats = 5;
  int components = 100;
  double max_range = -1.0;
  bool skip_gmm = false;
  std::string output;
};

/// Times both inserters on the same rays; @p gmm: ours samples from each frame's mixture as it goes.
nlohmann::json run_case(std::vector<Frame>& frames, double resolution, const Options& opt, bool gmm) {
  std::size_t rays = 0;
  for (const Frame& f : frames) rays += f.points.size();
  std::vector<double> ours_s, octo_s;
  OccupancyGrid last = make_grid(frames, resolution);
  std::unique_ptr<octomap::OcTree> last_tree;
  speleo::occupancy::InsertOptions insert;
  insert.max_range = opt.max_range;
  speleo::occupancy::GmmUpdateOptions gmm_options;
  gmm_options.max_range = opt.max_range;
  for (int r = 0; r < opt.repeats; ++r) {
    OccupancyGrid grid = make_grid(frames, resolution);
    auto tree = std::make_unique<octomap::OcTree>(resolution);
    // Alternate which goes first so that neither always meets a cold cache.
    const auto time_ours = [&] {
      std::mt19937_64 rng(1000);
      const double t0 = thread_cpu_seconds();
      for (const Frame& f : frames) {
        if (gmm) {
          (void)speleo::occupancy::update_from_gmm(grid, f.mixture, f.origin.cast<double>(), rng,
                                                   gmm_options);
        } else {
          (void)grid.insert_points(f.origin, f.points, insert);
        }
      }
      ours_s.push_back(thread_cpu_seconds() - t0);
    };
    const auto time_octomap = [&] {
      const double t0 = thread_cpu_seconds();
      for (const Frame& f : frames)
        tree->insertPointCloud(f.cloud, octomap::point3d(f.origin.x(), f.origin.y(), f.origin.z()),
                               opt.max_range);
      octo_s.push_back(thread_cpu_seconds() - t0);
    };
    if (r % 2) {
      time_octomap();
      time_ours();
    } else {
      time_ours();
      time_octomap();
    }
    if (r + 1 == opt.repeats) {
      last = std::move(grid);
      last_tree = std::move(tree);
    }
  }
  const Decisions d = compare(last, *last_tree);
  const double ours = median(ours_s), octo = median(octo_s);
  nlohmann::json j;
  j["resolution_m"] = resolution;
  j["rays"] = rays;
  j["grid_dims"] = last.dims();
  j["repeats"] = opt.repeats;
  j["speleo"] = {{"cpu_s_median", ours},
                 {"cpu_s_min", *std::min_element(ours_s.begin(), ours_s.end())},
                 {"rays_per_s", static_cast<double>(rays) / ours},
                 {"includes", gmm ? "GMM sampling + raytracing" : "raytracing"}};
  j["octomap"] = {{"cpu_s_median", octo},
                  {"cpu_s_min", *std::min_element(octo_s.begin(), octo_s.end())},
                  {"rays_per_s", static_cast<double>(rays) / octo},
                  {"call", "OcTree::insertPointCloud(discretize=false)"}};
  j["speedup"] = octo / ours;
  j["decisions"] = {{"checked_voxels", d.checked},
                    {"identical", d.identical},
                    {"identical_log_odds", d.identical_value},
                    {"mismatched", d.checked - d.identical},
                    {"octomap_occupied", d.occupied},
                    {"octomap_free", d.free}};
  return j;
}

int run(const Options& opt) {
  const speleo::sensors::PinholeCamera camera(speleo::sensors::CameraIntrinsics::kinect().decimated(2));
  const std::vector<Eigen::Vector3f> base =
      camera.to_points(speleo::sensors::SyntheticTunnel().render(camera));
  std::vector<Frame> frames;
  for (int i = 0; i < opt.frames; ++i) {
    // A robot flying down the tunnel: frame 0 from a lattice corner (ties), the rest from off-lattice poses.
    const speleo::geometry::Pose pose =
        speleo::geometry::Pose::from_xyz_rpy(0.05 * i, -0.03 * i, 0.4 * i, 0.02 * i, 0.03 * i, 0.1 * i);
    Frame f;
    f.origin = pose.translation().cast<float>();
    f.points.reserve(base.size());
    for (const auto& p : base) f.points.push_back(pose.apply(p.cast<double>()).cast<float>());
    frames.push_back(std::move(f));
  }

  nlohmann::json out;
  out["tool"] = "speleo-occupancy-bench";
  out["clock"] = "CLOCK_THREAD_CPUTIME_ID, median of repeats";
  out["frame"] = {{"source", "SyntheticTunnel, kinect().decimated(2)"},
                  {"width", camera.intrinsics().width},
                  {"height", camera.intrinsics().height},
                  {"frames", opt.frames},
                  {"max_range", opt.max_range}};
  nlohmann::json depth = nlohmann::json::array();
  for (Frame& f : frames) f.cloud = to_octomap(f.points);
  for (const double res : opt.resolutions) {
    depth.push_back(run_case(frames, res, opt, false));
    std::cerr << "depth frame, " << res << " m: done\n";
  }
  out["depth_frames"] = depth;

  if (!opt.skip_gmm) {
    speleo::gmm::EmOptions em;
    em.components = opt.components;
    speleo::gmm::GmmFitter fitter(em);
    std::mt19937_64 rng(1000);
    for (Frame& f : frames) {
      f.mixture = fitter.fit(f.points).mixture;
      // The same points ours will sample (same seed, same order), handed to OctoMap ready-made.
      f.points = speleo::occupancy::GmmSampler(f.mixture).sample(f.mixture.support_size(), rng);
      f.cloud = to_octomap(f.points);
    }
    nlohmann::json samples = nlohmann::json::array();
    for (const double res : opt.resolutions) {
      samples.push_back(run_case(frames, res, opt, true));
      std::cerr << "GMM samples, " << res << " m: done\n";
    }
    out["gmm_samples"] = samples;
    out["gmm_samples_note"] = "K=" + std::to_string(opt.components) +
                              " per frame, support-size samples; speleo's time includes the sampling";
  }

  const std::string text = out.dump(2);
  std::cout << text << "\n";
  if (!opt.output.empty()) {
    std::ofstream file(opt.output);
    file << text << "\n";
    if (!file) {
      std::cerr << "speleo-occupancy-bench: cannot write " << opt.output << "\n";
      return 1;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"speleo-occupancy-bench: insert_points vs OctoMap insertPointCloud on the same rays"};
  Options opt;
  app.add_option("--resolution", opt.resolutions, "voxel sizes, metres")->check(CLI::PositiveNumber);
  app.add_option("--frames", opt.frames, "tunnel frames (about 76.8k rays each)")->check(CLI::Range(1, 100));
  app.add_option("--repeats", opt.repeats, "timed repeats (median reported)")->check(CLI::Range(1, 1000));
  app.add_option("--components", opt.components, "K of each frame's GMM")->check(CLI::Range(1, 65535));
  app.add_option("--max-range", opt.max_range, "metres (< 0: no limit)");
  app.add_flag("--skip-gmm", opt.skip_gmm, "raw depth rays only");
  app.add_option("--output", opt.output, "also write the JSON here");
  CLI11_PARSE(app, argc, argv);
  try {
    return run(opt);
  } catch (const std::exception& e) {
    std::cerr << "speleo-occupancy-bench: " << e.what() << "\n";
    return 1;
  }
}
