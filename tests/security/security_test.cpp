/// @file security_test.cpp
/// @brief DDS Security end to end: speleo-security-probe processes with identities from a mission PKI made
/// by deploy/security/make-mission-pki.sh (and one from a foreign CA), over UDP loopback. Each test has its
/// own domain (130-136). The secured writers and readers that must work run beside the ones that must fail,
/// so a "nothing arrived" is measured while the data was flowing.

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "speleo/qos/participant_options.hpp"
#include "speleo/qos/security_yaml.hpp"
#include "test_env.hpp"

namespace {

using speleo::test::ChildProcess;
using speleo::test::ScratchDir;
using namespace std::chrono_literals;

struct Identity {
  std::string folder;  ///< empty: an unsecured participant
  std::string name;
};

class SecurityTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = std::make_unique<ScratchDir>();
    const auto script = (speleo::test::source_dir() / "deploy/security/make-mission-pki.sh").string();
    const auto mission = speleo::test::run_command(
        {script, (scratch_->path() / "mission").string(), "robot_1", "robot_2", "mothership"});
    ASSERT_EQ(mission.exit_code, 0) << mission.output;
    const auto foreign =
        speleo::test::run_command({script, (scratch_->path() / "foreign").string(), "robot_1", "mothership"});
    ASSERT_EQ(foreign.exit_code, 0) << foreign.output;
  }
  static void TearDownTestSuite() { scratch_.reset(); }

  static Identity mission(const std::string& name) { return {(scratch_->path() / "mission").string(), name}; }
  static Identity foreign(const std::string& name) { return {(scratch_->path() / "foreign").string(), name}; }

  std::vector<std::string> probe(const std::string& cmd, int domain, const Identity& id) const {
    std::vector<std::string> argv = {
        (speleo::test::binary_dir() / "tests/security/speleo-security-probe").string(), cmd, "--domain",
        std::to_string(domain)};
    if (!id.folder.empty()) argv.insert(argv.end(), {"--security-folder", id.folder, "--identity", id.name});
    return argv;
  }
  std::unique_ptr<ChildProcess> publisher(int domain, const Identity& id, int robot_id,
                                          const std::string& partition, int count, double hold_s = 12.0) {
    auto argv = probe("publish", domain, id);
    argv.insert(argv.end(), {"--robot-id", std::to_string(robot_id), "--partition", partition, "--count",
                             std::to_string(count), "--hold-s", std::to_string(hold_s)});
    return std::make_unique<ChildProcess>(argv, log_path());
  }
  std::unique_ptr<ChildProcess> receiver(int domain, const Identity& id, const std::string& robots,
                                         int expect, double timeout_s) {
    auto argv = probe("receive", domain, id);
    argv.insert(argv.end(), {"--robots", robots, "--expect", std::to_string(expect), "--timeout-s",
                             std::to_string(timeout_s)});
    return std::make_unique<ChildProcess>(argv, log_path());
  }
  /// Waits for @p child (bounded) and parses its JSON report.
  static nlohmann::json report(ChildProcess& child, int expected_exit = 0) {
    const std::optional<int> rc = child.wait(40s);
    EXPECT_TRUE(rc.has_value()) << "probe did not exit: " << child.output();
    EXPECT_EQ(rc.value_or(-1), expected_exit) << child.output();
    try {  // the last line that is a JSON object (Fast DDS logs to stderr, interleaved)
      const std::string out = child.output();
      std::size_t end = out.size();
      while (end > 0) {
        const std::size_t begin = out.rfind('\n', end - 1);
        const std::size_t from = begin == std::string::npos ? 0 : begin + 1;
        if (out.compare(from, 1, "{") == 0) return nlohmann::json::parse(out.substr(from, end - from));
        if (begin == std::string::npos) break;
        end = begin;
      }
      throw std::runtime_error("none");
    } catch (const std::exception&) {
      ADD_FAILURE() << "no JSON report: " << child.output();
      return nlohmann::json::object();
    }
  }
  std::filesystem::path log_path() { return local_ / ("probe_" + std::to_string(logs_++) + ".log"); }

  static std::unique_ptr<ScratchDir> scratch_;
  ScratchDir local_;
  int logs_ = 0;
};

