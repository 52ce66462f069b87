/// @file robot_options.cpp
/// @brief The robot config YAML -> RobotOptions, field by field.

#include "speleo/robot_agent/robot_options.hpp"

#include <set>
#include <stdexcept>

#include "speleo/io/dds_network_fields.hpp"
#include "speleo/io/pacing_fields.hpp"
#include "speleo/io/yaml_fields.hpp"
#include "speleo/planning/planner_yaml.hpp"
#include "speleo/qos/security_yaml.hpp"
#include "speleo/sim/procedural_cave.hpp"

namespace speleo::robot_agent {
namespace {

using io::yaml::Fields;

[[nodiscard]] std::filesystem::path resolve(const std::filesystem::path& base, const std::string& p) {
  const std::filesystem::path path(p);
  return path.is_absolute() ? path : base / path;
}

[[nodiscard]] sim::FlightPlan read_plan(const Fields& input) {
  sim::FlightPlan plan;
  plan.camera_pitch = input.number("camera_pitch", 0.0, -1.5707, 1.5707);
  const YAML::Node list = input.raw("waypoints");
  if (!list || !list.IsSequence() || list.size() == 0) input.fail("waypoints", "expected a non-empty list");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::vector<double> v = input.numbers_of(list[i], "waypoints[" + std::to_string(i) + "]", 3, 4);
    sim::Waypoint w;
    w.position = Eigen::Vector3d(v[0], v[1], v[2]);
    if (v.size() == 4) w.yaw = v[3];
    plan.waypoints.push_back(w);
  }
  return plan;
}

[[nodiscard]] InputOptions read_input(const Fields& input, const std::filesystem::path& base) {
  InputOptions out;
  const std::string kind = input.text("kind", "", true);
  if (kind == "flight") {
    input.only({"kind", "world", "skip_missing", "rate_hz", "camera_pitch", "waypoints"});
    out.kind = InputKind::kFlight;
    FlightInputOptions& f = out.flight;
    f.world = input.text("world", f.world);
    if (!sim::is_procedural_spec(f.world)) f.world = resolve(base, f.world).string();
    f.skip_missing = input.boolean("skip_missing", f.skip_missing);
    f.rate_hz = input.number("rate_hz", f.rate_hz, 0.1, 100.0);
    f.plan = read_plan(input);
  } else if (kind == "tum") {
    input.only({"kind", "folder", "rate_hz"});
    out.kind = InputKind::kTum;
    out.tum.folder = resolve(base, input.text("folder", "", true));
    out.tum.rate_hz = input.number("rate_hz", out.tum.rate_hz, 0.0, 100.0);
  } else if (kind == "explore") {
    out.kind = InputKind::kExplore;
    out.explore = read_explore_input(input, base);
  } else {
    input.fail("kind", "expected flight, tum or explore, got '" + kind + "'");
  }
  return out;
}

[[nodiscard]] CameraSettings read_camera(const Fields& f) {
  f.only({"width", "height", "min_range", "max_range", "noise", "seed"});
  CameraSettings c;
  c.width = static_cast<int>(f.integer("width", c.width, 8, 4096));
  c.height = static_cast<int>(f.integer("height", c.height, 8, 4096));
  c.min_range = f.number("min_range", c.min_range, 0.0, 100.0);
  c.max_range = f.number("max_range", c.max_range, 0.1, 100.0);
  if (c.max_range <= c.min_range) f.fail("max_range", "must be greater than min_range");
  c.noise = f.boolean("noise", c.noise);
  c.seed = static_cast<std::uint64_t>(f.integer("seed", static_cast<std::int64_t>(c.seed), 0, INT64_MAX));
  return c;
}

[[nodiscard]] LocalGridOptions read_grid(const Fields& f) {
  f.only({"size_m", "resolution", "max_range", "record_own_only"});
  LocalGridOptions g;
  if (f.has("size_m")) {
    const std::vector<double> s = f.numbers("size_m", 3, 3);
    for (std::size_t i = 0; i < 3; ++i) {
      if (!(s[i] > 0.0 && s[i] <= 1000.0)) f.fail("size_m", "each edge must be in (0, 1000] m");
      g.size_m[i] = s[i];
    }
  }
  g.resolution = f.number("resolution", g.resolution, 0.01, 10.0);
  g.max_range = f.number("max_range", g.max_range, 0.1, 1000.0);
  g.record_own_only = f.boolean("record_own_only", g.record_own_only);
  double cells = 1.0;
  for (double s : g.size_m) cells *= std::ceil(s / g.resolution);
  if (cells > 64e6) f.fail("resolution", "the grid would hold more than 64 million voxels");
  return g;
}

[[nodiscard]] std::optional<qos::LinkBudget::Pacing> read_link_pacing(const Fields& b) {
  const std::optional<io::yaml::PacingFields> f = io::yaml::read_pacing(b);
  if (!f) return std::nullopt;
  return qos::LinkBudget::Pacing{f->window_ms, f->jitter_margin_ms, f->controller_factor, f->shape_datagrams,
                                 f->datagram_mtu_bytes};
}

void read_dds(const Fields& f, RobotOptions& o) {
  std::set<std::string> keys = io::yaml::dds_network_keys();
  keys.insert({"domain_id", "transport", "link_budget", "stall_timeout_s", "security"});
  f.only(keys);
  o.dds.security = qos::read_security(f.child("security"), qos::robot_identity(o.robot_id));
  const io::yaml::DdsNetworkFields net = io::yaml::read_dds_network(f);
  if (net.interfaces) o.dds.transport.interface_whitelist = *net.interfaces;
  if (net.initial_peers) o.dds.transport.initial_peers = *net.initial_peers;
  if (net.initial_peers_range) o.dds.transport.max_initial_peers_range = *net.initial_peers_range;
  if (net.lease_duration_s) o.dds.lease_duration_s = *net.lease_duration_s;
  if (net.discovery_server)
    o.dds.discovery_server = qos::parse_discovery_server(*net.discovery_server, net.discovery_server_id);
  o.dds.domain_id = static_cast<std::uint32_t>(f.integer("domain_id", o.dds.domain_id, 0, 232));
  o.stall_timeout_s = f.number("stall_timeout_s", o.stall_timeout_s, 0.0, 86400.0);
  const std::string transport = f.text("transport", "udp");
  try {
    o.dds.transport.kind = qos::parse_transport_kind(transport);
  } catch (const std::invalid_argument&) {
    f.fail("transport", "expected udp or shm, got '" + transport + "'");
  }
  if (f.has("link_budget") && !f.raw("link_budget").IsNull()) {
    const Fields b = f.child("link_budget");
    b.only({"bytes_per_period", "period_ms", "mtu_bytes", "pacing"});
    qos::LinkBudget budget;
    budget.bytes_per_period =
        static_cast<std::uint32_t>(b.integer("bytes_per_period", budget.bytes_per_period, 64, 1 << 30, true));
    budget.period_ms = static_cast<std::uint64_t>(b.integer("period_ms", budget.period_ms, 1, 60000, true));
    // qos::LinkBudget::mtu_bytes: 0 (Fast DDS defaults) unless set; 1500 measured no better (benchmarks.md).
    budget.mtu_bytes = static_cast<std::uint32_t>(b.integer("mtu_bytes", 0, 0, 65535, false));
    budget.pacing = read_link_pacing(b);
    o.dds.link_budget = budget;
  }
}

}  // namespace

