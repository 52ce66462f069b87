/// @file exporter.cpp
/// @brief The export folder, one snapshot at a time (see exporter.hpp and mothership/README.md).

#include "speleo/mothership/exporter.hpp"

#include <octomap/OcTree.h>

#include <cstdio>
#include <sstream>

#include "speleo/io/atomic_file.hpp"
#include "speleo/io/gmm_json.hpp"
#include "speleo/mothership/map_codec.hpp"

namespace speleo::mothership {
namespace {

void put_f32(std::string& s, float v) {
  s.append(reinterpret_cast<const char*>(&v), 4);
}

[[nodiscard]] nlohmann::json vec(const Eigen::Vector3f& v) {
  return {v.x(), v.y(), v.z()};
}

}  // namespace

std::array<std::uint8_t, 3> robot_colour(std::uint32_t id) {
  static constexpr std::array<std::array<std::uint8_t, 3>, 10> kPalette = {{{31, 119, 180},
                                                                            {255, 127, 14},
                                                                            {44, 160, 44},
                                                                            {214, 39, 40},
                                                                            {148, 103, 189},
                                                                            {140, 86, 75},
                                                                            {227, 119, 194},
                                                                            {127, 127, 127},
                                                                            {188, 189, 34},
                                                                            {23, 190, 207}}};
  return kPalette[id % kPalette.size()];
}

std::string encode_robot_ply(const SampledPoints& pts) {
  std::string s = "ply\nformat binary_little_endian 1.0\ncomment speleo mothership map, coloured by robot\n";
  s += "element vertex " + std::to_string(pts.points.size()) + "\n";
  s += "property float x\nproperty float y\nproperty float z\n";
  s += "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty int robot\nend_header\n";
  s.reserve(s.size() + pts.points.size() * 19);
  for (std::size_t i = 0; i < pts.points.size(); ++i) {
    const Eigen::Vector3f& p = pts.points[i];
    put_f32(s, p.x());
    put_f32(s, p.y());
    put_f32(s, p.z());
    const auto c = robot_colour(pts.robot_ids[i]);
    s.append(reinterpret_cast<const char*>(c.data()), 3);
    const auto robot = static_cast<std::int32_t>(pts.robot_ids[i]);
    s.append(reinterpret_cast<const char*>(&robot), 4);
  }
  return s;
}

std::string encode_octomap_bt(const occupancy::OccupancyGrid& grid) {
  octomap::OcTree tree(grid.resolution());
  const std::span<const float> values = grid.values();
  for (std::uint32_t i = 0; i < values.size(); ++i) {
    if (values[i] == 0.0f) continue;  // never observed
    const Eigen::Vector3d c = grid.voxel_centre(i);
    tree.setNodeValue(
        octomap::point3d(static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z())),
        values[i], true);
  }
  tree.updateInnerOccupancy();
  std::ostringstream out;
  tree.writeBinary(out);
  return out.str();
}

Exporter::Exporter(const MothershipOptions& options) : options_(options) {
  std::filesystem::create_directories(options_.output_dir);
}

nlohmann::json Exporter::summary(const CoreSnapshot& core, const ServiceState& state,
                                 std::uint64_t stamp_ns) const {
  nlohmann::json robots = nlohmann::json::array();
  for (const auto& [id, c] : core.robots) {
    nlohmann::json reasons = nlohmann::json::object();
    for (const auto& [reason, n] : c.rejected_by_reason) reasons[reason] = n;
    std::size_t components = 0;
    for (const MapComponent& m : core.map.components) components += m.robot_id == id ? 1 : 0;
    const auto miss = state.deadline_misses.find(id);
    robots.push_back(
        {{"robot_id", id},
         {"known", options_.robot(id) != nullptr},
         {"keyframes_received", c.received},
         {"keyframes_fused", c.fused},
         {"keyframes_rejected", c.rejected},
         {"keyframes_duplicate", c.duplicates},
         {"bytes_received", c.bytes_received},
         {"last_sequence", c.last_sequence ? nlohmann::json(*c.last_sequence) : nlohmann::json()},
         {"components", components},
         {"deadline_misses", miss == state.deadline_misses.end() ? 0 : miss->second},
         {"rejected_by_reason", reasons}});
  }
  const Box box = core.map.mean_bounds();
  nlohmann::json bbox = box.empty() ? nlohmann::json{{"min", nullptr}, {"max", nullptr}}
                                    : nlohmann::json{{"min", vec(box.min)}, {"max", vec(box.max)}};
  std::size_t merged = 0;
  for (const KeyframeRecord& k : core.map.keyframes) merged += k.components_in - k.components_added;
  char digest[17];
  std::snprintf(digest, sizeof digest, "%016llx", static_cast<unsigned long long>(core.map.digest()));
  nlohmann::json j = {{"mission", options_.mission},
                      {"mothership_id", options_.mothership_id},
                      {"stamp_ns", stamp_ns},
                      {"robots", robots},
                      {"components", core.map.components.size()},
                      {"keyframes", core.map.keyframes.size()},
                      {"components_merged", merged},
                      {"bbox", bbox},
                      {"map_digest", digest},
                      {"journal",
                       {{"bytes", core.journal_bytes},
                        {"replayed_records", core.replay.records},
                        {"dropped_tail_bytes", core.replay.dropped_bytes},
                        {"tail_problem", core.replay.tail_problem}}},
                      {"exports", exports_ + 1}};
  for (const auto& [k, v] : state.extra.items()) j[k] = v;
  return j;
}

