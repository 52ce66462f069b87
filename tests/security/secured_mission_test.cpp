/// @file secured_mission_test.cpp
/// @brief DDS Security as a mission option: `speleo-mission run` with `dds.security` on, every process
/// (two robots, the mothership, speleo-relay run and its Earth station) with its own identity, over UDP
/// loopback in domains 170-179:
///
/// - a secured two-robot mission with a relay, its PKI made beforehand by make-mission-pki.sh (domain 170),
///   beside an unsecured reader of both robots' partitions, an unsecured writer of robot 1's keyframes and
///   robot 2's genuine identity writing robot 1's id in its own partition: the mothership fuses exactly the
///   keyframes both robots published (received = fused = published, no duplicates), the unsecured reader
///   matches only the unsecured writer and gets only its 5 samples, the unsecured keyframes never reach the
///   mission, and robot 2's 5 forgeries reach the mothership's and both robots' readers and are refused
///   there;
/// - a secured mission whose file names no PKI folder: speleo-mission makes DIR/pki itself (domain 171);
/// - a secured occupancy-grid baseline mission: every change set through the bound partitions (domain 174);
/// - bad security settings refused naming the file and the field (security with a discovery server
///   included: Fast DDS 2.9.1 cannot secure one), with a non-zero exit (no DDS; domain 172
///   written in the files only).

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "test_env.hpp"

namespace {

using nlohmann::json;
using speleo::test::ChildProcess;
using speleo::test::ScratchDir;
using namespace std::chrono_literals;

std::filesystem::path bin(const std::string& relative) {
  return speleo::test::binary_dir() / relative;
}
std::filesystem::path mission_bin() {
  return bin("deploy/mission/speleo-mission");
}
std::filesystem::path probe_bin() {
  return bin("tests/security/speleo-security-probe");
}
std::string pki_script() {
  return (speleo::test::source_dir() / "deploy/security/make-mission-pki.sh").string();
}

/// A short two-robot mission (two 3-waypoint flights, about 7 s of frames each), every service secured.
std::string mission_yaml(int domain, const std::string& security, bool relay) {
  std::string y =
      "mission: secured-two-robot\nduration_s: 60\nstop_when_settled: true\nstop_timeout_s: 10\n"
      "world: procedural:seed=7\n"
      "dds: {domain_id: " +
      std::to_string(domain) + ", transport: udp, security: " + security + "}\n";
  y += R"(gmm: {components: 40, max_iterations: 15}
keyframes: {lambda: 0.6}
grid: {size_m: [24, 24, 10], resolution: 0.4, max_range: 10.0, record_own_only: false}
camera: {width: 160, height: 120, min_range: 0.1, max_range: 10.0, noise: true}
mothership: {export_period_s: 1, summary_period_s: 2}
robots:
  - id: 1
    start_transform: [0.0, 0.0, 0.0, 0.0, 0.0, 0.23]
    input: {kind: flight, rate_hz: 10, waypoints: [[0.0, 0.0, 0.0, 0.23], [3.88, 0.91, -0.13], [7.82, 1.59, 0.05]]}
  - id: 2
    start_transform: [15.69, 2.79, -0.44, 0.0, 0.0, -2.9]
    input: {kind: flight, rate_hz: 10, waypoints: [[15.69, 2.79, -0.44, -2.9], [11.80, 1.99, 0.02], [7.82, 1.59, 0.05]]}
)";
  if (relay)
    y += R"(relay:
  time_scale: 10
  csv_period_s: 10
  hops:
    - {name: cave_surface, rate_bps: 250000, framing: rtps_udp_ipv4}
    - {name: orbiter_earth, rate_bps: 256000, delay_s: 10, framing: ccsds_tm_rs}
)";
  return y;
}

std::string tail_of(const std::filesystem::path& p, std::size_t max_chars = 3000) {
  if (!std::filesystem::exists(p)) return "(" + p.string() + " absent)\n";
  const std::string text = speleo::test::read_file(p);
  return text.size() <= max_chars ? text : "..." + text.substr(text.size() - max_chars);
}

json read_json(const std::filesystem::path& p) {
  if (!std::filesystem::exists(p)) return json();
  return json::parse(speleo::test::read_file(p), nullptr, false);
}

/// On a failure, what each process said (the scratch folder goes away).
struct LogsOnFailure {
  std::filesystem::path out;
  ~LogsOnFailure() {
    if (!::testing::Test::HasFailure()) return;
    for (const char* log : {"mission.json", "pki.log", "mothership/mothership.log", "relay.log", "earth.log",
                            "robots/1/robot.log", "robots/2/robot.log"})
      std::cout << "---- " << log << "\n" << tail_of(out / log) << "\n";
  }
};