void RobotOptions::validate() const {
  if (components < 1 || components > 1024)
    throw std::invalid_argument("gmm.components: must be in [1, 1024]");
  if (max_iterations < 1) throw std::invalid_argument("gmm.max_iterations: must be >= 1");
  if (!(lambda > 0.0 && lambda <= 1.0)) throw std::invalid_argument("keyframes.lambda: must be in (0, 1]");
  if (!(grid.resolution > 0.0)) throw std::invalid_argument("grid.resolution: must be > 0");
  if (!(baseline.resolution > 0.0)) throw std::invalid_argument("baseline.resolution: must be > 0");
  if (!(odometry_rate_hz > 0.0 && odometry_rate_hz <= 100.0))
    throw std::invalid_argument("odometry.rate_hz: must be in (0, 100]");
  std::set<std::uint32_t> ids = {robot_id};
  for (const PeerOptions& p : peers) {
    if (!ids.insert(p.id).second)
      throw std::invalid_argument("peers: robot id " + std::to_string(p.id) + " appears twice");
  }
  if (input.kind == InputKind::kExplore && start_transform.rotation()(2, 2) < 1.0 - 1e-9)
    throw std::invalid_argument(
        "robot.start_transform: an exploring robot's map frame must keep z up "
        "(roll = pitch = 0): it plans flat states in it");
  if (input.kind == InputKind::kFlight && input.flight.plan.waypoints.empty())
    throw std::invalid_argument("input.waypoints: empty");
  if (dds.link_budget && dds.link_budget->pacing && baseline.method != baselines::MapMethod::kGmm)
    throw std::invalid_argument(
        "dds.link_budget.pacing: paces keyframes only (method gmm); the og / om change sets need the flow "
        "controller's own budget");
  if (baseline.queue_limit_s > 0.0 && baseline.method != baselines::MapMethod::kOg)
    throw std::invalid_argument("baseline.queue_limit_s: og only (an OM .ot stream cannot be cut)");
  if (baseline.queue_limit_s > 0.0 && !dds.link_budget)
    throw std::invalid_argument("baseline.queue_limit_s: needs dds.link_budget (it drops beyond the budget)");
  dds.validate();
}

