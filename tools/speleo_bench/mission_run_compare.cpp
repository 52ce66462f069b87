// `speleo-bench evaluate --mission M --run DIR`: a real mission run against its offline flight.
#include "mission_run_compare.hpp"

#include <sstream>
#include <string_view>

#include "json_file.hpp"
#include "speleo/io/atomic_file.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::bench::mission_eval {
namespace {

using nlohmann::json;

/// The value at @p path (dot-separated) of @p j, which must exist and be a number (or a string when
/// @p text); errors name the file and the field.
const json& field(const json& j, const std::filesystem::path& file, const std::string& path,
                  bool text = false) {
  const json* at = &j;
  std::size_t from = 0;
  while (from <= path.size()) {
    const std::size_t dot = std::min(path.find('.', from), path.size());
    const std::string name = path.substr(from, dot - from);
    if (!at->is_object() || !at->contains(name)) throw io::ReadError(file, path + ": missing");
    at = &(*at)[name];
    from = dot + 1;
  }
  if (text ? !at->is_string() : !at->is_number()) throw io::ReadError(file, path + ": wrong type");
  return *at;
}

/// Each robot's map as @p held holds it against the robot's offline final map.
json maps_row(const baselines::OccupiedKeys& held,
              const std::map<std::uint32_t, baselines::VoxelSet>& offline, std::uint32_t id) {
  static const baselines::VoxelSet none;
  const auto own = offline.find(id);
  const auto got = held.by_source.find(id);
  const baselines::VoxelSet& a = got == held.by_source.end() ? none : got->second;
  const baselines::VoxelSet& b = own == offline.end() ? none : own->second;
  return {{"occupied_run", a.size()}, {"occupied_offline", b.size()}, {"equal", a.keys == b.keys}};
}

json bytes_row(std::uint64_t run, std::uint64_t offline) {
  return {{"run", run}, {"offline", offline}, {"equal", run == offline}};
}

}  // namespace

MissionRun read_mission_run(const std::filesystem::path& dir) {
  MissionRun run;
  run.dir = dir;
  const std::filesystem::path mission_file = dir / "mission.json";
  const json mission = read_json_file(mission_file);
  if (!mission.contains("robots") || !mission["robots"].is_array())
    throw io::ReadError(mission_file, "robots: missing");
  const std::filesystem::path summary_file = dir / "mothership" / "summary.json";
  const json summary = read_json_file(summary_file);
  for (std::size_t i = 0; i < mission["robots"].size(); ++i) {
    const auto id = field(mission["robots"][i], mission_file, "id").get<std::uint32_t>();
    const std::filesystem::path stats_file = dir / "robots" / std::to_string(id) / "stats.json";
    const json stats = read_json_file(stats_file);
    const std::string method = field(stats, stats_file, "method", true).get<std::string>();
    if (i == 0) run.method = method;
    if (method != run.method)
      throw io::ReadError(stats_file, "method: " + method + ", robot 0's is " + run.method);
    MissionRun::Robot& robot = run.robots[id];
    robot.bytes_published = field(stats, stats_file, "bytes_published").get<std::uint64_t>();
    if (run.method == "gmm") {
      robot.messages = field(stats, stats_file, "keyframes_published").get<std::uint64_t>();
    } else {
      robot.messages = field(stats, stats_file, "baseline.change_sets_published").get<std::uint64_t>();
      robot.chunks = field(stats, stats_file, "baseline.chunks_published").get<std::uint64_t>();
    }
  }
  if (run.method != "gmm") {
    if (const std::string m = field(summary, summary_file, "baseline.method", true).get<std::string>();
        m != run.method)
      throw io::ReadError(summary_file, "baseline.method: " + m + ", the robots' is " + run.method);
    run.resolution = field(summary, summary_file, "baseline.resolution").get<double>();
    run.mothership_bytes_received =
        field(summary, summary_file, "baseline.bytes_received").get<std::uint64_t>();
    run.mothership = baselines::read_occupied_keys(dir / "mothership" / "baseline_occupied_keys.csv");
    if (const auto earth = dir / "earth" / "baseline_occupied_keys.csv"; std::filesystem::exists(earth))
      run.earth = baselines::read_occupied_keys(earth);
  }
  return run;
}

json compare_mission_run(const MissionRun& run, const MissionResults& offline, const ResolutionResult* at,
                         const baselines::VoxelSet& surface, const baselines::VoxelSet& truth) {
  json out = {{"run", run.dir.string()}, {"method", run.method}};
  const bool gmm = run.method == "gmm";
  const BaselineResult* baseline = gmm || !at ? nullptr : run.method == "og" ? &at->og : &at->om;
  const auto* by_robot = gmm || !at ? nullptr : run.method == "og" ? &at->og_by_robot : &at->om_by_robot;
  bool all_equal = true;
  json robots = json::object();
  for (const auto& [id, r] : run.robots) {
    std::uint64_t offline_bytes = 0, offline_messages = 0;
    for (const Message& m : gmm ? offline.gmm_paper : baseline->messages) {
      if (m.robot != id) continue;
      offline_bytes += m.bytes;
      ++offline_messages;
    }
    json row = {{"messages", bytes_row(r.messages, offline_messages)}};
    all_equal = all_equal && r.messages == offline_messages;
    if (gmm) {
      // Keyframe samples (IDL) against the paper's 40 K + 28 B form: not the same encoding.
      row["bytes_published"] = r.bytes_published;
      row["bytes_paper_form_offline"] = offline_bytes;
    } else {
      const std::uint64_t headers = 24 * (r.chunks - std::min(r.chunks, r.messages));
      const std::uint64_t net = run.method == "og" ? r.bytes_published - headers : r.bytes_published;
      row["chunks"] = r.chunks;
      row["bytes"] = bytes_row(net, offline_bytes);
      row["chunk_header_bytes"] = run.method == "og" ? headers : 0;
      row["received_map"] = maps_row(run.mothership, *by_robot, id);
      all_equal = all_equal && net == offline_bytes && row["received_map"]["equal"].get<bool>();
      if (run.earth) row["earth_map"] = maps_row(*run.earth, *by_robot, id);
    }
    robots[std::to_string(id)] = row;
  }
  out["robots"] = robots;
  if (!gmm && at) {
    out["resolution"] = run.resolution;
    out["mothership_bytes_received"] = run.mothership_bytes_received;
    out["fused"] = fidelity_json(score_fidelity(run.mothership.fused, surface, truth));
    if (run.earth) {
      // The Earth map is what the relay's links allowed: equal to the mothership's once all arrived.
      out["earth"] = {{"fused", fidelity_json(score_fidelity(run.earth->fused, surface, truth))},
                      {"fused_equals_mothership", run.earth->fused.keys == run.mothership.fused.keys}};
    }
    out["offline_union"] = fidelity_json(run.method == "og" ? at->og.fidelity : at->om.fidelity);
  }
  out["all_equal"] = all_equal;
  return out;
}

}  // namespace speleo::bench::mission_eval
