/// @file mission_options.cpp
/// @brief Mission YAML -> MissionOptions, field by field; MissionOptions -> per-robot config YAML.

#include "speleo/mission/mission_options.hpp"

#include <cctype>
#include <cmath>
#include <set>
#include <sstream>

#include "speleo/io/security_fields.hpp"
#include "speleo/io/yaml_fields.hpp"
#include "speleo/planning/planner_yaml.hpp"

namespace speleo::mission {
namespace {

using io::yaml::Fields;

[[nodiscard]] bool is_procedural(const std::string& spec) {
  return spec == "procedural" || spec.rfind("procedural:", 0) == 0;
}

[[nodiscard]] std::string resolve(const std::filesystem::path& base, const std::string& p) {
  const std::filesystem::path path(p);
  return (path.is_absolute() ? path : (base / path).lexically_normal()).string();
}

[[nodiscard]] std::optional<LinkBudgetOptions> read_budget(const Fields& parent, const std::string& key,
                                                           std::optional<LinkBudgetOptions> fallback) {
  if (!parent.has(key)) return fallback;
  const YAML::Node n = parent.raw(key);
  if (n.IsNull() || (n.IsScalar() && n.as<std::string>() == "none")) return std::nullopt;
  const Fields b = parent.child(key);
  b.only({"bytes_per_period", "period_ms", "mtu_bytes", "pacing"});
  LinkBudgetOptions o;
  o.bytes_per_period = static_cast<std::uint32_t>(b.integer("bytes_per_period", 0, 64, 1 << 30, true));
  o.period_ms = static_cast<std::uint64_t>(b.integer("period_ms", 0, 1, 60000, true));
  o.mtu_bytes = static_cast<std::uint32_t>(b.integer("mtu_bytes", 0, 0, 65535));
  if (o.mtu_bytes != 0 && o.mtu_bytes < 576)
    b.fail("mtu_bytes", "must be 0 (Fast DDS's datagrams) or in 576..65535");
  o.pacing = io::yaml::read_pacing(b);
  return o;
}

[[nodiscard]] RestartPolicy read_restart(const Fields& parent, RestartPolicy policy) {
  if (!parent.has("restart")) return policy;
  const Fields f = parent.child("restart");
  f.only({"on_failure", "max_restarts", "delay_s"});
  policy.on_failure = f.boolean("on_failure", policy.on_failure);
  policy.max_restarts = static_cast<std::uint32_t>(f.integer("max_restarts", policy.max_restarts, 0, 1000));
  policy.delay_s = f.number("delay_s", policy.delay_s, 0.0, 3600.0);
  return policy;
}

void read_input(const Fields& in, const MissionOptions& m, const std::string& world, bool skip_missing,
                MissionRobot& r) {
  r.input_kind = in.text("kind", "", true);
  const std::filesystem::path base = std::filesystem::absolute(m.file).parent_path();
  if (r.input_kind == "flight") {
    in.only({"kind", "world", "skip_missing", "rate_hz", "camera_pitch", "waypoints"});
    r.world = in.text("world", world);
    if (r.world.empty()) in.fail("world", "missing (and no mission-level world)");
    if (!is_procedural(r.world)) r.world = resolve(base, r.world);
    r.skip_missing = in.boolean("skip_missing", skip_missing);
    r.rate_hz = in.number("rate_hz", r.rate_hz, 0.1, 100.0);
    r.camera_pitch = in.number("camera_pitch", 0.0, -1.5707, 1.5707);
    const YAML::Node list = in.raw("waypoints");
    if (!list || !list.IsSequence() || list.size() == 0) in.fail("waypoints", "expected a non-empty list");
    for (std::size_t i = 0; i < list.size(); ++i) {
      r.waypoints.push_back(in.numbers_of(list[i], "waypoints[" + std::to_string(i) + "]", 3, 4));
    }
  } else if (r.input_kind == "tum") {
    in.only({"kind", "folder", "rate_hz"});
    r.tum_folder = resolve(base, in.text("folder", "", true));
    r.rate_hz = in.number("rate_hz", 0.0, 0.0, 100.0);
  } else if (r.input_kind == "explore") {
    in.only(
        {"kind", "world", "skip_missing", "start", "rate_hz", "camera_pitch", "duration_s", "time_scale"});
    r.world = in.text("world", world);
    if (r.world.empty()) in.fail("world", "missing (and no mission-level world)");
    if (!is_procedural(r.world)) r.world = resolve(base, r.world);
    r.skip_missing = in.boolean("skip_missing", skip_missing);
    const std::vector<double> s = in.numbers("start", 4, 4);
    if (std::abs(s[3]) > 2.0 * M_PI) in.fail("start", "yaw is radians within [-2 pi, 2 pi]");
    std::copy(s.begin(), s.end(), r.start.begin());
    r.rate_hz = in.number("rate_hz", r.rate_hz, 0.1, 100.0);
    r.camera_pitch = in.number("camera_pitch", 0.0, -1.5707, 1.5707);
    r.duration_s = in.number("duration_s", r.duration_s, 0.1, 86400.0);
    r.time_scale = in.number("time_scale", r.time_scale, 0.01, 10.0);
  } else {
    in.fail("kind", "expected flight, tum or explore, got '" + r.input_kind + "'");
  }
}

/// The robot's planner: section: the mission's, with the robot's own keys over it; validated as the robot
/// will read it (planner_yaml.hpp).
void read_planner(const Fields& robot, const YAML::Node& mission_planner, MissionRobot& r) {
  YAML::Node merged = mission_planner && mission_planner.IsMap() ? YAML::Clone(mission_planner)
                                                                 : YAML::Node(YAML::NodeType::Map);
  if (robot.has("planner")) {
    if (!robot.raw("planner").IsMap()) robot.fail("planner", "expected a mapping");
    for (const auto& kv : robot.raw("planner")) merged[kv.first.as<std::string>()] = kv.second;
  }
  const planning::PlannerConfig c =
      planning::read_planner_config(Fields(robot.file(), merged, robot.name("planner")));
  r.priority = c.explorer.rank.priority;
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << merged;
  r.planner_yaml = out.c_str();
}

void read_hosts(const Fields& top, MissionOptions& m) {
  if (!top.has("hosts")) return;
  const Fields hosts = top.child("hosts");
  std::set<std::string> roles = {"mothership", "relay", "earth", "discovery"};
  for (const MissionRobot& r : m.robots) roles.insert("robot" + std::to_string(r.id));
  hosts.only(roles);
  for (const std::string& role : roles) {
    if (!hosts.has(role)) continue;
    const Fields h = hosts.child(role);
    h.only({"address", "netns"});
    MissionHost host;
    host.address = h.text("address", "", true);
    if (!io::yaml::is_ipv4_address(host.address))
      h.fail("address", "'" + host.address + "' is not an IPv4 address");
    host.netns = h.text("netns", "");
    for (char c : host.netns) {
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.'))
        h.fail("netns", "'" + host.netns + "': letters, digits, '-', '_' and '.' only");
    }
    m.hosts[role] = host;
  }
  if (m.hosts.count("discovery")) {
    const std::string& server = m.network.discovery_server.value_or("");
    if (server.empty()) hosts.fail("discovery", "needs dds.discovery.server");
    if (server.substr(0, server.rfind(':')) != m.hosts["discovery"].address)
      hosts.child("discovery").fail("address", "must be dds.discovery.server's address (" + server + ")");
  }
}

/// dds.security: enabled and an optional folder (every process's identity is its role's); with a folder,
/// every identity the mission needs must be there.
void read_security(const Fields& dds, MissionOptions& m) {
  const Fields sec = dds.child("security");
  sec.only({"enabled", "folder"});
  m.security.enabled = sec.boolean("enabled", false);
  if (m.security.enabled && m.network.discovery_server)
    sec.fail("enabled",
             "not with a discovery server (dds.discovery): Fast DDS 2.9.1 cannot secure one (PKI-DH derives "
             "the server's GUID prefix from its certificate, so clients never find it at its well-known "
             "prefix, and server and clients abort on an assertion in SecurityManager::encode_rtps_message); "
             "use simple discovery with initial peers");
  if (!m.security.enabled || !sec.has("folder")) return;
  std::filesystem::path folder = sec.text("folder", "", true);
  if (folder.is_relative()) folder = std::filesystem::absolute(m.file).parent_path() / folder;
  m.security.folder = folder.lexically_normal();
  for (const std::string& identity : security_identities(m)) {
    try {
      io::check_security({true, m.security.folder, identity});
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      sec.fail("folder", "identity " + identity + ": " + what.substr(what.find(':') + 2) +
                             " (deploy/security/make-mission-pki.sh FOLDER " + identity + " adds it)");
    }
  }
}

/// Sets @p dds's security mapping for @p identity (nothing when the mission is not secured).
void write_security(const MissionOptions& m, const std::string& identity, YAML::Node dds) {
  if (!m.security.enabled) return;
  if (m.security.folder.empty())
    throw std::logic_error(
        "dds.security.folder: no PKI yet (speleo-mission run makes one before the configs)");
  dds["security"]["enabled"] = true;
  dds["security"]["folder"] = m.security.folder.string();
  if (!identity.empty()) dds["security"]["identity"] = identity;
}

}  // namespace

std::vector<std::string> security_identities(const MissionOptions& m) {
  std::vector<std::string> out;
  for (const MissionRobot& r : m.robots) out.push_back("robot_" + std::to_string(r.id));
  if (m.mothership.enabled) out.emplace_back("mothership");
  if (m.relay) out.insert(out.end(), {"relay", "earth"});
  return out;
}

MissionOptions load_mission(const std::filesystem::path& path) {
  const YAML::Node root = io::yaml::load_yaml_file(path);
  const Fields top(path, root, "");
  if (!root.IsMap()) top.fail("", "expected a mapping at the top level");
  top.only({"mission",      "duration_s", "stop_when_settled", "stop_timeout_s",
            "restart",      "world",      "skip_missing",      "dds",
            "link_budget",  "gmm",        "keyframes",         "grid",
            "camera",       "robots",     "mothership",        "relay",
            "hosts",        "method",     "baseline",          "planner",
            "coverage_log", "seed"});
  MissionOptions m;
  m.file = path;
  m.relay = top.has("relay");
  m.name = top.text("mission", m.name);
  m.duration_s = top.number("duration_s", m.duration_s, 1.0, 86400.0);
  m.stop_when_settled = top.boolean("stop_when_settled", m.stop_when_settled);
  m.stop_timeout_s = top.number("stop_timeout_s", m.stop_timeout_s, 0.1, 600.0);
  m.seed = static_cast<std::uint64_t>(top.integer("seed", 0, 0, 1'000'000'000'000));
  m.restart = read_restart(top, m.restart);
  const std::string world = top.text("world", "");
  const bool skip_missing = top.boolean("skip_missing", false);

  const Fields dds = top.child("dds", true);
  std::set<std::string> dds_keys = io::yaml::dds_network_keys();
  dds_keys.insert({"domain_id", "transport", "peer_stall_timeout_s", "security", "peers_by_role"});
  dds.only(dds_keys);
  m.network = io::yaml::read_dds_network(dds);
  m.peers_by_role = dds.boolean("peers_by_role", false);
  if (m.peers_by_role && !m.network.initial_peers)
    dds.fail("peers_by_role", "needs dds.initial_peers (and hosts:) to choose from");
  m.domain_id = static_cast<std::uint32_t>(dds.integer("domain_id", 0, 0, 232, true));
  m.transport = dds.text("transport", m.transport);
  m.peer_stall_timeout_s = dds.number("peer_stall_timeout_s", m.peer_stall_timeout_s, 0.0, 86400.0);
  if (m.transport != "udp" && m.transport != "shm")
    dds.fail("transport", "expected udp or shm, got '" + m.transport + "'");
  const std::optional<LinkBudgetOptions> budget = read_budget(top, "link_budget", std::nullopt);

  const Fields gmm = top.child("gmm");
  gmm.only({"components", "max_iterations"});
  m.components = static_cast<int>(gmm.integer("components", m.components, 1, 1024));
  m.max_iterations = static_cast<int>(gmm.integer("max_iterations", m.max_iterations, 1, 1000));
  const Fields kf = top.child("keyframes");
  kf.only({"lambda"});
  m.lambda = kf.number("lambda", m.lambda, 1e-6, 1.0);
  if (!(m.lambda > 0.0)) kf.fail("lambda", "must be > 0");

  const Fields grid = top.child("grid");
  grid.only({"size_m", "resolution", "max_range", "record_own_only"});
  if (grid.has("size_m")) {
    const std::vector<double> s = grid.numbers("size_m", 3, 3);
    for (std::size_t i = 0; i < 3; ++i) {
      if (!(s[i] > 0.0 && s[i] <= 1000.0)) grid.fail("size_m", "each edge must be in (0, 1000] m");
      m.grid_size_m[i] = s[i];
    }
  }
  m.grid_resolution = grid.number("resolution", m.grid_resolution, 0.01, 10.0);
  m.grid_max_range = grid.number("max_range", m.grid_max_range, 0.1, 1000.0);
  m.record_own_only = grid.boolean("record_own_only", m.record_own_only);
  double cells = 1.0;
  for (double s : m.grid_size_m) cells *= std::ceil(s / m.grid_resolution);
  if (cells > 64e6) grid.fail("resolution", "the grid would hold more than 64 million voxels");

  const std::string method = top.text("method", "gmm");
  const std::optional<baselines::MapMethod> mm = baselines::parse_map_method(method);
  if (!mm) top.fail("method", "expected gmm, og or om, got '" + method + "'");
  m.method = *mm;
  if (budget && budget->pacing && m.method != baselines::MapMethod::kGmm)
    top.fail("link_budget.pacing", "paces keyframes only (method gmm)");
  const Fields baseline = top.child("baseline");
  baseline.only({"resolution", "queue_limit_s"});
  m.baseline_resolution = baseline.number("resolution", m.baseline_resolution, 0.01, 10.0);
  m.baseline_queue_limit_s = baseline.number("queue_limit_s", 0.0, 0.0, 3600.0);
  if (m.baseline_queue_limit_s > 0.0 && m.method != baselines::MapMethod::kOg)
    baseline.fail("queue_limit_s", "og only (an OM .ot stream cannot be cut)");

  const Fields cam = top.child("camera");
  cam.only({"width", "height", "min_range", "max_range", "noise"});
  m.camera_width = static_cast<int>(cam.integer("width", m.camera_width, 8, 4096));
  m.camera_height = static_cast<int>(cam.integer("height", m.camera_height, 8, 4096));
  m.camera_min_range = cam.number("min_range", m.camera_min_range, 0.0, 100.0);
  m.camera_max_range = cam.number("max_range", m.camera_max_range, 0.1, 100.0);
  if (m.camera_max_range <= m.camera_min_range) cam.fail("max_range", "must be greater than min_range");
  m.camera_noise = cam.boolean("noise", m.camera_noise);

  const Fields ms = top.child("mothership");
  ms.only({"enabled", "id", "export_period_s", "octomap_resolution", "ply_points", "max_divergence",
           "max_components", "summary_period_s", "keyframe_priority", "keyframe_deadline_s",
           "summary_priority", "summary_deadline_s", "stall_timeout_s", "restart"});
  MissionMothership& mo = m.mothership;
  mo.enabled = ms.boolean("enabled", mo.enabled);
  mo.id = static_cast<std::uint32_t>(ms.integer("id", mo.id, 0, UINT32_MAX));
  mo.export_period_s = ms.number("export_period_s", mo.export_period_s, 0.1, 86400.0);
  mo.octomap_resolution = ms.number("octomap_resolution", mo.octomap_resolution, 0.01, 10.0);
  mo.ply_points = static_cast<std::uint32_t>(ms.integer("ply_points", mo.ply_points, 1, 100'000'000));
  mo.max_divergence = ms.number("max_divergence", mo.max_divergence, 0.0, 10.0);
  mo.max_components = static_cast<std::uint32_t>(ms.integer("max_components", mo.max_components, 1, 1024));
  mo.summary_period_s = ms.number("summary_period_s", mo.summary_period_s, 0.0, 1e6);
  mo.keyframe_priority =
      static_cast<std::uint32_t>(ms.integer("keyframe_priority", mo.keyframe_priority, 0, 1000));
  mo.keyframe_deadline_s = ms.number("keyframe_deadline_s", mo.keyframe_deadline_s, 0.0, 1e7);
  mo.summary_priority =
      static_cast<std::uint32_t>(ms.integer("summary_priority", mo.summary_priority, 0, 1000));
  mo.summary_deadline_s = ms.number("summary_deadline_s", mo.summary_deadline_s, 0.0, 1e7);
  mo.stall_timeout_s = ms.number("stall_timeout_s", mo.stall_timeout_s, 0.0, 86400.0);
  mo.restart = read_restart(ms, RestartPolicy{});

  if (top.has("coverage_log")) m.coverage_log = explore::read_coverage_log(top.child("coverage_log"));

  // Exploring robots' planner: section, checked on its own first so an error names it, not a robot.
  if (top.has("planner")) (void)planning::read_planner_config(top.child("planner"));

  const YAML::Node robots = top.raw("robots");
  if (!robots || !robots.IsSequence() || robots.size() == 0) top.fail("robots", "expected a non-empty list");
  std::set<std::uint32_t> ids;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const Fields f(path, robots[i], "robots[" + std::to_string(i) + "]");
    if (!robots[i].IsMap()) f.fail("", "expected a mapping");
    f.only({"id", "start_transform", "start_delay_s", "link_budget", "input", "planner", "restart"});
    MissionRobot r;
    r.id = static_cast<std::uint32_t>(f.integer("id", 0, 0, UINT32_MAX, true));
    if (!ids.insert(r.id).second) f.fail("id", std::to_string(r.id) + " is used by another robot");
    const std::vector<double> t = f.numbers("start_transform", 6, 6);
    for (std::size_t k = 3; k < 6; ++k) {
      if (std::abs(t[k]) > 2.0 * M_PI) f.fail("start_transform", "angles are radians within [-2 pi, 2 pi]");
    }
    std::copy(t.begin(), t.end(), r.start_transform.begin());
    r.start_delay_s = f.number("start_delay_s", 0.0, 0.0, 3600.0);
    r.restart = read_restart(f, m.restart);
    r.link_budget = read_budget(f, "link_budget", budget);
    if (f.has("link_budget") && r.link_budget && r.link_budget->pacing &&
        m.method != baselines::MapMethod::kGmm)
      f.fail("link_budget.pacing", "paces keyframes only (method gmm)");
    read_input(f.child("input", true), m, world, skip_missing, r);
    if (r.input_kind == "explore") {
      if (std::abs(t[3]) > 1e-12 || std::abs(t[4]) > 1e-12)
        f.fail("start_transform", "an exploring robot's map frame keeps z up: roll and pitch must be 0");
      if (!m.robots.empty() && m.robots.front().input_kind == "explore" &&
          m.robots.front().time_scale != r.time_scale)
        f.fail("input.time_scale", "every exploring robot of a mission runs on the same team clock");
      read_planner(f, top.raw("planner"), r);
    } else if (f.has("planner")) {
      f.fail("planner", "only an explore input plans (input.kind: explore)");
    }
    m.robots.push_back(std::move(r));
  }
  read_hosts(top, m);
  read_security(dds, m);
  return m;
}