/// The last line of @p child's output that is a JSON object (Fast DDS logs to stderr, interleaved).
json last_json(const ChildProcess& child) {
  const std::string out = child.output();
  std::size_t end = out.size();
  while (end > 0) {
    const std::size_t begin = out.rfind('\n', end - 1);
    const std::size_t from = begin == std::string::npos ? 0 : begin + 1;
    if (out.compare(from, 1, "{") == 0) return json::parse(out.substr(from, end - from), nullptr, false);
    if (begin == std::string::npos) break;
    end = begin;
  }
  return json();
}

/// The mothership summary's entry for robot @p id (null when absent).
json robot_entry(const json& summary, std::uint32_t id) {
  if (!summary.is_object() || !summary.contains("robots")) return json();
  for (const json& r : summary.at("robots")) {
    if (r.value("robot_id", 0u) == id) return r;
  }
  return json();
}

/// Runs speleo-mission on @p file into @p out; checks every robot and service ended well.
json run_mission(const std::filesystem::path& file, const std::filesystem::path& out) {
  const auto r = speleo::test::run_command(
      {mission_bin().string(), "run", file.string(), "--output", out.string()}, 110);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const json mission = read_json(out / "mission.json");
  EXPECT_TRUE(mission.is_object()) << "no mission.json: " << r.output;
  if (!mission.is_object()) return mission;
  EXPECT_TRUE(mission.value("security", false));
  EXPECT_EQ(mission.value("stop_reason", ""), "settled");
  for (const json& robot : mission.at("robots")) EXPECT_EQ(robot.value("problem", "?"), "") << robot.dump();
  if (mission.contains("services")) {
    for (const json& s : mission.at("services")) EXPECT_EQ(s.value("exit_code", -1), 0) << s.dump();
  }
  return mission;
}

/// Every keyframe each robot published was fused by the mothership, and nothing else under their ids; each
/// robot's keyframe reader refused @p forged samples (a forger's, bound to the wrong partition).
void expect_every_keyframe_fused(const std::filesystem::path& out, int forged = 0) {
  const json summary = read_json(out / "mothership" / "summary.json");
  ASSERT_TRUE(summary.is_object()) << tail_of(out / "mothership" / "summary.json");
  EXPECT_TRUE(summary.value("/dds/robot_partitions_bound"_json_pointer, false)) << summary.dump(2);
  for (std::uint32_t id : {1u, 2u}) {
    SCOPED_TRACE("robot " + std::to_string(id));
    const json stats = read_json(out / "robots" / std::to_string(id) / "stats.json");
    const std::uint64_t published = stats.value("keyframes_published", std::uint64_t{0});
    EXPECT_GE(published, 3u) << stats.dump();
    const json r = robot_entry(summary, id);
    EXPECT_EQ(r.value("keyframes_fused", std::uint64_t{0}), published) << summary.dump(2);
    EXPECT_EQ(r.value("keyframes_received", std::uint64_t{0}), published) << r.dump();
    EXPECT_EQ(r.value("keyframes_duplicate", std::uint64_t{1}), 0u) << r.dump();
    // The peers exchanged every keyframe through their bound readers too.
    const json peer = read_json(out / "robots" / std::to_string(3 - id) / "stats.json");
    EXPECT_EQ(stats.value("peer_keyframes_applied", -1), peer.value("keyframes_published", -2))
        << stats.dump();
    EXPECT_EQ(stats.value("peer_keyframes_refused_unbound", -1), forged) << stats.dump();
  }
}

class SecuredMission : public ::testing::Test {
 protected:
  std::filesystem::path write_mission(int domain, const std::string& security, bool relay) {
    const std::filesystem::path file = dir_.path() / "mission.yaml";
    speleo::test::write_file(file, mission_yaml(domain, security, relay));
    return file;
  }
  ScratchDir dir_;
};

