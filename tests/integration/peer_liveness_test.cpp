/// @file peer_liveness_test.cpp
/// @brief Two real speleo-robot processes: a healthy run reports no odometry deadline misses; a peer
/// stalled (SIGSTOP) for 0.6 s is reported as deadline misses but not as lost; a peer killed with SIGKILL is
/// reported lost (stats.json: peers_lost, peers.<id>.alive / lost / lost_at_unix_ms; a log line) within
/// the 2 s liveliness lease of its odometry writer. Every wait polls stats.json with a bounded timeout.

#include <signal.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "probe_runner.hpp"

namespace speleo::test {
namespace {

using std::chrono::milliseconds;

[[nodiscard]] std::filesystem::path robot_bin() {
  return binary_dir() / "robot_agent" / "speleo-robot";
}

/// A small robot: a 1 m flight (about 10 frames of 160 x 120) in the procedural cave, then it keeps
/// serving (odometry at 10 Hz, status at 1 Hz) until stopped.
[[nodiscard]] std::string robot_yaml(std::uint32_t id, std::uint32_t peer, const DdsCase& c) {
  const double x = id == 1 ? 0.0 : 4.0;
  const double px = peer == 1 ? 0.0 : 4.0;
  std::string y;
  y += "robot: {id: " + std::to_string(id) + ", start_transform: [" + std::to_string(x) +
       ", 0, 0, 0, 0, 0.23]}\n";
  y += "peers:\n  - {id: " + std::to_string(peer) + ", start_transform: [" + std::to_string(px) +
       ", 0, 0, 0, 0, 0.23]}\n";
  y += "input:\n  kind: flight\n  world: procedural:seed=7\n  rate_hz: 10\n";
  y += "  waypoints: [[" + std::to_string(x) + ", 0, 0, 0.23], [" + std::to_string(x + 1.0) + ", 0.23, 0]]\n";
  y += "camera: {width: 160, height: 120, min_range: 0.1, max_range: 10.0, noise: false}\n";
  y += "gmm: {components: 20, max_iterations: 10}\n";
  y += "grid: {size_m: [10, 10, 6], resolution: 0.2, max_range: 10.0}\n";
  y += "dds: {domain_id: " + std::to_string(c.domain_id) + ", transport: " + c.transport + "}\n";
  return y;
}

[[nodiscard]] std::optional<nlohmann::json> read_stats(const std::filesystem::path& dir) {
  const std::filesystem::path f = dir / "stats.json";
  if (!std::filesystem::exists(f)) return std::nullopt;
  nlohmann::json j = nlohmann::json::parse(read_file(f), nullptr, false);
  if (!j.is_object()) return std::nullopt;
  return j;
}

/// Polls @p dir's stats.json (every 20 ms) until @p done holds or @p timeout passes; the last stats read.
template <typename Done>
[[nodiscard]] std::optional<nlohmann::json> wait_stats(const std::filesystem::path& dir, Done done,
                                                       milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::optional<nlohmann::json> last;
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto s = read_stats(dir)) {
      last = s;
      if (done(*s)) return last;
    }
    std::this_thread::sleep_for(milliseconds(20));
  }
  return std::nullopt;
}

[[nodiscard]] const nlohmann::json& peer_of(const nlohmann::json& stats, std::uint32_t id) {
  return stats["peers"][std::to_string(id)];
}

class PeerLiveness : public ::testing::TestWithParam<DdsCase> {};

