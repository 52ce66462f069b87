/// @file mothership_process_test.cpp
/// @brief Real speleo-mothership processes fed over DDS by speleo-mothership-test-publisher: bad keyframes
/// are rejected and counted while the service keeps running; a SIGKILL'd mothership rebuilds the same map
/// from its journal (a torn tail appended by hand is dropped) and does not fuse the publisher's
/// transient-local re-delivery twice. Domains 63-65 (60 and 61 are the mission tests').

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "child_process.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

using namespace std::chrono_literals;

std::filesystem::path mothership_bin() {
  return binary_dir() / "mothership" / "speleo-mothership";
}
std::filesystem::path publisher_bin() {
  return binary_dir() / "tests" / "mothership" / "speleo-mothership-test-publisher";
}

void write_config(const std::filesystem::path& path, int domain, const std::filesystem::path& out) {
  write_file(path, "mission: process-test\noutput_dir: " + out.string() +
                       "\nrobots:\n  - {id: 1, start_transform: [0, 0, 0, 0, 0, 0]}\n"
                       "  - {id: 2, start_transform: [5, 0, 0, 0, 0, 1.5]}\n"
                       "keyframes: {max_components: 64}\nexports: {period_s: 0.3, ply_points: 2000}\n"
                       "products: {summary_period_s: 1}\n"
                       "dds: {domain_id: " +
                       std::to_string(domain) + ", transport: udp}\n");
}

/// summary.json once @p done holds for it (polled every 50 ms up to @p timeout); null otherwise.
nlohmann::json wait_summary(const std::filesystem::path& file,
                            const std::function<bool(const nlohmann::json&)>& done,
                            std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  nlohmann::json last;
  while (std::chrono::steady_clock::now() < end) {
    if (std::filesystem::exists(file)) {
      last = nlohmann::json::parse(read_file(file), nullptr, false);
      if (!last.is_discarded() && done(last)) return last;
    }
    std::this_thread::sleep_for(50ms);
  }
  ADD_FAILURE() << "timed out; last summary: " << last.dump();
  return nlohmann::json();
}

const nlohmann::json* robot(const nlohmann::json& s, int id) {
  for (const auto& r : s["robots"]) {
    if (r["robot_id"] == id) return &r;
  }
  return nullptr;
}

std::uint64_t fused(const nlohmann::json& s, int id) {
  const nlohmann::json* r = robot(s, id);
  return r ? (*r)["keyframes_fused"].get<std::uint64_t>() : 0;
}
std::uint64_t received(const nlohmann::json& s, int id) {
  const nlohmann::json* r = robot(s, id);
  return r ? (*r)["keyframes_received"].get<std::uint64_t>() : 0;
}

TEST(MothershipProcessTest, BadKeyframesAreRejectedCountedAndNeverFused) {
  ScratchDir dir;
  const int domain = 63;
  write_config(dir / "m.yaml", domain, dir / "out");
  ChildProcess ms({mothership_bin().string(), "--config", (dir / "m.yaml").string()}, dir / "ms.log");
  ASSERT_TRUE(wait_for_file(dir / "out" / "summary.json", 20s)) << ms.output();
  // Robot 1: 3 good, one of each bad kind, 2 good; robot 3 is not a known robot.
  ChildProcess p1({publisher_bin().string(), "--domain", std::to_string(domain), "--robot", "1", "--plan",
                   "good:3,nan:1,non_pd:1,weights:1,over_cap:1,gap:1,good:2,seq_back:1"},
                  dir / "p1.log");
  ChildProcess p3(
      {publisher_bin().string(), "--domain", std::to_string(domain), "--robot", "3", "--plan", "good:2"},
      dir / "p3.log");
  const nlohmann::json s = wait_summary(
      dir / "out" / "summary.json",
      [](const nlohmann::json& j) { return received(j, 1) >= 10 && received(j, 3) >= 2; }, 30s);
  ASSERT_FALSE(s.is_null()) << ms.output();
  const nlohmann::json& r1 = *robot(s, 1);
  EXPECT_EQ(r1["keyframes_received"], 10);
  EXPECT_EQ(r1["keyframes_fused"], 5);
  EXPECT_EQ(r1["keyframes_rejected"], 5);
  const nlohmann::json& why = r1["rejected_by_reason"];
  EXPECT_EQ(why["non_finite"], 1) << why;
  EXPECT_EQ(why["not_positive_definite"], 1) << why;
  EXPECT_EQ(why["bad_weights"], 1) << why;
  EXPECT_EQ(why["too_many_components"], 1) << why;
  EXPECT_EQ(why["sequence_back"], 1) << why;
  const nlohmann::json& r3 = *robot(s, 3);
  EXPECT_EQ(r3["keyframes_fused"], 0);
  EXPECT_EQ(r3["rejected_by_reason"]["unknown_robot"], 2);
  EXPECT_EQ(s["keyframes"], 5);  // only the good ones are in the map
  EXPECT_FALSE(ms.wait(0ms).has_value()) << "the service must keep running";
  // And it still fuses: robot 2 joins after the bad samples.
  ChildProcess p2(
      {publisher_bin().string(), "--domain", std::to_string(domain), "--robot", "2", "--plan", "good:3"},
      dir / "p2.log");
  const nlohmann::json after = wait_summary(
      dir / "out" / "summary.json", [](const nlohmann::json& j) { return fused(j, 2) >= 3; }, 30s);
  EXPECT_EQ(after["keyframes"], 8);
  ms.send(SIGTERM);
  EXPECT_EQ(ms.wait(20s), std::optional<int>(0)) << ms.output();
}

