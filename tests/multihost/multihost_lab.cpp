/// @file multihost_lab.cpp
/// @brief The multi-host tests' network, mission runs, progress polling and journal oracle.

#include "multihost_lab.hpp"

#include <sstream>
#include <stdexcept>
#include <thread>

#include "speleo/mothership/journal.hpp"
#include "test_env.hpp"

namespace speleo::test {

std::filesystem::path netns_script() {
  return source_dir() / "deploy" / "netns" / "speleo-netns.sh";
}
std::filesystem::path forwarder_bin() {
  return binary_dir() / "deploy" / "netns" / "speleo-link-forwarder";
}
std::filesystem::path multihost_mission(const std::string& name) {
  return source_dir() / "tests" / "multihost" / name;
}

std::optional<std::string> netns_unavailable() {
  const CommandResult r = run_command({netns_script().string(), "check"}, 30);
  if (r.exit_code == 0) return std::nullopt;
  return "multi-host tests need network namespaces: " + r.output;
}

NetnsLab::NetnsLab(std::string prefix, std::string subnet, const std::vector<std::string>& hosts)
    : prefix_(std::move(prefix)) {
  std::vector<std::string> argv = {netns_script().string(), "up", prefix_, subnet};
  argv.insert(argv.end(), hosts.begin(), hosts.end());
  const CommandResult r = run_command(argv, 60);
  if (r.exit_code != 0) {
    (void)run_command({netns_script().string(), "down", prefix_}, 60);
    throw std::runtime_error("speleo-netns.sh up failed: " + r.output);
  }
}

NetnsLab::~NetnsLab() {
  (void)run_command({netns_script().string(), "down", prefix_}, 60);
}

void NetnsLab::link(const std::string& name, bool up) const {
  const CommandResult r =
      run_command({netns_script().string(), "link", prefix_, name, up ? "up" : "down"}, 30);
  if (r.exit_code != 0) throw std::runtime_error("speleo-netns.sh link failed: " + r.output);
}

std::vector<std::string> NetnsLab::in(const std::string& name, std::vector<std::string> argv) const {
  argv.insert(argv.begin(), {"/usr/sbin/ip", "netns", "exec", prefix_ + "-" + name});
  return argv;
}

nlohmann::json read_json_file(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) return nullptr;
  return nlohmann::json::parse(read_file(path), nullptr, false);
}

bool MissionProgress::complete(const std::vector<std::uint32_t>& robots) const {
  for (std::uint32_t id : robots) {
    const auto p = published.find(id), f = fused.find(id);
    const auto d = input_done.find(id);
    if (p == published.end() || f == fused.end() || d == input_done.end()) return false;
    if (!d->second || p->second == 0 || f->second != p->second) return false;
  }
  return true;
}

std::string MissionProgress::describe() const {
  std::ostringstream s;
  for (const auto& [id, n] : published) {
    s << "robot " << id << ": published " << n << (input_done.count(id) && input_done.at(id) ? " (done)" : "")
      << ", fused " << (fused.count(id) ? std::to_string(fused.at(id)) : "-") << "; ";
  }
  return s.str();
}

MissionProgress read_progress(const std::filesystem::path& dir, const std::vector<std::uint32_t>& robots) {
  MissionProgress p;
  for (std::uint32_t id : robots) {
    const nlohmann::json stats = read_json_file(dir / "robots" / std::to_string(id) / "stats.json");
    if (!stats.is_object()) continue;
    p.published[id] = stats.value("keyframes_published", std::uint64_t{0});
    const std::string state = stats.value("state", "");
    p.input_done[id] = state == "input_done" || state == "settled";
  }
  const nlohmann::json summary = read_json_file(dir / "mothership" / "summary.json");
  if (summary.is_object() && summary.contains("robots")) {
    for (const auto& r : summary["robots"]) {
      p.fused[r.value("robot_id", 0u)] = r.value("keyframes_fused", std::uint64_t{0});
    }
  }
  return p;
}

std::vector<JournalledKeyframe> read_journal(const std::filesystem::path& mothership_dir) {
  std::vector<JournalledKeyframe> out;
  const mothership::Journal journal(mothership_dir / "journal.sgj", false,
                                    [&](const mothership::JournalRecord& r) {
                                      out.push_back({r.robot_id, r.sequence_number, r.keyframe});
                                    });
  if (!journal.replay_report().tail_problem.empty())
    throw std::runtime_error("journal tail: " + journal.replay_report().tail_problem);
  return out;
}

std::unique_ptr<ChildProcess> start_mission(const std::filesystem::path& mission,
                                            const std::filesystem::path& out) {
  std::filesystem::create_directories(out);
  return std::make_unique<ChildProcess>(
      std::vector<std::string>{(binary_dir() / "deploy" / "mission" / "speleo-mission").string(), "run",
                               mission.string(), "--output", out.string()},
      out.parent_path() / "launcher.log");
}

}  // namespace speleo::test
