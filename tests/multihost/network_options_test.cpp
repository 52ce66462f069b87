/// @file network_options_test.cpp
/// @brief The multi-host options without a network: the discovery-server option as Fast DDS QoS (a CLIENT of
/// the server's GUID prefix and locator, the prefix checked against the schema Fast DDS documents for
/// `fast-discovery-server -i N`), and bad `dds:` / `hosts:` fields refused naming the file and the field.

#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

#include "speleo/io/read_error.hpp"
#include "speleo/mission/host_configs.hpp"
#include "speleo/mission/mission_options.hpp"
#include "speleo/qos/participant_options.hpp"
#include "speleo/robot_agent/robot_options.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

using eprosima::fastrtps::rtps::DiscoveryProtocol_t;

TEST(DiscoveryServerOption, MakesTheParticipantAClientOfThatServer) {
  qos::ParticipantOptions o;
  o.transport.interface_whitelist = {"10.77.0.11"};
  o.discovery_server = qos::parse_discovery_server("10.77.0.1:14520", 2);
  const auto q = qos::make_participant_qos(o);
  const auto& d = q.wire_protocol().builtin.discovery_config;
  EXPECT_EQ(d.discoveryProtocol, DiscoveryProtocol_t::CLIENT);
  ASSERT_EQ(d.m_DiscoveryServers.size(), 1u);
  const auto& server = d.m_DiscoveryServers.front();
  std::ostringstream prefix;
  prefix << server.guidPrefix;
  EXPECT_EQ(prefix.str(), "44.53.02.5f.45.50.52.4f.53.49.4d.41");  // Fast DDS's schema for server id 2
  ASSERT_EQ(server.metatrafficUnicastLocatorList.size(), 1u);
  const auto& locator = *server.metatrafficUnicastLocatorList.begin();
  EXPECT_EQ(locator.port, 14520u);
  EXPECT_EQ(locator.address[12], 10);
  EXPECT_EQ(locator.address[15], 1);
  EXPECT_TRUE(q.wire_protocol().builtin.initialPeersList.empty()) << "a client needs no initial peers";
}

TEST(DiscoveryServerOption, WithoutItDiscoveryIsSimpleThroughTheInitialPeers) {
  const auto q = qos::make_participant_qos(qos::ParticipantOptions{});
  EXPECT_EQ(q.wire_protocol().builtin.discovery_config.discoveryProtocol, DiscoveryProtocol_t::SIMPLE);
  EXPECT_EQ(q.wire_protocol().builtin.initialPeersList.size(), 1u);
}

