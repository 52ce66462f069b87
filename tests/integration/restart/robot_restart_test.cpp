/// @file robot_restart_test.cpp
/// @brief kill -9 a robot mid-mission and restart it (issue 9, labels fault and integration, domain 161): a
/// real speleo-robot and speleo-mothership over UDP on this host.
///  1. The robot flies with no mothership up yet and is killed (SIGKILL) after a few keyframes: nobody ever
///     acknowledged them, so only its outbox (DIR/outbox.sgo) still has them.
///  2. The mothership starts; the robot is restarted on the same folder: it publishes the outbox again and
///     numbers its new keyframes after the old ones. Killed again once the mothership holds some new ones.
///  3. Restarted a second time (this time every old keyframe is one the mothership holds: duplicates), it
///     flies to the end.
/// Oracle: the robot's own record of what it published (the outbox, read back after it stopped) and, for
/// run 1, its last stats.json before the kill; against them the mothership's journal: the same (robot,
/// sequence number) set, each once, with the same stamps and mixtures, and the mothership counted the
/// re-published ones as duplicates.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "outbox_journal_oracle.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

using namespace std::chrono_literals;
using Json = nlohmann::json;

constexpr int kDomain = 161;

std::filesystem::path robot_bin() {
  return binary_dir() / "robot_agent" / "speleo-robot";
}
std::filesystem::path mothership_bin() {
  return binary_dir() / "mothership" / "speleo-mothership";
}

/// A 6 m flight out and back through the procedural cave at 10 frames/s (about 14 s, a keyframe every
/// second or so), small frames and mixtures so the shared host keeps up.
std::string robot_yaml() {
  return "robot: {id: 1, start_transform: [0, 0, 0, 0, 0, 0.23]}\n"
         "input:\n  kind: flight\n  world: procedural:seed=7\n  rate_hz: 10\n"
         "  waypoints: [[0, 0, 0, 0.23], [3.88, 0.91, -0.13], [7.82, 1.59, 0.05], [3.88, 0.91, -0.13, 3.37],"
         " [0, 0, 0]]\n"
         "camera: {width: 160, height: 120, min_range: 0.1, max_range: 10.0, noise: false}\n"
         "gmm: {components: 20, max_iterations: 10}\n"
         "keyframes: {lambda: 0.8}\n"
         "grid: {size_m: [16, 16, 6], resolution: 0.2, max_range: 10.0}\n"
         "dds: {domain_id: " +
         std::to_string(kDomain) + ", transport: udp}\n";
}

std::string mothership_yaml(const std::filesystem::path& out) {
  return "mission: robot-restart-test\noutput_dir: " + out.string() +
         "\nrobots:\n  - {id: 1, start_transform: [0, 0, 0, 0, 0, 0.23]}\n"
         "exports: {period_s: 0.5, ply_points: 1000, max_points_per_keyframe: 200}\n"
         "products: {enabled: false}\n"
         "dds: {domain_id: " +
         std::to_string(kDomain) + ", transport: udp}\n";
}

Json read_json(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) return Json();
  Json j = Json::parse(read_file(file), nullptr, false);
  return j.is_discarded() ? Json() : j;
}

/// Polls @p file (every 100 ms) until its JSON satisfies @p done or @p timeout passes; the last JSON read
/// that satisfied it, or null.
Json wait_json(const std::filesystem::path& file, const std::function<bool(const Json&)>& done,
               std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    const Json j = read_json(file);
    if (j.is_object() && done(j)) return j;
    std::this_thread::sleep_for(100ms);
  }
  return Json();
}

/// The mothership's summary.json counter @p key for robot 1 (0 before it knows the robot).
std::uint64_t robot_count(const Json& summary, const char* key) {
  if (!summary.is_object() || !summary.contains("robots")) return 0;
  for (const auto& r : summary["robots"]) {
    if (r.value("robot_id", 0u) == 1u) return r.value(key, std::uint64_t{0});
  }
  return 0;
}

std::uint64_t published(const Json& stats) {
  return stats.value("keyframes_published", std::uint64_t{0});
}

std::unique_ptr<ChildProcess> start_robot(const std::filesystem::path& dir, int run) {
  return std::make_unique<ChildProcess>(
      std::vector<std::string>{robot_bin().string(), "--config", (dir / "robot.yaml").string(), "--output",
                               (dir / "robot").string()},
      dir / ("robot" + std::to_string(run) + ".log"));
}

void kill_nine(ChildProcess& p) {
  p.send(SIGKILL);
  ASSERT_EQ(p.wait(10s), std::optional<int>(128 + SIGKILL));
}

