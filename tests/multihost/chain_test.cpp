/// @file chain_test.cpp
/// @brief The whole chain on five hosts (label multihost): two robots, mothership, relay and Earth station,
/// each in its own network namespace, the robots on 0.25 Mbit/s tbf-shaped links, every participant a client
/// of the Fast DDS discovery server (tests/multihost/chain-mission.yaml, domain 120, 10.77.120.0/24).
/// Oracles: the robots' own counts (every keyframe published reaches the mothership, once), the
/// mothership's journal (each keyframe the Earth station rebuilt equals the mothership's, through the
/// compact codec), and the relay's byte accounting across the relay and Earth processes.

#include <gtest/gtest.h>

#include <csignal>
#include <map>
#include <set>

#include "multihost_lab.hpp"
#include "speleo/gmm/compact_codec.hpp"
#include "speleo/io/gmm_json.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

using Key = std::pair<std::uint32_t, std::uint64_t>;  // robot, sequence

/// The keyframe the Earth station should rebuild from the mothership's journalled one: the same compact
/// encoding the mothership offers (it encodes its double-precision copy; the journal keeps float32, so a
/// value may land one quantisation step away).
void expect_same_keyframe(const gmm::KeyframeGmm& earth, const gmm::KeyframeGmm& journalled, const Key& k) {
  const gmm::KeyframeGmm want = *gmm::decode_compact(gmm::encode_compact(journalled)).value;
  ASSERT_EQ(earth.mixture.size(), want.mixture.size()) << "robot " << k.first << " keyframe " << k.second;
  EXPECT_LT((earth.sensor_pose.translation() - want.sensor_pose.translation()).norm(), 1e-4);
  for (std::size_t i = 0; i < want.mixture.size(); ++i) {
    const auto& g = earth.mixture.components()[i];
    const auto& w = want.mixture.components()[i];
    EXPECT_NEAR(g.weight, w.weight, 1e-3 * w.weight + 1e-6) << "component " << i;
    EXPECT_LT((g.mean - w.mean).norm(), 2e-3) << "component " << i;
    EXPECT_LT((g.cov - w.cov).norm(), 0.05 * w.cov.norm() + 1e-6) << "component " << i;
  }
}