TEST(DiscoveryServerOption, BadServersAreRefusedNamingTheField) {
  for (const char* bad :
       {"10.77.0:11811", "host:11811", "10.77.0.1:0", "10.77.0.1:70000", "10.77.0.1:x", ""}) {
    try {
      (void)qos::parse_discovery_server(bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("dds.discovery.server"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(qos::parse_discovery_server("10.77.0.1").port, 11811u);
  qos::ParticipantOptions shm;
  shm.transport.kind = qos::TransportKind::kShm;
  shm.discovery_server = qos::parse_discovery_server("10.77.0.1:11811");
  EXPECT_THROW(shm.validate(), std::invalid_argument);
}

std::string mission_error(const std::string& dds_and_hosts) {
  ScratchDir dir;
  const std::string yaml = "mission: m\n" + dds_and_hosts +
                           "robots:\n  - {id: 1, start_transform: [0, 0, 0, 0, 0, 0],\n"
                           "     input: {kind: flight, world: procedural, waypoints: [[0, 0, 0]]}}\n";
  write_file(dir / "bad.yaml", yaml);
  try {
    (void)mission::load_mission(dir / "bad.yaml");
  } catch (const io::ReadError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
    return e.what();
  }
  return "";
}

TEST(MissionHosts, BadNetworkFieldsAreRefusedNamingTheField) {
  EXPECT_NE(mission_error("dds: {domain_id: 1, discovery: {server: '10.77.0.1:99999'}}\n")
                .find("dds.discovery.server"),
            std::string::npos);
  EXPECT_NE(mission_error("dds: {domain_id: 1, interfaces: [eth0]}\n").find("dds.interfaces[0]"),
            std::string::npos);
  EXPECT_NE(mission_error("dds: {domain_id: 1}\nhosts: {robot7: {address: 10.0.0.1}}\n").find("hosts.robot7"),
            std::string::npos);
  EXPECT_NE(
      mission_error("dds: {domain_id: 1}\nhosts: {robot1: {address: 10.0.0}}\n").find("hosts.robot1.address"),
      std::string::npos);
  EXPECT_NE(mission_error("dds: {domain_id: 1}\nhosts: {robot1: {address: 10.0.0.1, netns: 'a b'}}\n")
                .find("hosts.robot1.netns"),
            std::string::npos);
  EXPECT_NE(
      mission_error("dds: {domain_id: 1}\nhosts: {discovery: {address: 10.0.0.1}}\n").find("hosts.discovery"),
      std::string::npos);
}

TEST(MissionHosts, EachProcessGetsItsHostsInterfaceAndTheServer) {
  ScratchDir dir;
  write_file(dir / "m.yaml",
             "mission: m\ndds: {domain_id: 3, discovery: {server: '10.77.0.1:11811'}}\n"
             "hosts: {robot1: {address: 10.77.0.11}, relay: {address: 10.77.0.30}}\n"
             "robots:\n  - {id: 1, start_transform: [0, 0, 0, 0, 0, 0],\n"
             "     input: {kind: flight, world: procedural, waypoints: [[0, 0, 0]]}}\n");
  const mission::MissionOptions m = mission::load_mission(dir / "m.yaml");
  const std::string robot = mission::robot_config_yaml(m, 0);
  EXPECT_NE(robot.find("10.77.0.11"), std::string::npos) << robot;
  EXPECT_NE(robot.find("10.77.0.1:11811"), std::string::npos) << robot;
  const std::vector<std::string> relay = mission::relay_network_args(m, "relay");
  const std::vector<std::string> want = {
      "--interface", "10.77.0.30", "--discovery-server", "10.77.0.1:11811", "--discovery-server-id", "0"};
  EXPECT_EQ(relay, want);
  EXPECT_FALSE(mission::network_of(m, "mothership").interfaces.has_value()) << "no host: the defaults";
}

// peers_by_role: each role keeps the listed peers on its own host and its partners' hosts (robots: robots and
// the mothership; mothership: robots and relay; relay: mothership and Earth; Earth: relay), and listed
// addresses of no host; the range reaches every process (robot and mothership configs, the relay's args).
TEST(MissionHosts, PeersByRoleGiveEachProcessOnlyThePeersItExchangesWith) {
  ScratchDir dir;
  const std::string robots =
      "robots:\n  - {id: 1, start_transform: [0, 0, 0, 0, 0, 0],\n"
      "     input: {kind: flight, world: procedural, waypoints: [[0, 0, 0]]}}\n"
      "  - {id: 2, start_transform: [0, 0, 0, 0, 0, 0],\n"
      "     input: {kind: flight, world: procedural, waypoints: [[0, 0, 0]]}}\n";
  write_file(dir / "m.yaml",
             "mission: m\ndds: {domain_id: 3, initial_peers: [10.0.0.11, 10.0.0.12, 10.0.0.20, 10.0.0.30, "
             "10.0.0.40, 10.0.0.99], initial_peers_range: 2, peers_by_role: true}\n"
             "hosts: {robot1: {address: 10.0.0.11}, robot2: {address: 10.0.0.12}, mothership: {address: "
             "10.0.0.20}, relay: {address: 10.0.0.30}, earth: {address: 10.0.0.40}}\n" +
                 robots);
  const mission::MissionOptions m = mission::load_mission(dir / "m.yaml");
  using L = std::vector<std::string>;
  const L robot_peers = {"10.0.0.11", "10.0.0.12", "10.0.0.20", "10.0.0.99"};
  EXPECT_EQ(mission::network_of(m, "robot1").initial_peers, robot_peers);
  EXPECT_EQ(mission::network_of(m, "robot2").initial_peers, robot_peers);
  EXPECT_EQ(mission::network_of(m, "mothership").initial_peers,
            (L{"10.0.0.11", "10.0.0.12", "10.0.0.20", "10.0.0.30", "10.0.0.99"}));
  EXPECT_EQ(mission::network_of(m, "relay").initial_peers,
            (L{"10.0.0.20", "10.0.0.30", "10.0.0.40", "10.0.0.99"}));
  EXPECT_EQ(mission::network_of(m, "earth").initial_peers, (L{"10.0.0.30", "10.0.0.40", "10.0.0.99"}));
  write_file(dir / "robot.yaml", mission::robot_config_yaml(m, 0));
  const robot_agent::RobotOptions r = robot_agent::load_robot_options(dir / "robot.yaml");
  EXPECT_EQ(r.dds.transport.initial_peers, robot_peers);
  EXPECT_EQ(r.dds.transport.max_initial_peers_range, 2u);
  const L want = {"--interface", "10.0.0.40", "--peer",    "10.0.0.30",     "--peer",
                  "10.0.0.40",   "--peer",    "10.0.0.99", "--peers-range", "2"};
  EXPECT_EQ(mission::relay_network_args(m, "earth"), want);
  // Without the flag every process keeps the whole list; the flag without initial peers is refused.
  write_file(dir / "plain.yaml",
             "mission: m\ndds: {domain_id: 3, initial_peers: [10.0.0.11, 10.0.0.40]}\n"
             "hosts: {robot1: {address: 10.0.0.11}, earth: {address: 10.0.0.40}}\n" +
                 robots);
  EXPECT_EQ(mission::network_of(mission::load_mission(dir / "plain.yaml"), "robot1").initial_peers,
            (L{"10.0.0.11", "10.0.0.40"}));
  EXPECT_NE(mission_error("dds: {domain_id: 1, peers_by_role: true}\n").find("dds.peers_by_role"),
            std::string::npos);
  EXPECT_NE(mission_error("dds: {domain_id: 1, initial_peers_range: 0}\n").find("dds.initial_peers_range"),
            std::string::npos);
}

// dds.lease_duration_s reaches every process (robot and mothership configs, the relay's and Earth station's
// args) and the discovery server's own XML; without it the processes keep 3 s and the server Fast DDS's 20 s;
// out of range is refused by name.
TEST(MissionLease, EveryProcessAndTheDiscoveryServerGetTheMissionsLease) {
  ScratchDir dir;
  const std::string robots =
      "robots:\n  - {id: 1, start_transform: [0, 0, 0, 0, 0, 0],\n"
      "     input: {kind: flight, world: procedural, waypoints: [[0, 0, 0]]}}\n";
  write_file(
      dir / "m.yaml",
      "mission: m\ndds: {domain_id: 3, lease_duration_s: 90.5, discovery: {server: '10.77.0.1:11811'}}\n"
      "hosts: {robot1: {address: 10.77.0.11}, relay: {address: 10.77.0.30}}\n" +
          robots);
  const mission::MissionOptions m = mission::load_mission(dir / "m.yaml");
  write_file(dir / "robot.yaml", mission::robot_config_yaml(m, 0));
  EXPECT_EQ(robot_agent::load_robot_options(dir / "robot.yaml").dds.lease_duration_s, 90.5);
  const std::string mothership = mission::mothership_config_yaml(m, dir.path());
  EXPECT_NE(mothership.find("lease_duration_s: 90.5"), std::string::npos) << mothership;
  const std::vector<std::string> relay = mission::relay_network_args(m, "relay");
  const auto at = std::find(relay.begin(), relay.end(), "--lease-s");
  ASSERT_NE(at, relay.end());
  EXPECT_EQ(*std::next(at), "90.5");
  const std::string xml = mission::discovery_server_xml(m);
  EXPECT_NE(xml.find("<leaseDuration><sec>90</sec><nanosec>500000000</nanosec></leaseDuration>"),
            std::string::npos)
      << xml;

  write_file(dir / "plain.yaml",
             "mission: m\ndds: {domain_id: 3, discovery: {server: '10.77.0.1:11811'}}\n" + robots);
  const mission::MissionOptions plain = mission::load_mission(dir / "plain.yaml");
  write_file(dir / "robot.yaml", mission::robot_config_yaml(plain, 0));
  EXPECT_EQ(robot_agent::load_robot_options(dir / "robot.yaml").dds.lease_duration_s,
            qos::ParticipantOptions{}.lease_duration_s);
  EXPECT_NE(mission::discovery_server_xml(plain).find("<sec>20</sec><nanosec>0</nanosec>"),
            std::string::npos);
  EXPECT_NE(mission_error("dds: {domain_id: 1, lease_duration_s: 0.2}\n").find("dds.lease_duration_s"),
            std::string::npos);
}

/// The robot config speleo-mission writes for robot 1 of a mission whose dds: section is @p dds, read back.
[[nodiscard]] robot_agent::RobotOptions robot_of(const ScratchDir& dir, const std::string& dds) {
  write_file(dir / "m.yaml", "mission: m\ndds: " + dds +
                                 "\nrobots:\n  - {id: 1, start_transform: [0, 0, 0, 0, 0, 0],\n"
                                 "     input: {kind: flight, world: procedural, waypoints: [[0, 0, 0]]}}\n");
  write_file(dir / "robot.yaml", mission::robot_config_yaml(mission::load_mission(dir / "m.yaml"), 0));
  return robot_agent::load_robot_options(dir / "robot.yaml");
}

TEST(MissionStallOption, EachRobotGetsThePeerStallTimeoutTenByDefaultAndZeroTurnsItOff) {
  ScratchDir dir;
  EXPECT_EQ(robot_of(dir, "{domain_id: 3}").stall_timeout_s, 10.0);
  EXPECT_EQ(robot_of(dir, "{domain_id: 3, peer_stall_timeout_s: 25}").stall_timeout_s, 25.0);
  EXPECT_EQ(robot_of(dir, "{domain_id: 3, peer_stall_timeout_s: 0}").stall_timeout_s, 0.0);
  EXPECT_NE(mission_error("dds: {domain_id: 1, peer_stall_timeout_s: -1}\n").find("dds.peer_stall_timeout_s"),
            std::string::npos);
}

}  // namespace
}  // namespace speleo::test