std::unique_ptr<ScratchDir> SecurityTest::scratch_;

/// report[key][robot] as a number, -1 when absent (a failed probe).
int count(const nlohmann::json& report, const std::string& key, const std::string& robot = "") {
  const nlohmann::json* v = report.contains(key) ? &report[key] : nullptr;
  if (v != nullptr && !robot.empty()) v = v->contains(robot) ? &(*v)[robot] : nullptr;
  return v != nullptr && v->is_number() ? v->get<int>() : -1;
}

TEST_F(SecurityTest, SecuredRobotToMothershipLinkDelivers) {
  auto pub = publisher(130, mission("robot_1"), 1, "robot_1", 5);
  auto sub = receiver(130, mission("mothership"), "1", 5, 25.0);
  const nlohmann::json r = report(*sub);
  EXPECT_EQ(count(r, "accepted", "1"), 5) << r.dump();
  EXPECT_EQ(count(r, "refused_id_mismatch"), 0);
  pub->send(SIGKILL);
}

TEST_F(SecurityTest, ParticipantWithoutIdentityCanNeitherReadNorInject) {
  auto genuine = publisher(131, mission("robot_1"), 1, "robot_1", 5);
  auto injector = publisher(131, {}, 1, "robot_1", 7);  // no certificates, robot 1's id and partition
  auto secured = receiver(131, mission("mothership"), "1", 6, 8.0);
  auto eavesdropper = receiver(131, {}, "1", 8, 8.0);
  const nlohmann::json s = report(*secured);
  const nlohmann::json e = report(*eavesdropper);
  EXPECT_EQ(count(s, "accepted", "1"), 5) << "only the genuine robot's 5 samples: " << s.dump();
  EXPECT_EQ(count(s, "matched_writers", "1"), 1) << s.dump();
  // The unsecured pair is plain DDS and talks: the eavesdropper gets the injector's 7 samples (so it was
  // reading) and none of the genuine robot's 5.
  EXPECT_EQ(count(e, "accepted", "1"), 7) << "the unsecured reader got secured data: " << e.dump();
  EXPECT_EQ(count(e, "matched_writers", "1"), 1) << e.dump();
}

TEST_F(SecurityTest, IdentityFromAnotherCaCanNeitherReadNorInject) {
  auto genuine = publisher(132, mission("robot_1"), 1, "robot_1", 5);
  auto impostor = publisher(132, foreign("robot_1"), 1, "robot_1", 7);  // same name, other CA
  auto secured = receiver(132, mission("mothership"), "1", 6, 8.0);
  auto outsider = receiver(132, foreign("mothership"), "1", 8, 8.0);
  const nlohmann::json s = report(*secured);
  const nlohmann::json o = report(*outsider);
  EXPECT_EQ(count(s, "accepted", "1"), 5) << "the mission got the impostor's samples: " << s.dump();
  EXPECT_EQ(count(o, "accepted", "1"), 7) << "the foreign mission got the genuine samples: " << o.dump();
}

TEST_F(SecurityTest, RobotCannotWriteIntoAnotherRobotsPartition) {
  auto sub = receiver(133, mission("mothership"), "1", 1, 6.0);
  auto thief = publisher(133, mission("robot_2"), 1, "robot_1", 5, 0.0);
  const nlohmann::json t = report(*thief, 4);
  EXPECT_EQ(t.value("error", ""), "writer refused") << t.dump();
  const nlohmann::json r = report(*sub);
  EXPECT_EQ(count(r, "accepted_total"), 0) << r.dump();
}

TEST_F(SecurityTest, RobotCannotPublishUnderAnotherRobotsId) {
  auto genuine = publisher(134, mission("robot_1"), 1, "robot_1", 5);
  auto thief = publisher(134, mission("robot_2"), 1, "robot_2", 5);  // its own partition, robot 1's id
  auto sub = receiver(134, mission("mothership"), "1,2", 10, 8.0);
  const nlohmann::json r = report(*sub);
  EXPECT_EQ(count(r, "accepted", "1"), 5) << r.dump();
  EXPECT_EQ(count(r, "accepted", "2"), 0) << r.dump();
  EXPECT_EQ(count(r, "refused_id_mismatch"), 5)
      << "robot 2's samples must arrive and be refused: " << r.dump();
}

