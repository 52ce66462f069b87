/// @file explore_dds_scoring.cpp
/// @brief A dds / tc trial scored from its robots' logs (explore_dds_scoring.hpp).

#include "explore_dds_scoring.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "json_file.hpp"
#include "speleo/explore/ground_contact.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::bench {
namespace {

using nlohmann::json;

/// The rows of a CSV of numbers whose first line is exactly @p header.
std::vector<std::vector<double>> read_numbers_csv(const std::filesystem::path& file,
                                                  const std::string& header) {
  std::ifstream in(file);
  if (!in) throw io::ReadError(file, "cannot be read");
  std::string line;
  if (!std::getline(in, line) || line != header)
    throw io::ReadError(file, "line 1: expected '" + header + "'");
  const auto columns = static_cast<std::size_t>(std::count(header.begin(), header.end(), ',') + 1);
  std::vector<std::vector<double>> rows;
  for (std::size_t number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    std::vector<double> row;
    std::stringstream cells(line);
    std::string cell;
    while (std::getline(cells, cell, ',')) {
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str() || *end != '\0' || !std::isfinite(v))
        throw io::ReadError(file, "line " + std::to_string(number) + ": '" + cell + "' is not a number");
      row.push_back(v);
    }
    if (row.size() != columns)
      throw io::ReadError(file, "line " + std::to_string(number) + ": expected " + std::to_string(columns) +
                                    " values, got " + std::to_string(row.size()));
    rows.push_back(std::move(row));
  }
  return rows;
}

double percentile(std::vector<double> v, double q) {  // nearest rank
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}

/// The value of a step series (times ascending) at @p t: the last row at or before it, else @p before.
template <class Row, class Get>
auto step_value(const std::vector<Row>& rows, double t, Get get, decltype(get(rows.front())) before) {
  auto value = before;
  for (const Row& r : rows) {
    if (r[0] > t + 1e-9) break;
    value = get(r);
  }
  return value;
}

/// Ground-truth contacts from the robots' flown.csv, sampled every 0.1 s of team time as the fast mode
/// steps (explore/ground_contact.hpp, the fast mode's body radius and cylinder model). A robot without a
/// flown.csv is left out.
void score_contacts(const explore::ExplorationWorld& world, const std::vector<RobotLogs>& logs, double t0,
                    double duration_s, Scored& out) {
  const explore::TeamOptions team;
  std::vector<double> times;
  for (std::size_t k = 0; static_cast<double>(k) * team.step_s <= duration_s + 1e-9; ++k)
    times.push_back(t0 + static_cast<double>(k) * team.step_s);
  std::vector<std::vector<Eigen::Vector3d>> paths;
  std::vector<std::size_t> which;  // paths[j] is logs[which[j]]'s
  for (std::size_t i = 0; i < logs.size(); ++i) {
    if (logs[i].flown.empty()) continue;
    std::vector<explore::PathPoint> path;
    for (const auto& row : logs[i].flown) path.push_back({row[0], Eigen::Vector3d(row[1], row[2], row[3])});
    paths.push_back(explore::resample_path(path, times));
    which.push_back(i);
  }
  const explore::CaveContactCheck cave(*world.scene, team.body_radius_m);
  const planning::InterRobotOptions& cyl = team.explorer.inter_robot;
  const explore::ContactCounts c =
      explore::count_contacts(cave, paths, times, team.body_radius_m, cyl.robot_radius, cyl.robot_height);
  explore::TrialResult& res = out.result;
  res.cave_collisions = c.cave_collisions;
  res.robot_collisions = c.robot_collisions;
  res.cylinder_violations = c.cylinder_violations;
  res.min_robot_distance_m = c.min_robot_distance_m;
  for (std::size_t j = 0; j < which.size(); ++j) {
    explore::RobotResult& r = res.robots[which[j]];
    r.min_wall_clearance_m = c.min_wall_clearance_m[j];
    r.cave_collisions = c.robot_cave_collisions[j];
    r.first_collision_time = c.first_collision_time[j] < 0.0 ? -1.0 : c.first_collision_time[j] - t0;
    r.first_collision_position = c.first_collision_position[j];
    json& rj = out.robots[which[j]];
    rj["min_wall_clearance_m"] = r.min_wall_clearance_m;
    rj["cave_collisions"] = r.cave_collisions;
    rj["first_collision"] = r.first_collision_time < 0.0
                                ? json(nullptr)
                                : json{{"time_s", r.first_collision_time},
                                       {"position",
                                        {r.first_collision_position.x(), r.first_collision_position.y(),
                                         r.first_collision_position.z()}}};
  }
}

}  // namespace