RobotOptions load_robot_options(const std::filesystem::path& path) {
  const YAML::Node root = io::yaml::load_yaml_file(path);
  const Fields top(path, root, "");
  if (!root.IsMap()) top.fail("", "expected a mapping at the top level");
  top.only({"robot", "peers", "input", "camera", "gmm", "keyframes", "grid", "dds", "odometry", "method",
            "baseline", "planner"});
  const std::filesystem::path base = std::filesystem::absolute(path).parent_path();

  RobotOptions o;
  const Fields robot = top.child("robot", true);
  robot.only({"id", "start_transform"});
  o.robot_id = static_cast<std::uint32_t>(robot.integer("id", 0, 0, UINT32_MAX, true));
  o.start_transform = robot.pose("start_transform");

  const YAML::Node peers = top.raw("peers");
  if (peers && !peers.IsNull()) {
    if (!peers.IsSequence()) top.fail("peers", "expected a list");
    for (std::size_t i = 0; i < peers.size(); ++i) {
      const Fields p(path, peers[i], "peers[" + std::to_string(i) + "]");
      p.only({"id", "start_transform", "priority"});
      PeerOptions peer;
      peer.id = static_cast<std::uint32_t>(p.integer("id", 0, 0, UINT32_MAX, true));
      if (peer.id == o.robot_id) p.fail("id", "is this robot's own id");
      for (const PeerOptions& q : o.peers) {
        if (q.id == peer.id) p.fail("id", std::to_string(peer.id) + " appears twice");
      }
      peer.start_transform = p.pose("start_transform");
      peer.priority = static_cast<int>(p.integer("priority", 0, -1000, 1000));
      o.peers.push_back(peer);
    }
  }

  o.input = read_input(top.child("input", true), base);
  o.camera = read_camera(top.child("camera"));
  const Fields gmm = top.child("gmm");
  gmm.only({"components", "max_iterations", "seed"});
  o.components = static_cast<int>(gmm.integer("components", o.components, 1, 1024));
  o.em_seed = static_cast<std::uint64_t>(
      gmm.integer("seed", static_cast<std::int64_t>(o.robot_id) + 1, 0, INT64_MAX));
  o.max_iterations = static_cast<int>(gmm.integer("max_iterations", o.max_iterations, 1, 1000));
  const Fields kf = top.child("keyframes");
  kf.only({"lambda"});
  o.lambda = kf.number("lambda", o.lambda, 1e-6, 1.0);
  o.grid = read_grid(top.child("grid"));
  read_dds(top.child("dds"), o);
  const Fields odo = top.child("odometry");
  odo.only({"rate_hz"});
  o.odometry_rate_hz = odo.number("rate_hz", o.odometry_rate_hz, 0.1, 100.0);
  const std::string method = top.text("method", "gmm");
  const std::optional<baselines::MapMethod> m = baselines::parse_map_method(method);
  if (!m) top.fail("method", "expected gmm, og or om, got '" + method + "'");
  o.baseline.method = *m;
  const Fields bl = top.child("baseline");
  bl.only({"resolution", "queue_limit_s"});
  o.baseline.resolution = bl.number("resolution", o.baseline.resolution, 0.01, 10.0);
  o.baseline.queue_limit_s = bl.number("queue_limit_s", 0.0, 0.0, 3600.0);
  if (top.has("planner") && o.input.kind != InputKind::kExplore)
    top.fail("planner", "only an explore input plans (input.kind: explore)");
  o.planner = planning::read_planner_config(top.child("planner"));
  o.planner.explorer.rank.robot_id = o.robot_id;
  o.dds.name = "speleo-robot-" + std::to_string(o.robot_id);
  o.dds.robot_id = o.robot_id;
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    throw io::ReadError(path, e.what());
  }
  return o;
}

}  // namespace speleo::robot_agent