TEST_F(SecuredMission, MothershipFusesEveryRobotsKeyframesAndNothingFromOutsiders) {
  const std::filesystem::path pki = dir_.path() / "pki";
  const auto made = speleo::test::run_command(
      {pki_script(), pki.string(), "robot_1", "robot_2", "mothership", "relay", "earth"});
  ASSERT_EQ(made.exit_code, 0) << made.output;
  const std::filesystem::path file = write_mission(170, "{enabled: true, folder: pki}", true);
  const std::filesystem::path out = dir_.path() / "out";
  LogsOnFailure logs{out};
  const std::string probe = probe_bin().string();
  // Up for the whole mission, plain DDS: a reader bound to both robots' partitions, and a writer of robot
  // 1's id in robot 1's partition (sequence numbers 0-4, which robot 1 also publishes).
  ChildProcess eavesdropper({probe, "receive", "--domain", "170", "--robots", "1,2", "--timeout-s", "25"},
                            dir_.path() / "eavesdropper.log");
  ChildProcess injector({probe, "publish", "--domain", "170", "--robot-id", "1", "--partition", "robot_1",
                         "--count", "5", "--hold-s", "25"},
                        dir_.path() / "injector.log");
  // Robot 2's genuine identity writing robot 1's id, in its own partition (the only one it may write in).
  ChildProcess thief(
      {probe, "publish", "--domain", "170", "--security-folder", pki.string(), "--identity", "robot_2",
       "--robot-id", "1", "--partition", "robot_2", "--count", "5", "--hold-s", "25"},
      dir_.path() / "thief.log");

  const json mission = run_mission(file, out);
  ASSERT_TRUE(mission.is_object());
  expect_every_keyframe_fused(out, 5);  // the robots' readers refused the forger's 5 too
  const json summary = read_json(out / "mothership" / "summary.json");
  // The thief's 5 samples reached the mothership's reader and were refused there, none fused.
  EXPECT_EQ(summary.value("/dds/keyframe_samples_refused_unbound"_json_pointer, -1), 5) << summary.dump(2);
  // The relay chain and the Earth station ran secured too: the map products crossed both hops.
  const json earth = read_json(out / "earth" / "summary.json");
  EXPECT_TRUE(earth.is_object()) << tail_of(out / "earth.log");

  // The plain reader matched only the plain writer and got its 5 samples: none of the mission's.
  for (ChildProcess* p : {&eavesdropper, &injector, &thief})
    ASSERT_TRUE(p->wait(60s).has_value()) << p->output();
  const json e = last_json(eavesdropper);
  EXPECT_EQ(e.value("/accepted/1"_json_pointer, -1), 5) << e.dump();
  EXPECT_EQ(e.value("/accepted/2"_json_pointer, -1), 0) << e.dump();
  EXPECT_EQ(e.value("/matched_writers/1"_json_pointer, -1), 1) << e.dump();
  EXPECT_EQ(e.value("/matched_writers/2"_json_pointer, -1), 0) << e.dump();
  // The plain writer matched no secured reader (only the plain one); the thief wrote all 5 of its samples.
  EXPECT_EQ(last_json(injector).value("matched_readers", -1), 1) << injector.output();
  EXPECT_EQ(last_json(thief).value("written", -1), 5) << thief.output();
}

TEST_F(SecuredMission, WithoutAFolderTheRunnerMakesTheMissionPki) {
  const std::filesystem::path file = write_mission(171, "{enabled: true}", false);
  const std::filesystem::path out = dir_.path() / "out";
  LogsOnFailure logs{out};
  const json mission = run_mission(file, out);
  ASSERT_TRUE(mission.is_object());
  for (const char* id : {"robot_1", "robot_2", "mothership"})
    EXPECT_TRUE(std::filesystem::exists(out / "pki" / id / "permissions.p7s")) << id;
  EXPECT_FALSE(std::filesystem::exists(out / "pki" / "relay")) << "no relay in this mission";
  const std::string robot2 = speleo::test::read_file(out / "robots" / "2" / "robot.yaml");
  EXPECT_NE(robot2.find("identity: robot_2"), std::string::npos) << robot2;
  expect_every_keyframe_fused(out);
}