TEST(MothershipProcessTest, SigkillThenRestartRebuildsTheSameMapWithoutDuplicates) {
  ScratchDir dir;
  const int domain = 64;
  write_config(dir / "m.yaml", domain, dir / "out");
  const std::vector<std::string> ms_args = {mothership_bin().string(), "--config", (dir / "m.yaml").string()};
  // The publishers stay alive across the mothership's death: their transient-local history is re-delivered.
  ChildProcess p1({publisher_bin().string(), "--domain", std::to_string(domain), "--robot", "1", "--plan",
                   "good:12", "--hold-s", "60"},
                  dir / "p1.log");
  ChildProcess p2({publisher_bin().string(), "--domain", std::to_string(domain), "--robot", "2", "--plan",
                   "good:8", "--hold-s", "60", "--seed", "2"},
                  dir / "p2.log");
  std::string digest;
  std::string map_json;
  {
    ChildProcess ms(ms_args, dir / "ms1.log");
    const nlohmann::json s = wait_summary(
        dir / "out" / "summary.json",
        [](const nlohmann::json& j) { return fused(j, 1) == 12 && fused(j, 2) == 8; }, 30s);
    ASSERT_FALSE(s.is_null()) << ms.output();
    digest = s["map_digest"];
    map_json = read_file(dir / "out" / "map.json");  // written in the same export, before summary.json
    ms.send(SIGKILL);
    EXPECT_EQ(ms.wait(10s), std::optional<int>(128 + SIGKILL));
  }
  // A crash in the middle of an append: half a record at the journal's end.
  {
    std::ofstream j(dir / "out" / "journal.sgj", std::ios::binary | std::ios::app);
    const char torn[] = {0x40, 0x10, 0, 0, 0x12, 0x34, 0x56, 0x78, 1, 2, 3};
    j.write(torn, sizeof torn);
  }
  std::filesystem::remove(dir / "out" / "summary.json");
  ChildProcess ms(ms_args, dir / "ms2.log");
  // Replayed at start (first export), then the 20 re-delivered keyframes are recognised as duplicates.
  const nlohmann::json s = wait_summary(
      dir / "out" / "summary.json",
      [](const nlohmann::json& j) { return received(j, 1) >= 24 && received(j, 2) >= 16; }, 30s);
  ASSERT_FALSE(s.is_null()) << ms.output();
  EXPECT_EQ(s["journal"]["replayed_records"], 20);
  EXPECT_EQ(s["journal"]["dropped_tail_bytes"], 11);
  EXPECT_EQ(fused(s, 1), 12u);
  EXPECT_EQ(fused(s, 2), 8u);
  EXPECT_EQ((*robot(s, 1))["keyframes_duplicate"], 12);
  EXPECT_EQ(s["keyframes"], 20);
  EXPECT_EQ(s["map_digest"], digest);
  EXPECT_EQ(read_file(dir / "out" / "map.json"), map_json);
  EXPECT_NE(ms.output().find("dropped a bad tail of 11 bytes"), std::string::npos) << ms.output();
  ms.send(SIGTERM);
  EXPECT_EQ(ms.wait(20s), std::optional<int>(0)) << ms.output();
}

TEST(MothershipProcessTest, Sigusr1ExportsAtOnce) {
  ScratchDir dir;
  write_file(dir / "m.yaml", "mission: usr1\noutput_dir: " + (dir / "out").string() +
                                 "\nrobots: []\nexports: {period_s: 3600}\ndds: {domain_id: 65}\n");
  ChildProcess ms({mothership_bin().string(), "--config", (dir / "m.yaml").string()}, dir / "ms.log");
  const nlohmann::json first = wait_summary(
      dir / "out" / "summary.json", [](const nlohmann::json&) { return true; }, 20s);
  ASSERT_FALSE(first.is_null());
  EXPECT_EQ(first["exports"], 1);
  ms.send(SIGUSR1);
  const nlohmann::json second = wait_summary(
      dir / "out" / "summary.json", [](const nlohmann::json& j) { return j["exports"] == 2; }, 10s);
  EXPECT_FALSE(second.is_null());
  ms.send(SIGTERM);
  EXPECT_EQ(ms.wait(20s), std::optional<int>(0)) << ms.output();
  EXPECT_EQ(nlohmann::json::parse(read_file(dir / "out" / "summary.json"))["exports"], 3);  // and at shutdown
}

}  // namespace
}  // namespace speleo::test
