/// @file mothership_options.cpp
/// @brief The mothership config YAML -> MothershipOptions, field by field.

#include "speleo/mothership/mothership_options.hpp"

#include <cmath>
#include <optional>
#include <set>
#include <stdexcept>

#include "speleo/io/yaml_fields.hpp"

namespace speleo::mothership {
namespace {

using io::yaml::Fields;

void read_robots(const Fields& top, MothershipOptions& o) {
  const YAML::Node list = top.raw("robots");
  if (!list || list.IsNull()) return;
  if (!list.IsSequence()) top.fail("robots", "expected a list");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Fields r(top.file(), list[i], "robots[" + std::to_string(i) + "]");
    r.only({"id", "start_transform"});
    KnownRobot robot;
    robot.id = static_cast<std::uint32_t>(r.integer("id", 0, 0, UINT32_MAX, true));
    if (o.robot(robot.id) != nullptr) r.fail("id", std::to_string(robot.id) + " appears twice");
    robot.start_transform = r.pose("start_transform");
    o.robots.push_back(robot);
  }
}

void read_reduction(const Fields& f, ReductionOptions& r) {
  f.only({"enabled", "max_divergence", "max_mahalanobis", "hash_cell_m"});
  r.enabled = f.boolean("enabled", r.enabled);
  r.max_divergence = f.number("max_divergence", r.max_divergence, 0.0, 10.0);
  r.max_mahalanobis = f.number("max_mahalanobis", r.max_mahalanobis, 0.0, 100.0);
  r.hash_cell_m = f.number("hash_cell_m", r.hash_cell_m, 0.01, 100.0);
}

void read_exports(const Fields& f, ExportOptions& e) {
  f.only({"period_s", "octomap_resolution", "ply_points", "max_range", "max_points_per_keyframe",
          "max_voxels", "trajectory_period_s"});
  e.period_s = f.number("period_s", e.period_s, 0.1, 86400.0);
  e.octomap_resolution = f.number("octomap_resolution", e.octomap_resolution, 0.01, 10.0);
  e.ply_points = static_cast<std::uint32_t>(f.integer("ply_points", e.ply_points, 1, 100'000'000));
  e.max_range = f.number("max_range", e.max_range, 0.1, 1000.0);
  e.max_points_per_keyframe = static_cast<std::uint32_t>(
      f.integer("max_points_per_keyframe", e.max_points_per_keyframe, 0, 100'000'000));
  e.max_voxels = static_cast<std::uint64_t>(
      f.integer("max_voxels", static_cast<std::int64_t>(e.max_voxels), 1000, 2'000'000'000));
  e.trajectory_period_s = f.number("trajectory_period_s", e.trajectory_period_s, 0.0, 3600.0);
}

void read_products(const Fields& f, ProductOptions& p) {
  f.only({"enabled", "keyframe_priority", "keyframe_deadline_s", "summary_period_s", "summary_priority",
          "summary_deadline_s"});
  p.enabled = f.boolean("enabled", p.enabled);
  p.keyframe_priority =
      static_cast<std::uint32_t>(f.integer("keyframe_priority", p.keyframe_priority, 0, 1000));
  p.keyframe_deadline_s = f.number("keyframe_deadline_s", p.keyframe_deadline_s, 0.0, 1e7);
  p.summary_period_s = f.number("summary_period_s", p.summary_period_s, 0.0, 1e6);
  p.summary_priority = static_cast<std::uint32_t>(f.integer("summary_priority", p.summary_priority, 0, 1000));
  p.summary_deadline_s = f.number("summary_deadline_s", p.summary_deadline_s, 0.0, 1e7);
}

void read_dds(const Fields& f, DdsSettings& d) {
  std::set<std::string> keys = io::yaml::dds_network_keys();
  keys.insert({"domain_id", "transport", "stall_timeout_s", "security"});
  f.only(keys);
  d.security = io::yaml::read_security_fields(f.child("security"), "mothership");
  d.network = io::yaml::read_dds_network(f);
  d.stall_timeout_s = f.number("stall_timeout_s", d.stall_timeout_s, 0.0, 86400.0);
  d.domain_id = static_cast<std::uint32_t>(f.integer("domain_id", d.domain_id, 0, 232));
  d.transport = f.text("transport", d.transport);
  if (d.transport != "udp" && d.transport != "shm")
    f.fail("transport", "expected udp or shm, got '" + d.transport + "'");
}

}  // namespace

const KnownRobot* MothershipOptions::robot(std::uint32_t id) const {
  for (const KnownRobot& r : robots) {
    if (r.id == id) return &r;
  }
  return nullptr;
}

void MothershipOptions::validate() const {
  if (mission.empty()) throw std::invalid_argument("mission: must not be empty");
  if (output_dir.empty()) throw std::invalid_argument("output_dir: must not be empty");
  std::set<std::uint32_t> ids;
  for (const KnownRobot& r : robots) {
    if (!ids.insert(r.id).second)
      throw std::invalid_argument("robots: robot id " + std::to_string(r.id) + " appears twice");
  }
  if (keyframes.max_components < 1 || keyframes.max_components > 1024)
    throw std::invalid_argument("keyframes.max_components: must be in [1, 1024]");
  if (!(keyframes.weight_tolerance > 0.0 && keyframes.weight_tolerance < 1.0))
    throw std::invalid_argument("keyframes.weight_tolerance: must be in (0, 1)");
  if (!(reduction.max_divergence >= 0.0))
    throw std::invalid_argument("reduction.max_divergence: must be >= 0");
  if (!(reduction.hash_cell_m > 0.0)) throw std::invalid_argument("reduction.hash_cell_m: must be > 0");
  if (!(exports.period_s > 0.0)) throw std::invalid_argument("exports.period_s: must be > 0");
  if (!(exports.octomap_resolution > 0.0))
    throw std::invalid_argument("exports.octomap_resolution: must be > 0");
  if (!(exports.max_range > 0.0)) throw std::invalid_argument("exports.max_range: must be > 0");
  if (dds.domain_id > 232) throw std::invalid_argument("dds.domain_id: must be in [0, 232]");
  if (dds.transport != "udp" && dds.transport != "shm")
    throw std::invalid_argument("dds.transport: expected udp or shm");
  if (dds.security.enabled && dds.network.discovery_server)
    throw std::invalid_argument(
        "dds.security: not with a discovery server (dds.discovery): Fast DDS 2.9.1 cannot secure one (PKI-DH "
        "derives the server's GUID prefix from its certificate, so clients never find it at its well-known "
        "prefix, and server and clients abort on an assertion in SecurityManager::encode_rtps_message); use "
        "simple discovery with initial peers");
}

MothershipOptions load_mothership_options(const std::filesystem::path& path) {
  const YAML::Node root = io::yaml::load_yaml_file(path);
  const Fields top(path, root, "");
  if (!root.IsMap()) top.fail("", "expected a mapping at the top level");
  top.only({"mission", "mothership", "output_dir", "robots", "keyframes", "reduction", "exports", "journal",
            "products", "dds", "method", "baseline"});
  MothershipOptions o;
  o.mission = top.text("mission", o.mission);
  const Fields ms = top.child("mothership");
  ms.only({"id"});
  o.mothership_id = static_cast<std::uint32_t>(ms.integer("id", o.mothership_id, 0, UINT32_MAX));
  const std::filesystem::path out(top.text("output_dir", o.output_dir.string()));
  o.output_dir =
      out.is_absolute() ? out : (std::filesystem::absolute(path).parent_path() / out).lexically_normal();
  read_robots(top, o);
  const Fields kf = top.child("keyframes");
  kf.only({"max_components", "weight_tolerance"});
  o.keyframes.max_components =
      static_cast<std::uint32_t>(kf.integer("max_components", o.keyframes.max_components, 1, 1024));
  o.keyframes.weight_tolerance = kf.number("weight_tolerance", o.keyframes.weight_tolerance, 1e-9, 0.5);
  read_reduction(top.child("reduction"), o.reduction);
  read_exports(top.child("exports"), o.exports);
  const Fields j = top.child("journal");
  j.only({"fsync"});
  o.journal.fsync = j.boolean("fsync", o.journal.fsync);
  read_products(top.child("products"), o.products);
  read_dds(top.child("dds"), o.dds);
  const std::string method = top.text("method", "gmm");
  const std::optional<baselines::MapMethod> m = baselines::parse_map_method(method);
  if (!m) top.fail("method", "expected gmm, og or om, got '" + method + "'");
  o.method = *m;
  const Fields bl = top.child("baseline");
  bl.only({"resolution"});
  o.baseline_resolution = bl.number("resolution", o.baseline_resolution, 0.01, 10.0);
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    throw io::ReadError(path, e.what());
  }
  return o;
}

}  // namespace speleo::mothership