std::string robot_config_yaml(const MissionOptions& m, std::size_t index) {
  const MissionRobot& r = m.robots.at(index);
  const auto pose = [](const std::array<double, 6>& t) {
    YAML::Node n(YAML::NodeType::Sequence);
    for (double v : t) n.push_back(v);
    n.SetStyle(YAML::EmitterStyle::Flow);
    return n;
  };
  YAML::Node root;
  root["robot"]["id"] = r.id;
  root["robot"]["start_transform"] = pose(r.start_transform);
  YAML::Node peers(YAML::NodeType::Sequence);
  for (const MissionRobot& p : m.robots) {
    if (p.id == r.id) continue;
    YAML::Node peer;
    peer["id"] = p.id;
    peer["start_transform"] = pose(p.start_transform);
    if (p.input_kind == "explore") peer["priority"] = p.priority;
    peers.push_back(peer);
  }
  root["peers"] = peers;
  YAML::Node input;
  input["kind"] = r.input_kind;
  if (r.input_kind == "flight") {
    input["world"] = r.world;
    input["skip_missing"] = r.skip_missing;
    input["rate_hz"] = r.rate_hz;
    input["camera_pitch"] = r.camera_pitch;
    YAML::Node wps(YAML::NodeType::Sequence);
    for (const std::vector<double>& w : r.waypoints) {
      YAML::Node n(YAML::NodeType::Sequence);
      for (double v : w) n.push_back(v);
      n.SetStyle(YAML::EmitterStyle::Flow);
      wps.push_back(n);
    }
    input["waypoints"] = wps;
  } else if (r.input_kind == "explore") {
    input["world"] = r.world;
    input["skip_missing"] = r.skip_missing;
    YAML::Node start(YAML::NodeType::Sequence);
    for (double v : r.start) start.push_back(v);
    start.SetStyle(YAML::EmitterStyle::Flow);
    input["start"] = start;
    input["rate_hz"] = r.rate_hz;
    input["camera_pitch"] = r.camera_pitch;
    input["duration_s"] = r.duration_s;
    input["time_scale"] = r.time_scale;
    if (m.coverage_log) input["coverage_log"] = YAML::Load(explore::coverage_log_yaml(*m.coverage_log));
  } else {
    input["folder"] = r.tum_folder.string();
    input["rate_hz"] = r.rate_hz;
  }
  root["input"] = input;
  if (r.input_kind == "explore") root["planner"] = YAML::Load(r.planner_yaml);
  root["camera"]["width"] = m.camera_width;
  root["camera"]["height"] = m.camera_height;
  root["camera"]["min_range"] = m.camera_min_range;
  root["camera"]["max_range"] = m.camera_max_range;
  root["camera"]["noise"] = m.camera_noise;
  root["camera"]["seed"] = m.seed * 1000 + r.id + 1;
  root["gmm"]["components"] = m.components;
  root["gmm"]["max_iterations"] = m.max_iterations;
  root["gmm"]["seed"] = m.seed * 1000 + r.id + 1;
  root["keyframes"]["lambda"] = m.lambda;
  YAML::Node size(YAML::NodeType::Sequence);
  for (double s : m.grid_size_m) size.push_back(s);
  size.SetStyle(YAML::EmitterStyle::Flow);
  root["grid"]["size_m"] = size;
  root["grid"]["resolution"] = m.grid_resolution;
  root["grid"]["max_range"] = m.grid_max_range;
  root["grid"]["record_own_only"] = m.record_own_only;
  root["method"] = std::string(baselines::to_string(m.method));
  root["baseline"]["resolution"] = m.baseline_resolution;
  if (m.baseline_queue_limit_s > 0.0 && r.link_budget)  // a robot without a budget has nothing to drop
    root["baseline"]["queue_limit_s"] = m.baseline_queue_limit_s;
  root["dds"]["domain_id"] = m.domain_id;
  root["dds"]["transport"] = m.transport;
  root["dds"]["stall_timeout_s"] = m.peer_stall_timeout_s;
  io::yaml::write_dds_network(network_of(m, "robot" + std::to_string(r.id)), root["dds"]);
  write_security(m, "robot_" + std::to_string(r.id), root["dds"]);
  if (r.link_budget) {
    root["dds"]["link_budget"]["bytes_per_period"] = r.link_budget->bytes_per_period;
    root["dds"]["link_budget"]["period_ms"] = r.link_budget->period_ms;
    if (r.link_budget->mtu_bytes != 0) root["dds"]["link_budget"]["mtu_bytes"] = r.link_budget->mtu_bytes;
    if (const auto& p = r.link_budget->pacing)
      io::yaml::write_pacing(*p, root["dds"]["link_budget"]["pacing"]);
  }
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::Comment("Written by speleo-mission from " + m.file.string() + " (robot " +
                       std::to_string(r.id) + ")")
      << YAML::Newline << root;
  return std::string(out.c_str()) + "\n";
}