RobotLogs read_robot(const std::filesystem::path& dir, std::uint32_t id) {
  RobotLogs r;
  r.id = id;
  r.stats = read_json_file(dir / "stats.json");
  r.frames = read_numbers_csv(dir / "coverage_frames.csv", "frame,due_team_s,done_team_s,rays,new_voxels");
  r.voxels = read_numbers_csv(dir / "observed_voxels.csv", "frame,index");
  r.link = read_numbers_csv(dir / "link_log.csv", "team_s,bytes_sent,bytes_received");
  if (std::filesystem::exists(dir / "flown.csv")) {
    for (const auto& row : read_numbers_csv(dir / "flown.csv", "unix_s,team_s,x,y,z,yaw"))
      r.flown.push_back({row[1], row[2], row[3], row[4]});
  }
  return r;
}

Scored score(const explore::ExplorationWorld& world, const std::vector<RobotLogs>& logs,
             const ExploreBenchOptions& o, const std::filesystem::path& run_dir) {
  const sim::VoxelGrid& truth = world.truth;
  Scored out;
  double t0 = std::numeric_limits<double>::infinity();
  for (const RobotLogs& r : logs) {
    if (!r.frames.empty()) t0 = std::min(t0, r.frames.front()[1]);
  }
  if (!std::isfinite(t0)) throw io::ReadError(run_dir, "no robot recorded a frame (coverage_frames.csv)");
  out.t0 = t0;
  struct Event {
    double t;
    std::size_t index;
  };
  std::vector<Event> events;
  for (const RobotLogs& r : logs) {
    std::map<long long, double> done;  // frame -> done team time
    std::size_t fresh_total = 0;
    for (const auto& f : r.frames) {
      done[std::llround(f[0])] = std::max(f[1], f[2]) - t0;  // not before the time the frame shows
      fresh_total += static_cast<std::size_t>(f[4]);
    }
    if (fresh_total != r.voxels.size())
      throw io::ReadError(run_dir / "robots" / std::to_string(r.id) / "observed_voxels.csv",
                          std::to_string(r.voxels.size()) + " voxels, but coverage_frames.csv counts " +
                              std::to_string(fresh_total));
    for (const auto& v : r.voxels) {
      const auto it = done.find(std::llround(v[0]));
      const auto index = static_cast<std::size_t>(v[1]);
      if (it == done.end() || index >= truth.cells.size())
        throw io::ReadError(run_dir / "robots" / std::to_string(r.id) / "observed_voxels.csv",
                            "a voxel of an unknown frame or outside the lattice");
      events.push_back({it->second, index});
    }
  }
  std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
  std::size_t targets = 0;
  for (sim::VoxelState s : truth.cells) targets += s != sim::VoxelState::outside ? 1 : 0;
  std::vector<std::uint8_t> seen(truth.cells.size(), 0);
  std::size_t observed = 0, next = 0;
  explore::TrialResult& res = out.result;
  res.sent_bytes.assign(logs.size(), {});
  res.received_bytes.assign(logs.size(), {});
  res.robots.resize(logs.size());
  for (std::size_t i = 0; i < logs.size(); ++i) res.robots[i].id = logs[i].id;
  std::vector<double> times;
  for (double t = 0.0; t < o.duration_s - 1e-9; t += 1.0) times.push_back(t);
  times.push_back(o.duration_s);
  for (const double t : times) {
    for (; next < events.size() && events[next].t <= t + 1e-9; ++next) {
      const std::size_t k = events[next].index;
      if (seen[k] != 0) continue;
      seen[k] = 1;
      observed += truth.cells[k] != sim::VoxelState::outside ? 1 : 0;
    }
    res.coverage.push_back({t, static_cast<double>(observed) / static_cast<double>(targets)});
    for (std::size_t i = 0; i < logs.size(); ++i) {
      const RobotLogs& r = logs[i];
      res.sent_bytes[i].push_back(step_value(
          r.link, t + t0, [](const std::vector<double>& x) { return x[1]; }, 0.0));
      res.received_bytes[i].push_back(step_value(
          r.link, t + t0, [](const std::vector<double>& x) { return x[2]; }, 0.0));
      const Eigen::Vector3d first = r.flown.empty()
                                        ? Eigen::Vector3d::Zero()
                                        : Eigen::Vector3d(r.flown[0][1], r.flown[0][2], r.flown[0][3]);
      res.robots[i].path.push_back(step_value(
          r.flown, t + t0, [](const std::vector<double>& x) { return Eigen::Vector3d(x[1], x[2], x[3]); },
          first));
    }
  }
  // Per robot: what it did, how late it ran, its bytes.
  for (std::size_t i = 0; i < logs.size(); ++i) {
    const RobotLogs& r = logs[i];
    std::vector<double> late;
    for (const auto& f : r.frames) late.push_back(f[2] - f[1]);
    res.robots[i].frames = r.frames.size();
    res.robots[i].keyframes = r.stats.value("keyframes_made", std::size_t{0});
    const json& e = r.stats.contains("explore") ? r.stats["explore"] : json(nullptr);
    const std::size_t due = static_cast<std::size_t>(std::floor(o.duration_s * o.frame_rate_hz)) + 1;
    out.robots.push_back(
        {{"id", r.id},
         {"frames_processed", r.frames.size()},
         {"frames_due", due},
         {"frame_lateness_s",
          {{"p50", percentile(late, 0.5)},
           {"p99", percentile(late, 0.99)},
           {"max", late.empty() ? 0.0 : *std::max_element(late.begin(), late.end())}}},
         {"voxels_observed", r.voxels.size()},
         {"bytes_published", r.stats.value("bytes_published", std::uint64_t{0})},
         {"peer_bytes_received", r.stats.value("peer_bytes_received", std::uint64_t{0})},
         {"keyframes_published", r.stats.value("keyframes_published", std::uint64_t{0})},
         {"link_log_final",
          r.link.empty() ? json(nullptr)
                         : json{{"bytes_sent", r.link.back()[1]}, {"bytes_received", r.link.back()[2]}}},
         {"plans", e.is_object() ? e.value("plans", json(0)) : json(0)},
         {"plans_late", e.is_object() ? e.value("plans_late", json(0)) : json(0)},
         {"plan_lateness_s", e.is_object() ? e.value("plan_lateness_s", json(nullptr)) : json(nullptr)},
         {"distance_flown_m", e.is_object() ? e.value("distance_flown_m", json(0.0)) : json(0.0)},
         {"min_peer_distance_m",
          e.is_object() ? e.value("min_peer_distance_m", json(nullptr)) : json(nullptr)},
         {"cpu_share", r.stats.contains("cpu") ? r.stats["cpu"].value("share", 0.0) : 0.0}});
  }
  score_contacts(world, logs, t0, o.duration_s, out);
  return out;
}

/// The mothership's count of bytes received per robot (summary.json; og: its baseline section).
json mothership_bytes(const std::filesystem::path& run_dir, const std::string& method) {
  const std::filesystem::path file = run_dir / "mothership" / "summary.json";
  if (!std::filesystem::exists(file)) return nullptr;
  const json s = read_json_file(file);
  const json& robots = method == "gmm" ? s.value("robots", json::array())
                                       : s.value("baseline", json::object()).value("robots", json::array());
  json out = json::object();
  for (const json& r : robots) out[std::to_string(r.value("robot_id", 0))] = r.value("bytes_received", 0);
  return out;
}

}  // namespace speleo::bench