void Exporter::write_robots_csv(const CoreSnapshot& core, const ServiceState& state, double t_s) {
  for (const auto& [id, c] : core.robots) {
    const auto [it, first] = last_bytes_.try_emplace(id, std::make_pair(0.0, std::uint64_t{0}));
    const double dt = t_s - it->second.first;
    const double rate = dt > 0.0 ? 8.0 * static_cast<double>(c.bytes_received - it->second.second) / dt : 0.0;
    it->second = {t_s, c.bytes_received};
    const auto miss = state.deadline_misses.find(id);
    char row[256];
    std::snprintf(row, sizeof row, "%.3f,%u,%llu,%llu,%.1f,%llu\n", t_s, id,
                  static_cast<unsigned long long>(c.fused), static_cast<unsigned long long>(c.bytes_received),
                  rate,
                  static_cast<unsigned long long>(miss == state.deadline_misses.end() ? 0 : miss->second));
    robots_csv_rows_ += row;
  }
  io::write_file_atomic(file("robots.csv"),
                        "t_s,robot_id,keyframes,bytes,rate_bps,deadline_misses\n" + robots_csv_rows_);
}

void Exporter::write_all(const CoreSnapshot& core, const ServiceState& state, double t_s,
                         std::uint64_t stamp_ns) {
  const gmm::KeyframeGmm mixture = core.map.mixture();
  if (!mixture.mixture.empty()) io::write_map_json(file("map.json"), mixture);
  const std::vector<std::uint8_t> sgmm = encode_map_sgmm(mixture.mixture);
  io::write_file_atomic(file("map.sgmm"),
                        std::string_view(reinterpret_cast<const char*>(sgmm.data()), sgmm.size()));

  std::mt19937_64 rng(core.map.digest());  // the same map, the same points (byte-equal exports)
  io::write_file_atomic(file("map.ply"),
                        encode_robot_ply(sample_points(core.map, options_.exports.ply_points, rng)));

  const Box box = core.map.bounds();
  if (!box.empty() && !core.map.components.empty()) {
    OccupancyQuery q;
    const double pad = 2.0 * options_.exports.octomap_resolution;
    q.min = box.min.cast<double>() - Eigen::Vector3d::Constant(pad);
    q.max = box.max.cast<double>() + Eigen::Vector3d::Constant(pad);
    q.resolution = options_.exports.octomap_resolution;
    q.max_range = options_.exports.max_range;
    q.max_points_per_keyframe = options_.exports.max_points_per_keyframe;
    q.max_voxels = options_.exports.max_voxels;
    io::write_file_atomic(file("map.bt"), encode_octomap_bt(occupancy_in_box(core.map, q)));
  }

  write_robots_csv(core, state, t_s);
  std::string traj = "robot_id,stamp_ns,x,y,z\n";
  for (const auto& [id, points] : state.trajectories) {
    for (const TrajectoryPoint& p : points) {
      char row[160];
      std::snprintf(row, sizeof row, "%u,%llu,%.4f,%.4f,%.4f\n", id,
                    static_cast<unsigned long long>(p.stamp_ns), p.position.x(), p.position.y(),
                    p.position.z());
      traj += row;
    }
  }
  io::write_file_atomic(file("trajectories.csv"), traj);
  io::write_file_atomic(file("summary.json"), summary(core, state, stamp_ns).dump(2) + "\n");
  ++exports_;
}

CoreSnapshot export_from_journal(const MothershipOptions& options, std::uint64_t stamp_ns) {
  const FusionCore core(options, options.output_dir / "journal.sgj");
  CoreSnapshot snap = core.snapshot();
  Exporter exporter(options);
  exporter.write_all(snap, ServiceState{}, 0.0, stamp_ns);
  return snap;
}

}  // namespace speleo::mothership