std::string mothership_config_yaml(const MissionOptions& m, const std::filesystem::path& output_dir) {
  const MissionMothership& mo = m.mothership;
  YAML::Node root;
  root["mission"] = m.name;
  root["mothership"]["id"] = mo.id;
  root["output_dir"] = output_dir.string();
  YAML::Node robots(YAML::NodeType::Sequence);
  for (const MissionRobot& r : m.robots) {
    YAML::Node n;
    n["id"] = r.id;
    YAML::Node t(YAML::NodeType::Sequence);
    for (double v : r.start_transform) t.push_back(v);
    t.SetStyle(YAML::EmitterStyle::Flow);
    n["start_transform"] = t;
    robots.push_back(n);
  }
  root["robots"] = robots;
  root["keyframes"]["max_components"] = mo.max_components;
  root["reduction"]["max_divergence"] = mo.max_divergence;
  root["exports"]["period_s"] = mo.export_period_s;
  root["exports"]["octomap_resolution"] = mo.octomap_resolution;
  root["exports"]["ply_points"] = mo.ply_points;
  root["exports"]["max_range"] = m.grid_max_range;
  root["method"] = std::string(baselines::to_string(m.method));
  root["baseline"]["resolution"] = m.baseline_resolution;
  root["products"]["keyframe_priority"] = mo.keyframe_priority;
  root["products"]["keyframe_deadline_s"] = mo.keyframe_deadline_s;
  root["products"]["summary_period_s"] = mo.summary_period_s;
  root["products"]["summary_priority"] = mo.summary_priority;
  root["products"]["summary_deadline_s"] = mo.summary_deadline_s;
  root["dds"]["domain_id"] = m.domain_id;
  root["dds"]["transport"] = m.transport;
  root["dds"]["stall_timeout_s"] = mo.stall_timeout_s;
  io::yaml::write_dds_network(network_of(m, "mothership"), root["dds"]);
  write_security(m, "mothership", root["dds"]);
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::Comment("Written by speleo-mission from " + m.file.string() + " (the mothership)")
      << YAML::Newline << root;
  return std::string(out.c_str()) + "\n";
}