TEST(RobotRestart, KillNineAndRestartLosesNoPublishedKeyframeAndTheMothershipHoldsEachOnce) {
  const ScratchDir dir;
  write_file(dir / "robot.yaml", robot_yaml());
  write_file(dir / "mothership.yaml", mothership_yaml(dir / "mothership"));
  const std::filesystem::path stats = dir / "robot" / "stats.json",
                              summary = dir / "mothership" / "summary.json";

  // Run 1: no reader anywhere; killed once it reported a few keyframes published.
  Json at_kill1;
  {
    auto robot = start_robot(dir.path(), 1);
    at_kill1 = wait_json(
        stats, [](const Json& s) { return published(s) >= 3; }, 60s);
    ASSERT_FALSE(at_kill1.is_null()) << robot->output();
    kill_nine(*robot);
  }
  ASSERT_EQ(at_kill1["state"], "mapping") << "killed mid-flight";
  std::filesystem::remove(stats);

  // Run 2: the mothership up; the restarted robot re-publishes the outbox, then flies again; killed once the
  // mothership holds keyframes beyond the old ones.
  ChildProcess mothership({mothership_bin().string(), "--config", (dir / "mothership.yaml").string()},
                          dir / "mothership.log");
  Json run2;
  {
    auto robot = start_robot(dir.path(), 2);
    run2 = wait_json(
        stats, [](const Json& s) { return s.contains("keyframes_replayed"); }, 60s);
    ASSERT_FALSE(run2.is_null()) << robot->output();
    const std::uint64_t replayed = run2["keyframes_replayed"].get<std::uint64_t>();
    EXPECT_GE(replayed, published(at_kill1)) << "the outbox lost keyframes run 1 had published";
    const Json s = wait_json(
        summary, [&](const Json& j) { return robot_count(j, "keyframes_fused") >= replayed + 2; }, 90s);
    ASSERT_FALSE(s.is_null()) << robot->output() << mothership.output();
    run2 = read_json(stats);
    ASSERT_EQ(run2["state"], "mapping") << "killed mid-flight";
    kill_nine(*robot);
  }
  std::filesystem::remove(stats);

  // Run 3: every old keyframe is one the mothership holds; it flies to the end.
  auto robot = start_robot(dir.path(), 3);
  const Json done = wait_json(
      stats, [](const Json& s) { return s.value("state", "") != "mapping"; }, 90s);
  ASSERT_FALSE(done.is_null()) << robot->output();
  const std::uint64_t total = done["outbox"]["records"].get<std::uint64_t>();
  const Json held = wait_json(
      summary, [&](const Json& j) { return robot_count(j, "keyframes_fused") >= total; }, 60s);
  ASSERT_FALSE(held.is_null()) << "mothership: " << read_file(summary) << mothership.output();
  robot->send(SIGTERM);
  ASSERT_EQ(robot->wait(30s), std::optional<int>(0)) << robot->output();
  mothership.send(SIGTERM);
  ASSERT_EQ(mothership.wait(60s), std::optional<int>(0)) << mothership.output();
  const Json final_stats = read_json(stats);
  EXPECT_EQ(final_stats["keyframe_write_failures"], 0);
  EXPECT_EQ(final_stats["outbox"]["append_failures"], 0);
  // Run 3 wrote to DDS what the outbox gave back and what it made itself: every keyframe of the three lives.
  EXPECT_EQ(final_stats["keyframes_published"].get<std::uint64_t>(), total);
  EXPECT_GT(final_stats["keyframes_replayed"].get<std::uint64_t>(),
            run2["keyframes_replayed"].get<std::uint64_t>());

  // The robot's record against the mothership's journal: 0 .. n-1, each once, fused once, same stamps.
  const OutboxAgainstJournal held_vs_sent =
      expect_journal_holds_outbox_once(dir / "robot" / "outbox.sgo", 1, dir / "mothership" / "journal.sgj");
  EXPECT_EQ(held_vs_sent.published, total);
  EXPECT_GE(total, run2["outbox"]["records"].get<std::uint64_t>() + 1) << "run 3 published nothing new";
  const std::set<std::uint64_t>& fused = held_vs_sent.fused;
  // Run 1's keyframes reached the mothership only through the outbox; the re-published ones were dropped.
  for (std::uint64_t s = 0; s < published(at_kill1); ++s) EXPECT_TRUE(fused.count(s)) << s;
  const Json last = read_json(summary);
  EXPECT_GT(robot_count(last, "keyframes_duplicate"), 0u) << last.dump();
  std::cout << "robot restart: run 1 killed at " << published(at_kill1)
            << " published (none acknowledged), run 2 at " << run2["outbox"]["records"]
            << " in the outbox; run 3 replayed " << final_stats["keyframes_replayed"] << "; " << total
            << " published in all, " << fused.size() << " fused, " << robot_count(last, "keyframes_duplicate")
            << " duplicates dropped" << std::endl;
}

}  // namespace
}  // namespace speleo::test