TEST_F(SecurityTest, StolenPermissionsAreRefused) {
  // robot_2's certificate with robot_1's (signed) permissions: the grant's subject does not match.
  const std::filesystem::path forged = local_.path() / "forged";
  std::filesystem::copy(mission("robot_1").folder, forged, std::filesystem::copy_options::recursive);
  std::filesystem::copy_file(forged / "robot_2/cert.pem", forged / "robot_1/cert.pem",
                             std::filesystem::copy_options::overwrite_existing);
  std::filesystem::copy_file(forged / "robot_2/key.pem", forged / "robot_1/key.pem",
                             std::filesystem::copy_options::overwrite_existing);
  auto thief = publisher(135, {forged.string(), "robot_1"}, 1, "robot_1", 1, 0.0);
  const nlohmann::json t = report(*thief, 3);
  EXPECT_NE(t.value("error", "").find("participant refused"), std::string::npos) << t.dump();
}

TEST(SecurityOptions, NamesTheMissingFile) {
  ScratchDir dir;
  const auto script = (speleo::test::source_dir() / "deploy/security/make-mission-pki.sh").string();
  ASSERT_EQ(speleo::test::run_command({script, dir.path().string(), "robot_3"}).exit_code, 0);
  speleo::qos::SecurityOptions o{true, dir.path(), "robot_3"};
  EXPECT_NO_THROW(o.validate());
  for (const auto& [what, path] : o.files()) {
    const std::filesystem::path moved = path.string() + ".away";
    std::filesystem::rename(path, moved);
    try {
      o.validate();
      ADD_FAILURE() << what << " missing, yet valid";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
    std::filesystem::rename(moved, path);
  }
  o.identity = "robot_9";
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.identity.clear();
  EXPECT_THROW(o.validate(), std::invalid_argument);
  EXPECT_NO_THROW(speleo::qos::SecurityOptions{}.validate());  // disabled: nothing to check
}

}  // namespace

namespace {

speleo::qos::SecurityOptions read_yaml(const std::filesystem::path& file, const std::string& text) {
  speleo::test::write_file(file, text);
  const YAML::Node root = YAML::LoadFile(file.string());
  const speleo::io::yaml::Fields dds(file, root["dds"], "dds");
  return speleo::qos::read_security(dds.child("security"), "robot_4");
}

TEST(SecurityYaml, ReadsRelativeFolderAndDefaultIdentity) {
  ScratchDir dir;
  const auto script = (speleo::test::source_dir() / "deploy/security/make-mission-pki.sh").string();
  ASSERT_EQ(speleo::test::run_command({script, (dir.path() / "pki").string(), "robot_4", "relay"}).exit_code,
            0);
  const auto o = read_yaml(dir / "robot.yaml", "dds: {security: {enabled: true, folder: pki}}\n");
  EXPECT_TRUE(o.enabled);
  EXPECT_EQ(o.identity, "robot_4");
  EXPECT_EQ(o.folder, (dir.path() / "pki").lexically_normal());
  EXPECT_EQ(
      read_yaml(dir / "r.yaml", "dds: {security: {enabled: true, folder: pki, identity: relay}}\n").identity,
      "relay");
  EXPECT_FALSE(read_yaml(dir / "off.yaml", "dds: {domain_id: 3}\n").enabled);
  const auto fails = [&](const std::string& text, const std::string& needle) {
    try {
      (void)read_yaml(dir / "bad.yaml", text);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const speleo::io::ReadError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
    }
  };
  fails("dds: {security: {enabled: true}}\n", "dds.security.folder: missing");
  fails("dds: {security: {enabled: true, folder: nowhere}}\n", "identity_ca file");
  fails("dds: {security: {enabled: true, folder: pki, identity: robot_9}}\n", "robot_9/cert.pem is missing");
  fails("dds: {security: {enabled: yes please}}\n", "dds.security.enabled");
  fails("dds: {security: {enabled: true, folder: pki, key: x}}\n", "dds.security.key: unknown field");
}

}  // namespace