std::string relay_mission_yaml(const MissionOptions& m) {
  YAML::Node root = io::yaml::load_yaml_file(m.file);
  write_security(m, "", root["dds"]);  // speleo-relay picks its identity: relay or earth
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::Comment("Written by speleo-mission from " + m.file.string() + " (the relay and Earth station)")
      << YAML::Newline << root;
  return std::string(out.c_str()) + "\n";
}

namespace {

/// The roles @p role exchanges data with (MissionOptions::peers_by_role).
[[nodiscard]] bool exchanges_with(const std::string& role, const std::string& other) {
  const auto robot = [](const std::string& r) { return r.rfind("robot", 0) == 0; };
  if (robot(role)) return robot(other) || other == "mothership";
  if (role == "mothership") return robot(other) || other == "relay";
  if (role == "relay") return other == "mothership" || other == "earth";
  if (role == "earth") return other == "relay";
  return true;
}

/// @p m's initial peers as @p role sees them with peers_by_role: its own host's, its partners' hosts', and
/// the listed addresses of no host.
[[nodiscard]] std::vector<std::string> peers_of(const MissionOptions& m, const std::string& role) {
  std::vector<std::string> out;
  for (const std::string& address : *m.network.initial_peers) {
    bool known = false, wanted = false;
    for (const auto& [other, host] : m.hosts) {
      if (host.address != address) continue;
      known = true;
      wanted = wanted || other == role || exchanges_with(role, other);
    }
    if (!known || wanted) out.push_back(address);
  }
  return out;
}

}  // namespace