TEST_P(PeerLiveness, StallIsCountedAsDeadlineMissesAndAKilledPeerIsReportedLostWithinTheLease) {
  const DdsCase c = GetParam();
  const ScratchDir dir;
  for (std::uint32_t id : {1u, 2u})
    write_file(dir / ("robot" + std::to_string(id) + ".yaml"), robot_yaml(id, 3 - id, c));
  const std::filesystem::path out1 = dir / "out1", out2 = dir / "out2";
  ChildProcess r1(
      {robot_bin().string(), "--config", (dir / "robot1.yaml").string(), "--output", out1.string()},
      dir / "robot1.log");
  ChildProcess r2(
      {robot_bin().string(), "--config", (dir / "robot2.yaml").string(), "--output", out2.string()},
      dir / "robot2.log");

  // Both see each other alive, and both have flown their input (so the frame loop is idle).
  const auto both_up = [](std::uint32_t peer) {
    return [peer](const nlohmann::json& s) {
      return s["state"] != "mapping" && peer_of(s, peer)["alive"].get<bool>() &&
             peer_of(s, peer)["odometry_received"].get<int>() >= 10;
    };
  };
  ASSERT_TRUE(wait_stats(out1, both_up(2), milliseconds(60000))) << r1.output();
  ASSERT_TRUE(wait_stats(out2, both_up(1), milliseconds(60000))) << r2.output();

  // Healthy: another 20 poses (2 s) arrive from the peer without a deadline miss on either side.
  const auto s0 = read_stats(out1);
  const auto s20 = read_stats(out2);
  ASSERT_TRUE(s0 && s20);
  const int received0 = peer_of(*s0, 2)["odometry_received"].get<int>();
  const auto healthy = wait_stats(
      out1,
      [&](const nlohmann::json& s) {
        return peer_of(s, 2)["odometry_received"].get<int>() >= received0 + 20;
      },
      milliseconds(10000));
  ASSERT_TRUE(healthy) << r1.output();
  const auto healthy2 = read_stats(out2);
  ASSERT_TRUE(healthy2);
  std::cout << c.transport << ": healthy run, deadline misses robot 1 " << (*healthy)["deadline_misses"]
            << ", robot 2 " << (*healthy2)["deadline_misses"] << std::endl;
  // No deadline missed during the healthy window (misses while the processes were still starting, on a
  // shared host, are not part of it).
  EXPECT_EQ((*healthy)["deadline_misses"].get<int>(), (*s0)["deadline_misses"].get<int>())
      << (*healthy).dump(1);
  EXPECT_EQ((*healthy2)["deadline_misses"].get<int>(), (*s20)["deadline_misses"].get<int>());
  EXPECT_EQ((*healthy)["peers_lost"].get<int>(), 0);

  // Stalled for 0.6 s (four 150 ms deadlines), well inside the 2 s lease: misses, not a loss.
  r2.send(SIGSTOP);
  std::this_thread::sleep_for(milliseconds(600));  // the stall under test
  r2.send(SIGCONT);
  const auto stalled = wait_stats(
      out1,
      [](const nlohmann::json& s) {
        return peer_of(s, 2)["deadline_misses"].get<int>() >= 2 && peer_of(s, 2)["alive"].get<bool>();
      },
      milliseconds(5000));
  ASSERT_TRUE(stalled) << read_file(out1 / "stats.json");
  std::cout << c.transport << ": 0.6 s stall -> robot 1 counted " << peer_of(*stalled, 2)["deadline_misses"]
            << " deadline misses of robot 2" << std::endl;
  EXPECT_EQ((*stalled)["peers_lost"].get<int>(), 0);
  EXPECT_LE(peer_of(*stalled, 2)["deadline_misses"].get<int>(), 6);

  // Killed: noticed within the 2 s lease (plus a scheduling allowance on this shared host).
  const std::int64_t killed_at = unix_ms();
  r2.send(SIGKILL);
  ASSERT_EQ(r2.wait(milliseconds(5000)), 128 + SIGKILL);
  const auto lost = wait_stats(
      out1, [](const nlohmann::json& s) { return s["peers_lost"].get<int>() >= 1; }, milliseconds(10000));
  ASSERT_TRUE(lost) << r1.output();
  const nlohmann::json& p2 = peer_of(*lost, 2);
  const std::int64_t noticed_ms = p2["lost_at_unix_ms"].get<std::int64_t>() - killed_at;
  std::cout << c.transport << ": robot 2 killed, robot 1 noticed after " << noticed_ms << " ms" << std::endl;
  EXPECT_FALSE(p2["alive"].get<bool>());
  EXPECT_TRUE(p2["lost"].get<bool>());
  EXPECT_EQ(p2["times_lost"].get<int>(), 1);
  EXPECT_GE(noticed_ms, 0);
  EXPECT_LE(noticed_ms, 2000 + 500);
  EXPECT_NE(r1.output().find("peer 2 lost"), std::string::npos) << r1.output();

  // The survivor still stops cleanly and keeps the loss in its final stats.
  r1.send(SIGTERM);
  ASSERT_EQ(r1.wait(milliseconds(20000)), 0) << r1.output();
  const auto final_stats = read_stats(out1);
  ASSERT_TRUE(final_stats);
  EXPECT_EQ((*final_stats)["peers_lost"].get<int>(), 1);
  EXPECT_FALSE(peer_of(*final_stats, 2)["alive"].get<bool>());
}

INSTANTIATE_TEST_SUITE_P(Transports, PeerLiveness, ::testing::Values(DdsCase{"udp", 53}, DdsCase{"shm", 54}),
                         [](const auto& info) { return info.param.transport; });

}  // namespace
}  // namespace speleo::test
