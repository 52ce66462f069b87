/// @file peer_duplicates_test.cpp
/// @brief A real speleo-robot process receives a peer's keyframes twice: a probe publishes 10 keyframes as
/// robot 2 and exits, then a second probe (the peer restarted with nothing remembered) publishes 15 as robot
/// 2 again, sequence numbers 0-14. The robot applies each (robot_id, sequence_number) once: 15 applied, the
/// 10 repeats counted as duplicates (stats.json peer_keyframe_duplicates, peers.2.duplicates). The oracle is
/// the probes' own records of what they wrote. Domain 160 (udp).

#include <signal.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <utility>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "probe_runner.hpp"

namespace speleo::test {
namespace {

using std::chrono::milliseconds;

const DdsCase kCase{"udp", 160};

/// Robot 1 with peer 2: a 1 m flight in the procedural cave, then it keeps serving until stopped.
[[nodiscard]] std::string robot_yaml() {
  std::string y;
  y += "robot: {id: 1, start_transform: [0, 0, 0, 0, 0, 0.23]}\n";
  y += "peers:\n  - {id: 2, start_transform: [4, 0, 0, 0, 0, 0.23]}\n";
  y += "input:\n  kind: flight\n  world: procedural:seed=7\n  rate_hz: 10\n";
  y += "  waypoints: [[0, 0, 0, 0.23], [1, 0.23, 0]]\n";
  y += "camera: {width: 160, height: 120, min_range: 0.1, max_range: 10.0, noise: false}\n";
  y += "gmm: {components: 20, max_iterations: 10}\n";
  y += "grid: {size_m: [10, 10, 6], resolution: 0.2, max_range: 10.0}\n";
  y += "dds: {domain_id: " + std::to_string(kCase.domain_id) + ", transport: " + kCase.transport + "}\n";
  return y;
}

[[nodiscard]] std::optional<nlohmann::json> read_stats(const std::filesystem::path& dir) {
  const std::filesystem::path f = dir / "stats.json";
  if (!std::filesystem::exists(f)) return std::nullopt;
  nlohmann::json j = nlohmann::json::parse(read_file(f), nullptr, false);
  if (!j.is_object() || !j["peers"].contains("2")) return std::nullopt;
  return j;
}

/// Polls stats.json (every 20 ms) until peer 2's counters reach @p received and @p applied.
[[nodiscard]] std::optional<nlohmann::json> wait_for_peer(const std::filesystem::path& dir, int received,
                                                          int applied, milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto s = read_stats(dir)) {
      const nlohmann::json& p = (*s)["peers"]["2"];
      if (p["received"].get<int>() >= received && p["applied"].get<int>() >= applied) return s;
    }
    std::this_thread::sleep_for(milliseconds(20));
  }
  return std::nullopt;
}

/// Publishes @p count keyframes as robot 2 once the robot's reader matched; the (robot, sequence) pairs
/// it wrote, from its dump.
[[nodiscard]] std::set<std::pair<std::uint32_t, std::uint64_t>> publish_as_peer(const ScratchDir& dir,
                                                                                int count,
                                                                                const std::string& name) {
  const std::filesystem::path dump = dir / (name + ".jsonl");
  ChildProcess pub(probe_args("publish-keyframes", kCase,
                              {"--robot-id", "2", "--count", std::to_string(count), "--components", "20",
                               "--wait-readers", "1", "--wait-s", "40", "--dump", dump.string()}),
                   dir / (name + ".log"));
  EXPECT_EQ(pub.wait(milliseconds(60000)), 0) << pub.output();
  std::set<std::pair<std::uint32_t, std::uint64_t>> written;
  for (const std::string& line : dump_lines(dump)) {
    const nlohmann::json j = nlohmann::json::parse(line);
    written.emplace(j["robot_id"].get<std::uint32_t>(), j["sequence_number"].get<std::uint64_t>());
  }
  return written;
}

TEST(PeerDuplicates, AKeyframeSentAgainIsAppliedOnceAndCountedAsADuplicate) {
  const ScratchDir dir;
  write_file(dir / "robot1.yaml", robot_yaml());
  const std::filesystem::path out = dir / "out1";
  ChildProcess robot({(binary_dir() / "robot_agent" / "speleo-robot").string(), "--config",
                      (dir / "robot1.yaml").string(), "--output", out.string()},
                     dir / "robot1.log");

  const auto first = publish_as_peer(dir, 10, "first");
  ASSERT_EQ(first.size(), 10u);
  ASSERT_TRUE(wait_for_peer(out, 10, 10, milliseconds(20000))) << robot.output();
  const auto second = publish_as_peer(dir, 15, "second");
  ASSERT_EQ(second.size(), 15u);
  std::set<std::pair<std::uint32_t, std::uint64_t>> repeated, all = first;
  for (const auto& k : second) (first.count(k) ? repeated : all).insert(k);
  ASSERT_EQ(repeated.size(), 10u) << "the second probe did not resend the first one's sequence numbers";

  const auto s = wait_for_peer(out, 25, static_cast<int>(all.size()), milliseconds(20000));
  ASSERT_TRUE(s) << robot.output();
  const nlohmann::json& p = (*s)["peers"]["2"];
  EXPECT_EQ(p["applied"].get<std::size_t>(), all.size());
  EXPECT_EQ(p["distinct"].get<std::size_t>(), all.size());
  EXPECT_EQ(p["duplicates"].get<std::size_t>(), repeated.size());
  EXPECT_EQ(p["sequence_gaps"].get<int>(), 0);
  EXPECT_EQ(p["out_of_order"].get<int>(), 0);
  EXPECT_EQ((*s)["peer_keyframe_duplicates"].get<std::size_t>(), repeated.size());
  EXPECT_EQ((*s)["peer_keyframes_received"].get<std::size_t>(), first.size() + second.size());

  robot.send(SIGTERM);
  ASSERT_EQ(robot.wait(milliseconds(20000)), 0) << robot.output();
  const auto final_stats = read_stats(out);
  ASSERT_TRUE(final_stats);
  EXPECT_EQ((*final_stats)["peers"]["2"]["applied"].get<std::size_t>(), all.size());
}

}  // namespace
}  // namespace speleo::test