io::yaml::DdsNetworkFields network_of(const MissionOptions& m, const std::string& role) {
  io::yaml::DdsNetworkFields net = m.network;
  const auto it = m.hosts.find(role);
  if (it != m.hosts.end()) net.interfaces = std::vector<std::string>{it->second.address};
  if (m.peers_by_role && net.initial_peers) net.initial_peers = peers_of(m, role);
  return net;
}

std::vector<std::string> relay_network_args(const MissionOptions& m, const std::string& role) {
  const io::yaml::DdsNetworkFields net = network_of(m, role);
  std::vector<std::string> args;
  for (const std::string& a : net.interfaces.value_or(std::vector<std::string>{})) {
    args.insert(args.end(), {"--interface", a});
  }
  for (const std::string& a : net.initial_peers.value_or(std::vector<std::string>{})) {
    args.insert(args.end(), {"--peer", a});
  }
  if (net.initial_peers_range)
    args.insert(args.end(), {"--peers-range", std::to_string(*net.initial_peers_range)});
  if (net.lease_duration_s) {
    std::ostringstream lease;
    lease << *net.lease_duration_s;
    args.insert(args.end(), {"--lease-s", lease.str()});
  }
  if (net.discovery_server) {
    args.insert(args.end(), {"--discovery-server", *net.discovery_server, "--discovery-server-id",
                             std::to_string(net.discovery_server_id)});
  }
  return args;
}

}  // namespace speleo::mission