/// The chain of @p file in namespaces PREFIX-* on @p subnet: runs it until every robot is done and the
/// mothership holds everything, then checks the journal, the relay's accounting and the Earth map.
void run_chain(const std::string& prefix, const std::string& subnet, const std::string& file) {
  ScratchDir dir;
  const NetnsLab lab(prefix, subnet,
                     {"robot1:11:250kbit", "robot2:12:250kbit", "mothership:20", "relay:30", "earth:40"});
  const std::filesystem::path out = dir / "mission";
  auto mission = start_mission(multihost_mission(file), out);
  const std::vector<std::uint32_t> robots = {1, 2};
  MissionProgress progress;
  // Each robot has applied some of its peer's keyframes too (secured, the robots' own handshake comes after
  // the mothership's: their exchange can lag the mothership's by tens of seconds).
  const auto peers_heard = [&] {
    for (std::uint32_t id : robots) {
      const nlohmann::json s = read_json_file(out / "robots" / std::to_string(id) / "stats.json");
      if (!s.is_object() || s.value("peer_keyframes_applied", 0u) == 0u) return false;
    }
    return true;
  };
  const bool complete = poll_until(
      [&] {
        progress = read_progress(out, robots);
        return (progress.complete(robots) && peers_heard()) ||
               mission->wait(std::chrono::milliseconds(0)).has_value();
      },
      std::chrono::seconds(200), kPollPeriod);
  mission->send(SIGTERM);
  const auto code = mission->wait(std::chrono::seconds(60));
  ASSERT_TRUE(complete) << progress.describe() << "\n" << mission->output();
  ASSERT_EQ(code, 0) << mission->output();

  // Every keyframe each robot published is in the mothership's journal exactly once, in order.
  const nlohmann::json summary = read_json_file(out / "mothership" / "summary.json");
  const std::vector<JournalledKeyframe> journal = read_journal(out / "mothership");
  std::map<Key, const gmm::KeyframeGmm*> by_key;
  std::map<std::uint32_t, std::uint64_t> per_robot;
  for (const JournalledKeyframe& j : journal) {
    EXPECT_TRUE(by_key.emplace(Key{j.robot_id, j.sequence}, &j.keyframe).second) << "duplicate in journal";
    ++per_robot[j.robot_id];
  }
  for (std::uint32_t id : robots) {
    const nlohmann::json stats = read_json_file(out / "robots" / std::to_string(id) / "stats.json");
    ASSERT_TRUE(stats.is_object());
    EXPECT_EQ(per_robot[id], stats["keyframes_published"].get<std::uint64_t>()) << "robot " << id;
    EXPECT_EQ(stats["keyframe_write_failures"].get<std::uint64_t>(), 0u) << "robot " << id;
    EXPECT_GT(stats["peer_keyframes_applied"].get<std::uint64_t>(), 0u) << "robot " << id << ": no peer data";
  }

  // Relay accounting across its two processes (relay/README.md): per hop offered = delivered + queued +
  // dropped; everything offered is delivered by the last hop, queued, dropped or between hops; the Earth
  // station received (or has in transit) exactly what the last hop delivered.
  const nlohmann::json relay = read_json_file(out / "relay" / "summary.json");
  const nlohmann::json earth = read_json_file(out / "earth" / "summary.json");
  ASSERT_TRUE(relay.is_object() && earth.is_object());
  const auto& hops = relay["hops"];
  std::uint64_t held = 0, between = 0;
  for (std::size_t h = 0; h < hops.size(); ++h) {
    EXPECT_EQ(hops[h]["bytes_offered"].get<std::uint64_t>(),
              hops[h]["bytes_delivered"].get<std::uint64_t>() + hops[h]["bytes_queued"].get<std::uint64_t>() +
                  hops[h]["bytes_dropped"].get<std::uint64_t>());
    held += hops[h]["bytes_dropped"].get<std::uint64_t>() + hops[h]["bytes_queued"].get<std::uint64_t>();
    if (h + 1 < hops.size()) between += hops[h]["bytes_in_transit"].get<std::uint64_t>();
  }
  const std::uint64_t last = hops.back()["bytes_delivered"].get<std::uint64_t>();
  EXPECT_EQ(relay["bytes_offered"].get<std::uint64_t>(), last + held + between);
  EXPECT_EQ(earth["bytes_received"].get<std::uint64_t>() + earth["bytes_in_transit"].get<std::uint64_t>(),
            last);
  EXPECT_GT(relay["bytes_offered"].get<std::uint64_t>(), 0u)
      << "the relay got no product from the mothership";

  // The Earth map: each keyframe it rebuilt is the mothership's (same robot, sequence, components).
  const nlohmann::json map = read_json_file(out / "earth" / "map.json");
  ASSERT_TRUE(map.is_object());
  EXPECT_EQ(earth["decode_errors"].size(), 0u) << earth.dump();
  EXPECT_GT(map["keyframes"].size(), 0u) << "nothing reached Earth: " << earth.dump();
  std::set<Key> seen;
  for (const auto& kf : map["keyframes"]) {
    if (kf["class"] != "keyframe") continue;
    const Key k{kf["robot_id"].get<std::uint32_t>(), kf["robot_sequence"].get<std::uint64_t>()};
    EXPECT_TRUE(seen.insert(k).second) << "robot " << k.first << " keyframe " << k.second << " twice";
    const auto it = by_key.find(k);
    ASSERT_NE(it, by_key.end()) << "Earth has robot " << k.first << " keyframe " << k.second
                                << " the mothership never journalled";
    expect_same_keyframe(io::parse_map_json(kf["map"].dump(), "earth/map.json"), *it->second, k);
  }
  std::cout << "multihost chain: " << progress.describe() << " journal " << journal.size() << ", Earth "
            << seen.size() << " keyframes, relay offered " << relay["bytes_offered"] << " B, Earth received "
            << earth["bytes_received"] << " B" << std::endl;
  (void)summary;
}

TEST(MultiHost, TwoRobotsMothershipRelayAndEarthOnShapedLinksThroughTheDiscoveryServer) {
  if (const auto why = netns_unavailable()) GTEST_SKIP() << *why;
  run_chain("spl120", "10.77.120", "chain-mission.yaml");
}

// The same chain with DDS Security on (every process its own identity from the PKI the runner makes, robot
// topics bound to the robots' partitions), through initial peers since Fast DDS 2.9.1 cannot secure a
// discovery server; dds.initial_peers_range and dds.peers_by_role keep discovery and the ~5 kB handshakes
// with the relay chain off the robots' 250 kbit/s links (without them nothing matched in 200 s).
TEST(MultiHost, TheSameChainSecuredThroughInitialPeers) {
  if (const auto why = netns_unavailable()) GTEST_SKIP() << *why;
  run_chain("spl125", "10.77.125", "chain-secured-mission.yaml");
}

}  // namespace
}  // namespace speleo::test