TEST_F(SecuredMission, OccupancyGridBaselineChangeSetsTravelThroughTheBoundPartitions) {
  // method og: the robots' change-set writers in robot_<id>, the peers' and the mothership's readers on
  // robot_* taking only samples whose writer speaks for their robot_id.
  std::string yaml = mission_yaml(174, "{enabled: true}", false);
  yaml += "method: og\nbaseline: {resolution: 0.4}\n";
  const std::filesystem::path file = dir_.path() / "mission.yaml";
  speleo::test::write_file(file, yaml);
  const std::filesystem::path out = dir_.path() / "out";
  LogsOnFailure logs{out};
  ASSERT_TRUE(run_mission(file, out).is_object());
  const json summary = read_json(out / "mothership" / "summary.json");
  EXPECT_TRUE(summary.value("/dds/robot_partitions_bound"_json_pointer, false));
  EXPECT_EQ(summary.value("/dds/samples_refused_unbound"_json_pointer, -1), 0);
  const json robots = summary.value("/baseline/robots"_json_pointer, json::array());
  ASSERT_EQ(robots.size(), 2u) << summary.dump(2);
  for (const json& r : robots) {
    const std::uint32_t id = r.value("robot_id", 0u);
    SCOPED_TRACE("robot " + std::to_string(id));
    const json stats = read_json(out / "robots" / std::to_string(id) / "stats.json");
    const int published = stats.value("/baseline/change_sets_published"_json_pointer, 0);
    EXPECT_GT(published, 3) << stats.dump();
    EXPECT_EQ(r.value("change_sets_received", -1), published) << r.dump();
    const json peer = read_json(out / "robots" / std::to_string(3 - id) / "stats.json");
    EXPECT_EQ(peer.value("peer_change_sets_applied", -1), published) << peer.dump();
    EXPECT_EQ(stats.value("dds_samples_refused_unbound", -1), 0) << stats.dump();
  }
}

/// @p argv must exit non-zero and say @p needles (the file, the field, the missing file).
void expect_refused(const std::vector<std::string>& argv, const std::vector<std::string>& needles) {
  const auto r = speleo::test::run_command(argv, 30);
  EXPECT_NE(r.exit_code, 0) << r.output;
  for (const std::string& n : needles)
    EXPECT_NE(r.output.find(n), std::string::npos) << n << "\n" << r.output;
}

