#include "mission_evaluate.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "machine_info.hpp"
#include "mission_results.hpp"
#include "mission_run_compare.hpp"
#include "progress_bar.hpp"
#include "speleo/baselines/octomap_baseline.hpp"
#include "speleo/baselines/og_codec.hpp"
#include "speleo/gmm/compact_codec.hpp"
#include "speleo/gmm/em_fit.hpp"
#include "speleo/gmm/wire_size.hpp"
#include "speleo/io/atomic_file.hpp"
#include "speleo/mission/mission_options.hpp"
#include "speleo/occupancy/sparse_occupancy_map.hpp"
#include "speleo/sensors/frustum.hpp"
#include "speleo/sensors/keyframe_selector.hpp"
#include "speleo/sensors/pinhole_camera.hpp"
#include "speleo/sim/depth_camera.hpp"
#include "speleo/sim/flight.hpp"
#include "speleo/sim/ground_truth.hpp"
#include "speleo/sim/ray_scene.hpp"
#include "speleo/sim/world.hpp"

namespace speleo::bench {
namespace {

using baselines::VoxelSet;
using mission_eval::Message;
using occupancy::KeyedLogOdds;
using occupancy::SparseOccupancyMap;
using occupancy::VoxelKey;

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// Kinect's field of view at the mission's size, as robot_agent's frame source builds it.
sensors::CameraIntrinsics intrinsics_of(const mission::MissionOptions& m) {
  sensors::CameraIntrinsics k;
  k.width = m.camera_width;
  k.height = m.camera_height;
  k.fx = 525.0 * m.camera_width / 640.0;
  k.fy = 525.0 * m.camera_height / 480.0;
  k.cx = 319.5 * m.camera_width / 640.0;
  k.cy = 239.5 * m.camera_height / 480.0;
  k.min_range = m.camera_min_range;
  k.max_range = m.camera_max_range;
  k.validate();
  return k;
}

/// The flight plan robot_agent reads from the per-robot config (waypoints in the mission frame).
sim::FlightPlan plan_of(const mission::MissionRobot& r) {
  sim::FlightPlan plan;
  plan.camera_pitch = r.camera_pitch;
  for (const auto& v : r.waypoints) {
    sim::Waypoint w;
    w.position = Eigen::Vector3d(v[0], v[1], v[2]);
    if (v.size() == 4) w.yaw = v[3];
    plan.waypoints.push_back(w);
  }
  return plan;
}

geometry::Pose pose_of(const std::array<double, 6>& t) {
  return geometry::Pose::from_xyz_rpy(t[0], t[1], t[2], t[3], t[4], t[5]);
}

baselines::OctoMapOptions octomap_options(double resolution, double max_range) {
  baselines::OctoMapOptions o;  // octomap::OcTree's sensor model, as map_options
  o.resolution = resolution;
  o.max_range = max_range;
  return o;
}

occupancy::OccupancyGridOptions map_options(double resolution) {
  occupancy::OccupancyGridOptions o;  // OctoMap's sensor model, lattice anchored at 0
  o.resolution = resolution;
  return o;
}

/// A keyframe as the receivers decode it, in the mission frame.
struct KeyframeRecord {
  double time_s = 0.0;
  std::uint32_t robot = 0;
  gmm::GaussianMixture mixture;  ///< decoded from the paper form, moved into the mission frame
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
};

/// Bytes of the OG change set of one batch's changes: the window is the changes' bounding box.
std::uint64_t og_change_set_bytes(const std::vector<KeyedLogOdds>& changes, double resolution) {
  VoxelKey lo = changes.front().key, hi = lo;
  for (const auto& c : changes) {
    lo = lo.cwiseMin(c.key);
    hi = hi.cwiseMax(c.key);
  }
  occupancy::ChangeSet cs;
  cs.resolution = resolution;
  cs.offset = lo;
  for (int i = 0; i < 3; ++i)
    cs.dims[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(hi[i] - lo[i] + 1);
  cs.cells.reserve(changes.size());
  for (const auto& c : changes) {
    const VoxelKey l = c.key - lo;
    cs.cells.push_back(
        {static_cast<std::uint32_t>(l.x()) + cs.dims[0] * (static_cast<std::uint32_t>(l.y()) +
                                                           cs.dims[1] * static_cast<std::uint32_t>(l.z())),
         c.log_odds});
  }
  return baselines::encode_og_change_set(cs).size();
}

/// Bytes of the OM change set: the .ot stream of an OcTree holding exactly the batch's changed voxels.
std::uint64_t om_change_set_bytes(const std::vector<KeyedLogOdds>& changes, double resolution) {
  return baselines::octomap_stream_bytes(changes, resolution);
}

VoxelSet occupied_of(const SparseOccupancyMap& map) {
  VoxelSet s;
  for (const auto& v : map.known_voxels()) {
    if (map.classify(v.log_odds) == occupancy::Occupancy::occupied)
      s.keys.push_back(baselines::pack_key(v.key.x(), v.key.y(), v.key.z()));
  }
  s.normalise();
  return s;
}

void merge_into(VoxelSet& into, const VoxelSet& more) {
  into.keys.insert(into.keys.end(), more.keys.begin(), more.keys.end());
  into.normalise();
}

/// What the flight of every robot leaves per resolution before scoring.
struct ResolutionState {
  double resolution = 0.0;
  VoxelSet seen;           ///< voxels a noise-free ray ended in (all robots)
  bool om_insert = false;  ///< OM's trees by insertPointCloud (else rebuilt from the change sets)
  VoxelSet og_occupied;    ///< union of the robots' final OG maps
  VoxelSet om_occupied;    ///< union of the robots' final OcTrees' occupied voxels
  mission_eval::ResolutionResult result;
};

struct Simulation {
  const mission::MissionOptions& mission;
  const sim::World& world;
  const sim::RayScene& scene;
  std::vector<ResolutionState>& states;
  std::vector<KeyframeRecord>& keyframes;
  mission_eval::MissionResults& results;
  ProgressBar& bar;
  std::map<std::string, double> cpu_s;

  void fly(const mission::MissionRobot& robot);
};

void Simulation::fly(const mission::MissionRobot& robot) {
  const sensors::CameraIntrinsics k = intrinsics_of(mission);
  sim::DepthCameraOptions co;
  co.intrinsics = k;
  co.noise.enabled = mission.camera_noise;
  co.noise.seed = robot.id + 1;  // as deploy/mission's robot config
  const sim::DepthCamera camera(scene, co);
  co.noise.enabled = false;
  const sim::DepthCamera truth_camera(scene, co);
  const sensors::PinholeCamera pinhole(k);
  const std::vector<sim::StampedPose> poses = sim::plan_trajectory(plan_of(robot), robot.rate_hz);
  const geometry::Pose start = pose_of(robot.start_transform);
  const geometry::Pose start_inverse = start.inverse();

  gmm::EmOptions em;  // as robot_agent's RobotApp
  em.components = mission.components;
  em.max_iterations = mission.max_iterations;
  em.seed = robot.id + 1;
  gmm::GmmFitter fitter(em);
  sensors::KeyframeSelectorOptions ko;
  ko.lambda = mission.lambda;
  sensors::KeyframeSelector selector(ko);

  std::vector<SparseOccupancyMap> maps;
  std::vector<std::optional<baselines::OctoMapModel>> trees(states.size());
  for (std::size_t s = 0; s < states.size(); ++s) {
    maps.emplace_back(map_options(states[s].resolution));
    if (states[s].om_insert) trees[s].emplace(octomap_options(states[s].resolution, mission.grid_max_range));
  }
  occupancy::InsertOptions io;
  io.max_range = mission.grid_max_range;

  mission_eval::RobotSummary summary;
  summary.id = robot.id;
  summary.start_s = robot.start_delay_s;
  sensors::DepthImage depth, truth_depth;
  std::vector<Eigen::Vector3f> world_points;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    double t0 = thread_cpu_seconds();
    const double time_s = robot.start_delay_s + (poses[i].timestamp - poses.front().timestamp);
    summary.end_s = time_s;
    ++summary.frames;
    camera.render(poses[i].pose, i, depth);
    truth_camera.render(poses[i].pose, i, truth_depth);
    const geometry::Pose optical_world = sim::DepthCamera::optical_pose(poses[i].pose);
    const sensors::PointCloud points = pinhole.to_points(depth);
    const sensors::PointCloud truth_points = pinhole.to_points(truth_depth);
    cpu_s["render"] += thread_cpu_seconds() - t0;

    // GMM keyframes, as RobotApp::process_frame decides them (the fit is stateless, so only keyframes fit).
    t0 = thread_cpu_seconds();
    const geometry::Pose optical_map = start_inverse * optical_world;
    if (points.size() < static_cast<std::size_t>(4 * mission.components)) {
      ++summary.frames_skipped;
    } else if (selector.consider(sensors::Frustum(k, optical_map)).is_keyframe) {
      const gmm::FitResult fit = fitter.fit(points);
      const gmm::KeyframeGmm kf{fit.mixture.transformed(optical_map), optical_map};
      const std::vector<std::uint8_t> paper = gmm::encode_paper(kf);
      const std::vector<std::uint8_t> compact = gmm::encode_compact(kf);
      results.gmm_paper.push_back({time_s, robot.id, paper.size()});
      results.gmm_compact.push_back({time_s, robot.id, compact.size()});
      const gmm::DecodeResult decoded = gmm::decode_paper(paper);
      if (!decoded)
        throw std::runtime_error("evaluate --mission: paper form does not decode: " + decoded.error);
      keyframes.push_back({time_s, robot.id, decoded.value->mixture.transformed(start),
                           start.apply(decoded.value->sensor_pose.translation()).cast<float>()});
      ++summary.keyframes;
    }
    cpu_s["gmm_fit"] += thread_cpu_seconds() - t0;

    // OG and OM: every frame's rays into the robot's own map; each batch's changes are one change set.
    const Eigen::Matrix3f r = optical_world.rotation().cast<float>();
    const Eigen::Vector3f t = optical_world.translation().cast<float>();
    world_points.resize(points.size());
    for (std::size_t p = 0; p < points.size(); ++p) world_points[p] = r * points[p] + t;
    for (std::size_t s = 0; s < states.size(); ++s) {
      t0 = thread_cpu_seconds();
      (void)maps[s].insert_points(t, world_points, io);
      cpu_s["og_raytrace"] += thread_cpu_seconds() - t0;
      if (trees[s]) {
        t0 = thread_cpu_seconds();
        trees[s]->insert_scan(t, world_points);
        cpu_s["om_insert"] += thread_cpu_seconds() - t0;
      }
      // Ground truth seen by the flight: voxels of the noise-free returns.
      const occupancy::Lattice& lattice = maps[s].lattice();
      for (const auto& p : truth_points) {
        if (!(p.norm() <= mission.grid_max_range)) continue;  // beyond what a map records as a hit
        const VoxelKey key = lattice.key(Eigen::Vector3f(r * p + t));
        states[s].seen.keys.push_back(baselines::pack_key(key.x(), key.y(), key.z()));
      }
      if (i % 16 == 15) states[s].seen.normalise();
      const auto& changes = maps[s].last_changes();
      if (changes.empty()) continue;
      t0 = thread_cpu_seconds();
      states[s].result.og.messages.push_back(
          {time_s, robot.id, og_change_set_bytes(changes, states[s].resolution)});
      cpu_s["og_encode"] += thread_cpu_seconds() - t0;
      t0 = thread_cpu_seconds();
      states[s].result.om.messages.push_back(
          {time_s, robot.id, om_change_set_bytes(changes, states[s].resolution)});
      cpu_s["om_encode"] += thread_cpu_seconds() - t0;
    }
    bar.step("robot " + std::to_string(robot.id) + " frame " + std::to_string(i + 1) + "/" +
             std::to_string(poses.size()));
  }
  // Each robot's final maps: the OG map, and OM's own OcTree (by insertPointCloud, or rebuilt from the
  // change sets: every voxel's last value is what a receiver's tree ends with), each scored on its own.
  for (std::size_t s = 0; s < states.size(); ++s) {
    double t0 = thread_cpu_seconds();
    states[s].seen.normalise();
    const std::vector<KeyedLogOdds> known = maps[s].known_voxels();
    VoxelSet og_own = occupied_of(maps[s]);
    merge_into(states[s].og_occupied, og_own);
    states[s].result.og_by_robot[robot.id] = std::move(og_own);
    states[s].result.og.final_model_bytes += baselines::og_bytes(known.size());
    states[s].result.om.final_model_bytes += baselines::octomap_stream_bytes(known, states[s].resolution);
    maps[s] = SparseOccupancyMap(map_options(states[s].resolution));  // free it
    cpu_s["final_maps"] += thread_cpu_seconds() - t0;
    t0 = thread_cpu_seconds();
    if (!trees[s]) {
      trees[s].emplace(octomap_options(states[s].resolution, mission.grid_max_range));
      if (const std::size_t refused = trees[s]->set_voxels(known); refused != 0)
        throw std::runtime_error("robot " + std::to_string(robot.id) + ": " + std::to_string(refused) +
                                 " voxels outside OctoMap's key range at " + states[s].result.label + " m");
    }
    VoxelSet om_own = trees[s]->occupied_voxels();
    merge_into(states[s].om_occupied, om_own);
    states[s].result.om_by_robot[robot.id] = std::move(om_own);
    states[s].result.om.tree_stream_bytes += trees[s]->serialise().size();
    trees[s].reset();
    cpu_s[states[s].om_insert ? "om_tree_final" : "om_tree_rebuild"] += thread_cpu_seconds() - t0;
    bar.step("robot " + std::to_string(robot.id) + " final maps " + states[s].result.label + " m");
  }
  results.robots.push_back(summary);
}

/// GMM occupancy at one resolution: every keyframe (time order) sampled and raytraced into one map.
VoxelSet gmm_occupied(const std::vector<KeyframeRecord>& keyframes, double resolution, std::uint64_t seed,
                      double max_range) {
  SparseOccupancyMap map(map_options(resolution));
  std::mt19937_64 rng(seed);
  occupancy::InsertOptions io;
  io.max_range = max_range;
  for (const auto& kf : keyframes) {
    const std::vector<Eigen::Vector3f> samples = kf.mixture.sample(kf.mixture.support_size(), rng);
    (void)map.insert_points(kf.origin, samples, io);
  }
  return occupied_of(map);
}

std::string label_of(double r) {
  std::ostringstream s;
  s << r;
  return s.str();
}

}  // namespace

int run_mission_evaluate(const MissionEvaluateOptions& options) {
  const double cpu0 = thread_cpu_seconds();
  if (options.resolutions.empty()) throw std::invalid_argument("--resolutions: at least one");
  for (double r : options.resolutions) {
    if (!(std::isfinite(r) && r >= 0.005 && r <= 10.0))
      throw std::invalid_argument("--resolutions: each within [0.005, 10] m");
  }
  if (!(options.link_bits_per_second > 0.0)) throw std::invalid_argument("--link-bps: must be positive");
  const mission::MissionOptions m = mission::load_mission(options.mission);
  std::optional<mission_eval::MissionRun> mission_run;
  std::vector<double> resolutions = options.resolutions;
  if (!options.run.empty()) {
    mission_run = mission_eval::read_mission_run(options.run);
    const bool listed = std::any_of(resolutions.begin(), resolutions.end(),
                                    [&](double r) { return std::abs(r - mission_run->resolution) < 1e-9; });
    if (mission_run->method != "gmm" && !listed) resolutions.push_back(mission_run->resolution);
  }
  nlohmann::json end_to_end;
  if (m.robots.empty()) throw std::invalid_argument(options.mission.string() + ": robots: none");
  for (std::size_t i = 0; i < m.robots.size(); ++i) {
    const auto& r = m.robots[i];
    if (r.input_kind != "flight")
      throw std::invalid_argument(options.mission.string() + ": robots[" + std::to_string(i) +
                                  "].input.kind: evaluate --mission needs flights (the simulator's ground "
                                  "truth), got '" +
                                  r.input_kind + "'");
    if (r.world != m.robots.front().world || r.skip_missing != m.robots.front().skip_missing)
      throw std::invalid_argument(options.mission.string() + ": robots[" + std::to_string(i) +
                                  "].input.world: every robot must fly in the same world");
  }
  sim::WorldLoadOptions wo;
  wo.skip_missing = m.robots.front().skip_missing;
  const sim::World world = sim::load_world(m.robots.front().world, wo);
  const sim::RayScene scene(world.mesh);

  std::size_t frames = 0;
  for (const auto& r : m.robots) frames += sim::plan_trajectory(plan_of(r), r.rate_hz).size();
  const std::size_t nres = resolutions.size();
  ProgressBar bar(frames + nres * (m.robots.size() + 2), !options.quiet);

  mission_eval::MissionResults results;
  results.mission = m.name;
  results.world = world.source;
  results.link_bits_per_second = options.link_bits_per_second;
  results.components = m.components;
  std::vector<ResolutionState> states(nres);
  for (std::size_t s = 0; s < nres; ++s) {
    states[s].resolution = resolutions[s];
    states[s].result.resolution = resolutions[s];
    states[s].result.label = label_of(resolutions[s]);
    states[s].om_insert = resolutions[s] >= options.om_insert_min_resolution;
  }
  std::vector<KeyframeRecord> keyframes;
  Simulation simulation{m, world, scene, states, keyframes, results, bar, {}};
  for (const auto& r : m.robots) simulation.fly(r);
  for (const auto& r : results.robots) results.flight_s = std::max(results.flight_s, r.end_s);
  std::stable_sort(keyframes.begin(), keyframes.end(), [](const KeyframeRecord& a, const KeyframeRecord& b) {
    return a.time_s < b.time_s || (a.time_s == b.time_s && a.robot < b.robot);
  });

  for (auto& s : states) {
    double t0 = thread_cpu_seconds();
    const std::vector<Eigen::Vector3i> mesh_keys = sim::occupied_voxel_keys(world.mesh, s.resolution);
    VoxelSet surface;
    surface.keys.reserve(mesh_keys.size());
    for (const auto& k : mesh_keys) surface.keys.push_back(baselines::pack_key(k.x(), k.y(), k.z()));
    surface.normalise();
    VoxelSet truth;
    std::set_intersection(surface.keys.begin(), surface.keys.end(), s.seen.keys.begin(), s.seen.keys.end(),
                          std::back_inserter(truth.keys));
    s.result.surface_voxels = surface.size();
    s.result.truth_voxels = truth.size();
    simulation.cpu_s["truth"] += thread_cpu_seconds() - t0;
    bar.step("ground truth " + s.result.label + " m");
    t0 = thread_cpu_seconds();
    const VoxelSet gmm = gmm_occupied(keyframes, s.resolution, options.seed, m.grid_max_range);
    simulation.cpu_s["gmm_reconstruct"] += thread_cpu_seconds() - t0;
    s.result.gmm = mission_eval::score_fidelity(gmm, surface, truth);
    s.result.og.fidelity = mission_eval::score_fidelity(s.og_occupied, surface, truth);
    s.result.om.fidelity = mission_eval::score_fidelity(s.om_occupied, surface, truth);
    s.result.om.tree = s.om_insert ? "insertPointCloud" : "change sets";
    s.result.om.occupancy_equals_og = s.om_occupied.keys == s.og_occupied.keys;
    if (mission_run && mission_run->method != "gmm" &&
        std::abs(s.resolution - mission_run->resolution) < 1e-9)
      end_to_end = mission_eval::compare_mission_run(*mission_run, results, &s.result, surface, truth);
    results.resolutions.push_back(std::move(s.result));
    s = ResolutionState{};
    bar.step("GMM occupancy " + results.resolutions.back().label + " m");
  }

  if (mission_run && mission_run->method == "gmm")
    end_to_end = mission_eval::compare_mission_run(*mission_run, results, nullptr, {}, {});
  std::filesystem::create_directories(options.output);
  const std::string markdown = mission_eval::write_mission_report(results, options.output);
  if (mission_run) {
    io::write_file_atomic(options.output / "end_to_end.json", end_to_end.dump(2) + "\n");
    std::cout << "end to end (" << options.run.string() << ", " << mission_run->method << "): "
              << (end_to_end["all_equal"].get<bool>() ? "every robot's messages (og/om: bytes and "
                                                        "received map too) equal the offline flight's"
                                                      : "DIFFERS from the offline flight")
              << " (end_to_end.json)\n";
  }
  if (!options.products.empty()) mission_eval::write_mission_products(results, options.products);
  nlohmann::json cpu = nlohmann::json::object();
  for (const auto& [what, s] : simulation.cpu_s) cpu[what] = s;
  nlohmann::json run = {{"command", "speleo-bench evaluate --mission"},
                        {"mission_file", options.mission.string()},
                        {"seed", options.seed},
                        {"thread_cpu_s", thread_cpu_seconds() - cpu0},
                        {"thread_cpu_s_by_stage", cpu},
                        {"threads", 1}};
  const MachineInfo machine = machine_info();
  run["machine"] = {{"cpu", machine.cpu}, {"cores", machine.cores}, {"compiler", machine.compiler}};
  run["date"] = machine.date_utc;
  io::write_file_atomic(options.output / "run.json", run.dump(2) + "\n");
  std::cout << markdown;
  return 0;
}

}  // namespace speleo::bench
