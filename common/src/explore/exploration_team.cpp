#include "speleo/explore/exploration_team.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <stdexcept>

#include "speleo/baselines/og_codec.hpp"
#include "speleo/explore/ground_contact.hpp"
#include "speleo/explore/team_coverage.hpp"
#include "speleo/gmm/wire_size.hpp"
#include "speleo/occupancy/gmm_update.hpp"
#include "speleo/planning/collision_checker.hpp"
#include "speleo/sensors/frustum.hpp"
#include "speleo/sensors/pinhole_camera.hpp"
#include "speleo/sim/depth_camera.hpp"

namespace speleo::explore {
namespace {

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("explore: " + field + " " + why);
}

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::uint64_t mix(std::uint64_t a, std::uint64_t b) {  // splitmix64 of a combination
  std::uint64_t z = a * 0x9E3779B97F4A7C15ull + b + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace

const char* to_string(ShareMethod method) {
  return method == ShareMethod::gmm ? "gmm" : "og";
}

ShareMethod parse_share_method(const std::string& name) {
  if (name == "gmm") return ShareMethod::gmm;
  if (name == "og") return ShareMethod::og;
  throw std::invalid_argument("explore: method '" + name + "' is not gmm or og");
}

TeamOptions::TeamOptions() {
  explorer.planner.budget = 40;
  grid.resolution = 0.2;
  grid.dims = {200, 200, 60};
  em.components = 100;
  em.max_iterations = 30;
}

void TeamOptions::validate() const {
  if (robots < 1 || robots > 16) bad("robots", "must be 1..16");
  if (!(rate_bytes_per_second > 0.0)) bad("rate_bytes_per_second", "must be > 0 (infinity: unlimited)");
  if (!(std::isfinite(og_queue_seconds) && og_queue_seconds > 0.0)) bad("og_queue_seconds", "must be > 0");
  if (og_packet_cells < 1) bad("og_packet_cells", "must be >= 1");
  if (!(std::isfinite(duration_s) && duration_s > 0.0)) bad("duration_s", "must be finite and > 0");
  if (!(std::isfinite(step_s) && step_s > 0.0 && step_s <= 1.0)) bad("step_s", "must be in (0, 1]");
  if (!(std::isfinite(frame_rate_hz) && frame_rate_hz > 0.0 && frame_rate_hz <= 1.0 / step_s)) {
    bad("frame_rate_hz", "must be in (0, 1 / step_s]");
  }
  if (pixel_stride < 1 || pixel_stride > 16) bad("pixel_stride", "must be 1..16");
  if (start_spacing_nodes < 1) bad("start_spacing_nodes", "must be >= 1");
  if (!(std::isfinite(sample_period_s) && sample_period_s >= step_s))
    bad("sample_period_s", "must be >= step_s");
  if (!(std::isfinite(camera_max_range_m) && camera_max_range_m > 0.5))
    bad("camera_max_range_m", "must be > 0.5");
  if (gmm_points < 1) bad("gmm_points", "must be >= 1");
  if (!(std::isfinite(body_radius_m) && body_radius_m > 0.0)) bad("body_radius_m", "must be > 0");
  explorer.validate();
  grid.validate();
  em.validate();
  keyframes.validate();
}

ExplorationWorld ExplorationWorld::load(const std::string& spec, double truth_resolution_m) {
  sim::World world = sim::load_world(spec);
  auto scene = std::make_unique<sim::RayScene>(world.mesh);
  sim::GroundTruthOptions gt;
  gt.resolution_m = truth_resolution_m;
  sim::VoxelGrid truth = sim::ground_truth_voxels(world, *scene, gt);
  ExplorationWorld out;
  out.world = std::move(world);
  out.scene = std::move(scene);
  out.truth = std::move(truth);
  return out;
}

ExplorationWorld ExplorationWorld::from(sim::World world, sim::VoxelGrid truth) {
  ExplorationWorld out;
  out.scene = std::make_unique<sim::RayScene>(world.mesh);
  out.world = std::move(world);
  out.truth = std::move(truth);
  return out;
}

/// One robot of the team.
struct Robot {
  Robot(std::uint32_t id_, const planning::FlatState& start, const TeamOptions& o,
        const LinkOptions& link_options)
      : id(id_),
        explorer(start,
                 [&] {
                   planning::ExplorerOptions e = o.explorer;
                   e.rank = {e.rank.priority, id_};
                   return e;
                 }()),
        grid([&] {
          occupancy::OccupancyGridOptions g = o.grid;
          g.centre = start.position;
          return g;
        }()),
        link(link_options),
        fitter([&] {
          gmm::EmOptions em = o.em;
          em.seed = mix(o.seed, id_);
          return em;
        }()),
        selector(o.keyframes),
        rng(mix(o.seed, 1000 + id_)) {
    result.id = id_;
    if (o.method == ShareMethod::og) grid.mark_changes();
  }

  std::uint32_t id;
  planning::Explorer explorer;
  occupancy::OccupancyGrid grid;
  LinkModel link;
  gmm::GmmFitter fitter;
  sensors::KeyframeSelector selector;
  std::mt19937_64 rng;
  std::map<std::uint64_t, std::vector<std::uint8_t>> payloads;  // accepted, not yet delivered
  std::uint64_t next_message = 0;
  std::vector<planning::TimedPosition> shared;
  double next_frame = 0.0;
  std::uint64_t frames = 0;
  RobotResult result;
};

struct ExplorationTeam::Impl {
  Impl(const ExplorationWorld& w, const TeamOptions& o)
      : world(w),
        options((o.validate(), o)),
        coverage(w.truth),
        camera(*w.scene,
               [&] {
                 sim::DepthCameraOptions c;
                 c.intrinsics.max_range = o.camera_max_range_m;
                 c.noise.enabled = o.camera_noise;
                 c.noise.seed = mix(o.seed, 77);
                 return c;
               }()),
        pinhole(camera.intrinsics()),
        cave(*w.scene, o.body_radius_m) {
    const auto& nodes = w.world.interior_points;
    const std::size_t last = 1 + (o.robots - 1) * static_cast<std::size_t>(o.start_spacing_nodes);
    if (nodes.size() < last + 2)
      bad("robots", "need more centreline nodes than the world has for the starts");
    LinkOptions link;
    link.rate_bytes_per_second = o.rate_bytes_per_second;
    if (o.method == ShareMethod::og)
      link =
          tbf_drop_queue(o.rate_bytes_per_second, o.og_queue_seconds, baselines::og_bytes(o.og_packet_cells));
    for (std::size_t i = 0; i < o.robots; ++i) {
      // Robot 0 (the highest rank) starts deepest in, the others behind it in rank order: each yields to
      // the robots ahead, which have no reason to turn back into it.
      const std::size_t k = 1 + (o.robots - 1 - i) * static_cast<std::size_t>(o.start_spacing_nodes);
      planning::FlatState s;
      s.position = nodes[k];
      s.yaw = std::atan2(nodes[k + 1].y() - nodes[k].y(), nodes[k + 1].x() - nodes[k].x());
      robots.push_back(std::make_unique<Robot>(static_cast<std::uint32_t>(i), s, o, link));
      robots.back()->shared = {{0.0, s.position}};
    }
    result.sent_bytes.resize(o.robots);
    result.received_bytes.resize(o.robots);
    sample();
  }

  void sample() {
    result.coverage.push_back({time, coverage.coverage()});
    for (std::size_t i = 0; i < robots.size(); ++i) {
      result.sent_bytes[i].push_back(robots[i]->link.transmitted_bytes());
      result.received_bytes[i].push_back(robots[i]->result.received_bytes);
      robots[i]->result.path.push_back(robots[i]->explorer.state().position);
    }
    next_sample = time + options.sample_period_s;
  }

  void deliver() {
    for (auto& sender : robots) {
      for (const Delivery& d : sender->link.advance(time)) {
        const auto it = sender->payloads.find(d.id);
        for (auto& peer : robots) {
          if (peer.get() == sender.get()) continue;
          peer->result.received_bytes += static_cast<double>(d.bytes);
          ++peer->result.received_messages;
          if (!apply(*peer, it->second)) ++peer->result.rejected_messages;
        }
        sender->payloads.erase(it);
      }
    }
  }

  /// Applies a peer's message to @p r's grid; false when the decoder refused it.
  bool apply(Robot& r, const std::vector<std::uint8_t>& bytes) {
    if (options.method == ShareMethod::gmm) {
      const gmm::DecodeResult kf = gmm::decode_paper(bytes);
      if (!kf) return false;
      occupancy::GmmUpdateOptions u;
      u.max_points = options.gmm_points;
      (void)occupancy::update_from_keyframe(r.grid, *kf.value, geometry::Pose(), r.rng, u);
      return true;
    }
    const baselines::OgDecodeResult cs =
        baselines::decode_og_change_set(bytes, {options.grid.resolution, options.grid.lattice_anchor});
    if (!cs) return false;
    const auto& dims = cs.value->dims;
    for (const occupancy::CellChange& c : cs.value->cells) {
      const std::uint32_t x = c.index % dims[0], y = (c.index / dims[0]) % dims[1],
                          z = c.index / (dims[0] * dims[1]);
      const occupancy::VoxelKey key = cs.value->offset + occupancy::VoxelKey(x, y, z);
      if (const auto index = r.grid.index_of_key(key)) r.grid.set_log_odds(*index, c.log_odds);
    }
    return true;
  }

  void keep_centred(Robot& r) {
    const Eigen::Vector3d d = r.explorer.state().position - r.grid.centre();
    if (d.head<2>().cwiseAbs().maxCoeff() > 2.0 || std::abs(d.z()) > 1.0)
      (void)r.grid.recentre(r.explorer.state().position);
  }

  void plan() {
    for (auto& r : robots) {  // rank order: ids ascending, one priority
      if (!r->explorer.replan_due()) continue;
      keep_centred(*r);
      std::vector<planning::PeerTrajectory> peers;
      for (auto& p : robots) {
        if (p.get() == r.get()) continue;
        peers.push_back({p->explorer.rank(), p->explorer.state().position, p->shared});
      }
      (void)r->explorer.replan(r->grid, peers, mix(options.seed, mix(r->id, cycles++)));
      r->shared = r->explorer.shared_trajectory();
    }
  }

  void frame(Robot& r) {
    keep_centred(r);
    const geometry::Pose body = r.explorer.state().body_pose();
    const geometry::Pose optical = sim::DepthCamera::optical_pose(body);
    camera.render(body, mix(r.id, r.frames++), image);
    const sensors::PointCloud local = pinhole.to_points(image);
    world_points.clear();
    sparse.clear();
    const std::size_t every = static_cast<std::size_t>(options.pixel_stride * options.pixel_stride);
    for (std::size_t i = 0; i < local.size(); ++i) {
      world_points.push_back(optical.apply(local[i].cast<double>()).cast<float>());
      if (i % every == 0) sparse.push_back(world_points.back());
    }
    ++r.result.frames;
    const Eigen::Vector3d origin = optical.translation();
    if (options.method == ShareMethod::og) r.grid.mark_changes();
    occupancy::InsertOptions insert;
    insert.max_range = options.camera_max_range_m;
    (void)r.grid.insert_points(origin.cast<float>(), sparse, insert);
    (void)coverage.add_scan(origin, sparse);
    if (options.method == ShareMethod::og) {
      share_og(r);
    } else {
      share_gmm(r, optical);
    }
  }

  void share_gmm(Robot& r, const geometry::Pose& optical) {
    if (world_points.size() < static_cast<std::size_t>(options.em.components) * 4) return;
    sensors::CameraIntrinsics k = camera.intrinsics();
    if (!r.selector.consider(sensors::Frustum(k, optical)).is_keyframe) return;
    ++r.result.keyframes;
    gmm::KeyframeGmm kf{r.fitter.fit(world_points).mixture, optical};
    offer(r, gmm::encode_paper(kf));
  }

  void share_og(Robot& r) {
    occupancy::ChangeSet all = r.grid.changes();
    for (std::size_t first = 0; first < all.cells.size(); first += options.og_packet_cells) {
      occupancy::ChangeSet part = all;
      part.cells.assign(all.cells.begin() + static_cast<std::ptrdiff_t>(first),
                        all.cells.begin() + static_cast<std::ptrdiff_t>(
                                                std::min(all.cells.size(), first + options.og_packet_cells)));
      offer(r, baselines::encode_og_change_set(part));
    }
  }

  void offer(Robot& r, std::vector<std::uint8_t> bytes) {
    const std::uint64_t id = r.next_message++;
    if (r.link.offer(time, bytes.size(), id)) r.payloads.emplace(id, std::move(bytes));
  }

  void move_and_check() {
    std::vector<Eigen::Vector3d> before;
    for (auto& r : robots) before.push_back(r->explorer.state().position);
    for (std::size_t i = 0; i < robots.size(); ++i) {
      Robot& r = *robots[i];
      const Eigen::Vector3d p = r.explorer.advance(options.step_s).position;
      const CaveContact h = cave.check(before[i], p);
      r.result.min_wall_clearance_m = std::min(r.result.min_wall_clearance_m, h.clearance_m);
      result.cave_collisions += h.hit ? 1 : 0;
      r.result.cave_collisions += h.hit ? 1 : 0;
      if (h.hit && r.result.first_collision_time < 0.0) {
        r.result.first_collision_time = time + options.step_s;
        r.result.first_collision_position = p;
        const planning::CollisionChecker checker(r.grid, options.explorer.planner.collision);
        r.result.first_collision_grid_free = checker.position_free(p);
      }
    }
    const planning::InterRobotOptions& cyl = options.explorer.inter_robot;
    for (std::size_t i = 0; i < robots.size(); ++i) {
      for (std::size_t j = i + 1; j < robots.size(); ++j) {
        const PairContact c =
            pair_contact(robots[i]->explorer.state().position, robots[j]->explorer.state().position,
                         options.body_radius_m, cyl.robot_radius, cyl.robot_height);
        result.min_robot_distance_m = std::min(result.min_robot_distance_m, c.distance_m);
        result.robot_collisions += c.bodies_overlap ? 1 : 0;
        result.cylinder_violations += c.inside_cylinders ? 1 : 0;
      }
    }
  }

  bool step() {
    if (time >= options.duration_s - 1e-9) return false;
    const double t0 = thread_cpu_seconds();
    deliver();
    plan();
    for (auto& r : robots) {
      if (time >= r->next_frame - 1e-9) {
        frame(*r);
        r->next_frame += 1.0 / options.frame_rate_hz;
      }
    }
    move_and_check();
    ++steps;
    time = static_cast<double>(steps) * options.step_s;
    if (time >= next_sample - 1e-9 || time >= options.duration_s - 1e-9) sample();
    result.cpu_s += thread_cpu_seconds() - t0;
    return time < options.duration_s - 1e-9;
  }

  const ExplorationWorld& world;
  TeamOptions options;
  TeamCoverage coverage;
  sim::DepthCamera camera;
  sensors::PinholeCamera pinhole;
  CaveContactCheck cave;
  std::vector<std::unique_ptr<Robot>> robots;
  sensors::DepthImage image;
  sensors::PointCloud world_points, sparse;
  double time = 0.0, next_sample = 0.0;
  std::uint64_t steps = 0, cycles = 0;
  TrialResult result;
};

ExplorationTeam::ExplorationTeam(const ExplorationWorld& world, const TeamOptions& options)
    : impl_(std::make_unique<Impl>(world, options)) {}
ExplorationTeam::~ExplorationTeam() = default;

bool ExplorationTeam::step() {
  return impl_->step();
}

TrialResult ExplorationTeam::run(const std::function<void(double)>& progress) {
  std::size_t samples = impl_->result.coverage.size();
  while (step()) {
    if (progress && impl_->result.coverage.size() != samples) progress(impl_->time);
    samples = impl_->result.coverage.size();
  }
  return result();
}

double ExplorationTeam::time() const {
  return impl_->time;
}
double ExplorationTeam::coverage() const {
  return impl_->coverage.coverage();
}

const TrialResult& ExplorationTeam::result() const {
  for (std::size_t i = 0; i < impl_->robots.size(); ++i) {
    Robot& r = *impl_->robots[i];
    r.result.link = r.link.stats();
    r.result.explorer = r.explorer.stats();
  }
  impl_->result.robots.clear();
  for (auto& r : impl_->robots) impl_->result.robots.push_back(r->result);
  return impl_->result;
}

std::vector<planning::FlatState> ExplorationTeam::states() const {
  std::vector<planning::FlatState> out;
  for (auto& r : impl_->robots) out.push_back(r->explorer.state());
  return out;
}

}  // namespace speleo::explore