TEST_F(SecuredMission, MissingIdentityOrFolderIsRefusedNamingTheFileAndTheField) {
  // A PKI without the relay's and the Earth station's identities.
  const std::filesystem::path partial = dir_.path() / "partial";
  ASSERT_EQ(speleo::test::run_command({pki_script(), partial.string(), "robot_1", "robot_2", "mothership"})
                .exit_code,
            0);
  const std::filesystem::path file = write_mission(172, "{enabled: true, folder: partial}", true);
  expect_refused({mission_bin().string(), "check", file.string()},
                 {file.string(), "dds.security.folder", "identity relay", "relay/cert.pem is missing"});
  expect_refused({mission_bin().string(), "run", file.string(), "--output", (dir_.path() / "out").string()},
                 {file.string(), "dds.security.folder"});
  EXPECT_FALSE(std::filesystem::exists(dir_.path() / "out" / "robots")) << "processes were started";
  const std::filesystem::path nowhere = write_mission(172, "{enabled: true, folder: nowhere}", false);
  expect_refused({mission_bin().string(), "check", nowhere.string()},
                 {nowhere.string(), "dds.security.folder", "identity_ca file"});
  // speleo-mission configs (multi-host): each host's file carries its identity; without a folder, refused.
  const std::filesystem::path two = write_mission(172, "{enabled: true, folder: partial}", false);
  const auto configs = speleo::test::run_command(
      {mission_bin().string(), "configs", two.string(), "--output", (dir_.path() / "hosts").string()}, 30);
  ASSERT_EQ(configs.exit_code, 0) << configs.output;
  const std::string robot2 = speleo::test::read_file(dir_.path() / "hosts" / "robot2" / "robot2.yaml");
  EXPECT_NE(robot2.find("identity: robot_2"), std::string::npos) << robot2;
  EXPECT_NE(robot2.find("folder: /etc/speleo/pki"), std::string::npos) << robot2;
  const std::string ms_yaml =
      speleo::test::read_file(dir_.path() / "hosts" / "mothership" / "mothership.yaml");
  EXPECT_NE(ms_yaml.find("identity: mothership"), std::string::npos) << ms_yaml;
  // Each host carries its own part of the PKI, byte for byte: the CA certificates, the governance and its
  // identity's files, the private key readable by its owner only; no CA key, no other host's identity.
  const std::map<std::string, std::string> roles = {
      {"robot1", "robot_1"}, {"robot2", "robot_2"}, {"mothership", "mothership"}};
  for (const auto& [role, identity] : roles) {
    SCOPED_TRACE(role);
    const std::filesystem::path part = dir_.path() / "hosts" / role / "pki";
    std::vector<std::string> files;
    for (const auto& e : std::filesystem::recursive_directory_iterator(part))
      if (e.is_regular_file()) files.push_back(std::filesystem::relative(e.path(), part).string());
    std::sort(files.begin(), files.end());
    const std::vector<std::string> expected = {"ca/identity_ca.pem",  "ca/permissions_ca.pem",
                                               "governance.p7s",      identity + "/cert.pem",
                                               identity + "/key.pem", identity + "/permissions.p7s"};
    std::vector<std::string> sorted = expected;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(files, sorted);
    for (const std::string& f : expected)
      EXPECT_EQ(speleo::test::read_file(part / f), speleo::test::read_file(partial / f)) << f;
    const auto perms = std::filesystem::status(part / identity / "key.pem").permissions();
    EXPECT_EQ(perms & (std::filesystem::perms::group_all | std::filesystem::perms::others_all),
              std::filesystem::perms::none);
  }
  const std::filesystem::path unnamed = write_mission(172, "{enabled: true}", false);
  expect_refused(
      {mission_bin().string(), "configs", unnamed.string(), "--output", (dir_.path() / "h2").string()},
      {unnamed.string(), "dds.security.folder"});
  // Security with a discovery server: Fast DDS 2.9.1 cannot secure one (every service refuses it).
  std::string with_server =
      mission_yaml(172, "{enabled: true}, discovery: {server: \"127.0.0.1:50910\", server_id: 0}", false);
  with_server += "hosts: {discovery: {address: 127.0.0.1}}\n";
  const std::filesystem::path server = dir_.path() / "server.yaml";
  speleo::test::write_file(server, with_server);
  expect_refused({mission_bin().string(), "check", server.string()},
                 {server.string(), "dds.security.enabled", "not with a discovery server"});
  const std::filesystem::path typo = write_mission(172, "{enabled: true, identity: robot_1}", false);
  expect_refused({mission_bin().string(), "check", typo.string()},
                 {typo.string(), "dds.security.identity: unknown field"});

  // The services' own configs: the relay reads the mission file's dds.security (identity relay / earth).
  const std::filesystem::path relay = write_mission(172, "{enabled: true, folder: partial}", true);
  for (const char* cmd : {"run", "earth"}) {
    expect_refused({bin("relay/speleo-relay").string(), cmd, relay.string(), "--output",
                    (dir_.path() / "relay-out").string(), "--domain", "172"},
                   {relay.string(), "dds.security.folder",
                    std::string(cmd) == "run" ? "relay/cert.pem" : "earth/cert.pem"});
  }
  // A robot config naming an identity the PKI lacks; a mothership config without a folder.
  const std::filesystem::path robot = dir_.path() / "robot.yaml";
  speleo::test::write_file(
      robot,
      "robot: {id: 7, start_transform: [0, 0, 0, 0, 0, 0]}\n"
      "input: {kind: flight, world: procedural:seed=7, waypoints: [[0, 0, 0], [1, 0, 0]]}\n"
      "dds: {domain_id: 172, security: {enabled: true, folder: partial}}\n");
  expect_refused({bin("robot_agent/speleo-robot").string(), "--check", "--config", robot.string(), "--output",
                  (dir_.path() / "robot-out").string()},
                 {robot.string(), "dds.security.folder", "robot_7/cert.pem is missing"});
  speleo::test::write_file(
      robot,
      "robot: {id: 1, start_transform: [0, 0, 0, 0, 0, 0]}\n"
      "input: {kind: flight, world: procedural:seed=7, waypoints: [[0, 0, 0], [1, 0, 0]]}\n"
      "dds: {domain_id: 172, discovery: {server: \"127.0.0.1:50910\"},\n"
      "      security: {enabled: true, folder: partial}}\n");
  expect_refused({bin("robot_agent/speleo-robot").string(), "--check", "--config", robot.string(), "--output",
                  (dir_.path() / "robot-out").string()},
                 {robot.string(), "dds.security: not with a discovery server"});
  const std::filesystem::path ms = dir_.path() / "mothership.yaml";
  speleo::test::write_file(
      ms, "mission: m\noutput_dir: ms-out\ndds: {domain_id: 172, security: {enabled: true}}\n");
  expect_refused({bin("mothership/speleo-mothership").string(), "--check", "--config", ms.string()},
                 {ms.string(), "dds.security.folder: missing"});
  speleo::test::write_file(ms,
                           "mission: m\noutput_dir: ms-out\ndds: {domain_id: 172, discovery: {server: "
                           "\"127.0.0.1:50910\"}, security: {enabled: true, folder: partial}}\n");
  expect_refused({bin("mothership/speleo-mothership").string(), "--check", "--config", ms.string()},
                 {ms.string(), "dds.security: not with a discovery server"});
}

}  // namespace
