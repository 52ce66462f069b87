/// @file mission_restart_test.cpp
/// @brief speleo-mission run restarts a robot or the mothership that dies (issue 9, labels fault and
/// integration, domains 206-207, 210-211): a real launcher with its real speleo-robot and speleo-mothership
/// over UDP on this host; the test kill -9s the robot process the launcher started (its pid from the
/// launcher's own log) mid-flight.
///  - `restart: {on_failure: true}`: the launcher starts the robot again on its folder; it replays its outbox
///    and flies to the end. Oracle (outbox_journal_oracle.hpp, as the robot restart test): the robot's outbox
///    against the mothership's journal — every keyframe of both lives fused once, no gap — and mission.json
///    says one restart after exit 137.
///  - `max_restarts: 1`, killed twice: the second death stops the mission (robot_failed, exit 1).
///  - `mothership: {restart: {on_failure: true}}` (domain 210): the mothership kill -9'd mid-flight is
///  started
///    again on its folder and ends with every keyframe of the robot's outbox once; without that policy
///    (domain 211) its death stops the mission (mothership_failed, exit 1).
///  - The option itself: defaults (off), the mission's policy, a robot's keys over it, bad values refused
///    naming the file and the field.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <functional>
#include <optional>
#include <regex>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "outbox_journal_oracle.hpp"
#include "speleo/io/read_error.hpp"
#include "speleo/mission/mission_options.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

using namespace std::chrono_literals;
using Json = nlohmann::json;

std::filesystem::path mission_bin() {
  return binary_dir() / "deploy" / "mission" / "speleo-mission";
}

/// One robot flying 6 m out and back through the procedural cave (about 14 s, a keyframe every second or
/// so; small frames and mixtures), the mothership (its own restart policy @p mothership_restart, when given),
/// and the robots' restart policy @p restart.
std::string mission_yaml(int domain, const std::string& restart, const std::string& mothership_restart = "") {
  return "mission: mission-restart-test\nduration_s: 150\nstop_when_settled: false\nstop_timeout_s: 20\n"
         "restart: " +
         restart +
         "\nworld: procedural:seed=7\n"
         "dds: {domain_id: " +
         std::to_string(domain) +
         ", transport: udp}\n"
         "gmm: {components: 20, max_iterations: 10}\nkeyframes: {lambda: 0.8}\n"
         "grid: {size_m: [16, 16, 6], resolution: 0.2, max_range: 10.0}\n"
         "camera: {width: 160, height: 120, min_range: 0.1, max_range: 10.0, noise: false}\n"
         "mothership: {export_period_s: 0.5, ply_points: 1000" +
         (mothership_restart.empty() ? std::string() : ", restart: " + mothership_restart) +
         "}\n"
         "robots:\n  - id: 1\n    start_transform: [0, 0, 0, 0, 0, 0.23]\n"
         "    input: {kind: flight, rate_hz: 10, waypoints: [[0, 0, 0, 0.23], [3.88, 0.91, -0.13], [7.82, "
         "1.59, "
         "0.05], [3.88, 0.91, -0.13, 3.37], [0, 0, 0]]}\n";
}

Json read_json(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) return Json();
  Json j = Json::parse(read_file(file), nullptr, false);
  return j.is_discarded() ? Json() : j;
}

/// Polls @p check (every 100 ms) until it holds or @p timeout passes; whether it held.
bool wait_until(const std::function<bool()>& check, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (check()) return true;
    std::this_thread::sleep_for(100ms);
  }
  return check();
}

std::uint64_t fused(const std::filesystem::path& summary) {
  const Json s = read_json(summary);
  if (!s.is_object() || !s.contains("robots")) return 0;
  for (const auto& r : s["robots"]) {
    if (r.value("robot_id", 0u) == 1u) return r.value("keyframes_fused", std::uint64_t{0});
  }
  return 0;
}

/// The pid of robot 1's (or @p who's) @p nth start (0: the first) as the launcher logged it, or 0.
pid_t robot_pid(const ChildProcess& launcher, std::size_t nth, const std::string& who = "robot 1") {
  const std::string log = launcher.output();
  const std::regex line(who + R"( (started|restarted) \(pid (\d+)\))");
  std::size_t n = 0;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator();
       ++it, ++n) {
    if (n == nth) return static_cast<pid_t>(std::stol((*it)[2]));
  }
  return 0;
}

/// A mission of the launcher in its own scratch folder.
struct MissionRun {
  ScratchDir dir;
  std::filesystem::path out = dir / "out";
  std::filesystem::path stats = out / "robots" / "1" / "stats.json";
  std::filesystem::path summary = out / "mothership" / "summary.json";
  std::unique_ptr<ChildProcess> launcher;

  MissionRun(int domain, const std::string& restart, const std::string& mothership_restart = "") {
    write_file(dir / "mission.yaml", mission_yaml(domain, restart, mothership_restart));
    launcher = std::make_unique<ChildProcess>(
        std::vector<std::string>{mission_bin().string(), "run", (dir / "mission.yaml").string(), "--output",
                                 out.string()},
        dir / "mission.log");
  }

  /// kill -9 of the robot's @p nth life once it published @p published keyframes and the mothership fused
  /// @p held; the stats it wrote last before.
  Json kill_robot(std::size_t nth, std::uint64_t published, std::uint64_t held) {
    Json at_kill;
    const bool ready = wait_until(
        [&] {
          at_kill = read_json(stats);
          return robot_pid(*launcher, nth) > 0 && at_kill.is_object() &&
                 at_kill.value("keyframes_replayed", std::uint64_t{0}) >= (nth == 0 ? 0 : 1) &&
                 at_kill.value("keyframes_published", std::uint64_t{0}) >= published &&
                 fused(summary) >= held;
        },
        90s);
    EXPECT_TRUE(ready) << launcher->output();
    if (!ready) return Json();
    EXPECT_EQ(at_kill["state"], "mapping") << "killed mid-flight";
    EXPECT_EQ(::kill(robot_pid(*launcher, nth), SIGKILL), 0);
    return at_kill;
  }
};

TEST(MissionRestartOption, ARobotsKeysGoOverTheMissionsAndBadValuesAreRefusedNamingTheField) {
  ScratchDir dir;
  const auto load = [&](const std::string& yaml) {
    write_file(dir / "m.yaml", yaml);
    return mission::load_mission(dir / "m.yaml");
  };
  const std::string base = mission_yaml(206, "{on_failure: true, delay_s: 2}");
  const mission::RestartPolicy none = load(mission_yaml(206, "{}")).robots[0].restart;
  EXPECT_FALSE(none.on_failure);
  EXPECT_EQ(none.max_restarts, 3u);
  EXPECT_EQ(none.delay_s, 1.0);
  const mission::MissionOptions m = load(base);
  EXPECT_TRUE(m.robots[0].restart.on_failure);
  EXPECT_EQ(m.robots[0].restart.max_restarts, 3u);
  EXPECT_EQ(m.robots[0].restart.delay_s, 2.0);
  EXPECT_FALSE(m.mothership.restart.on_failure) << "the mission's restart: is the robots' only";
  const mission::RestartPolicy ms =
      load(mission_yaml(206, "{}", "{on_failure: true, max_restarts: 2}")).mothership.restart;
  EXPECT_TRUE(ms.on_failure);
  EXPECT_EQ(ms.max_restarts, 2u);
  EXPECT_EQ(ms.delay_s, 1.0);
  const mission::RestartPolicy own = load(base + "    restart: {max_restarts: 7}\n").robots[0].restart;
  EXPECT_TRUE(own.on_failure) << "the mission's key, under the robot's own";
  EXPECT_EQ(own.max_restarts, 7u);
  EXPECT_EQ(own.delay_s, 2.0);
  const struct {
    std::string yaml, field;
  } bad[] = {{mission_yaml(206, "{on_failure: maybe}"), "restart.on_failure"},
             {mission_yaml(206, "{max_restarts: -1}"), "restart.max_restarts"},
             {mission_yaml(206, "{delay_s: -0.5}"), "restart.delay_s"},
             {mission_yaml(206, "{on_falure: true}"), "restart.on_falure"},
             {base + "    restart: {delay_s: forever}\n", "robots[0].restart.delay_s"},
             {mission_yaml(206, "{}", "{on_failure: perhaps}"), "mothership.restart.on_failure"}};
  for (const auto& c : bad) {
    try {
      (void)load(c.yaml);
      ADD_FAILURE() << c.field << " accepted";
    } catch (const io::ReadError& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("m.yaml"), std::string::npos) << e.what();
    }
  }
}

TEST(MissionRestart, ARobotKilledWithSigkillIsRestartedAndTheMothershipEndsWithEveryKeyframeOnce) {
  MissionRun run(206, "{on_failure: true, max_restarts: 2, delay_s: 0.5}");
  const Json at_kill = run.kill_robot(0, 4, 2);
  ASSERT_FALSE(at_kill.is_null());
  ASSERT_TRUE(wait_until([&] { return robot_pid(*run.launcher, 1) > 0; }, 20s)) << run.launcher->output();
  // The second life flies to the end; the mothership then holds everything its outbox holds.
  Json done;
  ASSERT_TRUE(wait_until(
      [&] {
        done = read_json(run.stats);
        return done.is_object() && done.value("keyframes_replayed", std::uint64_t{0}) > 0 &&
               done.value("state", "mapping") != "mapping" &&
               fused(run.summary) >= done["outbox"]["records"].get<std::uint64_t>();
      },
      120s))
      << run.launcher->output() << read_file(run.out / "robots" / "1" / "robot.log");
  run.launcher->send(SIGTERM);
  ASSERT_EQ(run.launcher->wait(90s), std::optional<int>(0)) << run.launcher->output();

  const Json mission = read_json(run.out / "mission.json");
  const Json& robot = mission["robots"][0];
  EXPECT_EQ(mission["stop_reason"], "signal");
  EXPECT_EQ(robot["restarts"], 1) << robot.dump();
  EXPECT_EQ(robot["earlier_exit_codes"], Json::array({128 + SIGKILL})) << robot.dump();
  EXPECT_EQ(robot["exit_code"], 0);
  EXPECT_EQ(robot["problem"], "");
  const Json last = read_json(run.stats);
  EXPECT_GE(last["keyframes_replayed"].get<std::uint64_t>(),
            at_kill["keyframes_published"].get<std::uint64_t>())
      << "the restarted robot lost keyframes its first life had published";
  EXPECT_EQ(last["outbox"]["append_failures"], 0);

  const OutboxAgainstJournal o = expect_journal_holds_outbox_once(run.out / "robots" / "1" / "outbox.sgo", 1,
                                                                  run.out / "mothership" / "journal.sgj");
  EXPECT_GT(o.published, last["keyframes_replayed"].get<std::uint64_t>())
      << "the second life published nothing new";
  std::cout << "mission restart: killed at " << at_kill["keyframes_published"]
            << " published, restarted with " << last["keyframes_replayed"] << " replayed; " << o.published
            << " published in all, " << o.fused.size() << " fused" << std::endl;
}

TEST(MissionRestart, ADeathBeyondMaxRestartsStopsTheMissionAsARobotFailure) {
  MissionRun run(207, "{on_failure: true, max_restarts: 1, delay_s: 0}");
  ASSERT_FALSE(run.kill_robot(0, 2, 0).is_null());
  ASSERT_FALSE(run.kill_robot(1, 3, 0).is_null());
  ASSERT_EQ(run.launcher->wait(60s), std::optional<int>(1)) << run.launcher->output();
  EXPECT_EQ(robot_pid(*run.launcher, 2), 0) << "started a third time";
  const Json mission = read_json(run.out / "mission.json");
  const Json& robot = mission["robots"][0];
  EXPECT_EQ(mission["stop_reason"], "robot_failed");
  EXPECT_EQ(robot["restarts"], 1) << robot.dump();
  EXPECT_EQ(robot["exit_code"], 128 + SIGKILL);
  EXPECT_NE(robot["problem"].get<std::string>().find("exit code 137"), std::string::npos) << robot.dump();
}

/// kill -9 of the mothership's @p nth life once robot 1 published @p published keyframes and the mothership
/// fused @p held; robot 1's stats then.
Json kill_mothership(MissionRun& run, std::size_t nth, std::uint64_t published, std::uint64_t held) {
  Json at_kill;
  const bool ready = wait_until(
      [&] {
        at_kill = read_json(run.stats);
        return robot_pid(*run.launcher, nth, "mothership") > 0 && at_kill.is_object() &&
               at_kill.value("keyframes_published", std::uint64_t{0}) >= published &&
               fused(run.summary) >= held;
      },
      90s);
  EXPECT_TRUE(ready) << run.launcher->output();
  if (!ready) return Json();
  EXPECT_EQ(::kill(robot_pid(*run.launcher, nth, "mothership"), SIGKILL), 0);
  return at_kill;
}

// `mothership: {restart: ...}`: the launcher starts a killed mothership again on its folder; it replays its
// journal, the robot's writer serves it its history again, and it ends with every keyframe of the robot's
// outbox once (the journal against the outbox, as above), mission.json saying one restart after exit 137.
TEST(MissionRestart, AMothershipKilledWithSigkillIsRestartedAndEndsWithEveryKeyframeOnce) {
  MissionRun run(210, "{}", "{on_failure: true, delay_s: 0.5}");
  const Json at_kill = kill_mothership(run, 0, 3, 2);
  ASSERT_FALSE(at_kill.is_null());
  EXPECT_EQ(at_kill["state"], "mapping") << "killed while the robot flies";
  ASSERT_TRUE(wait_until([&] { return robot_pid(*run.launcher, 1, "mothership") > 0; }, 20s))
      << run.launcher->output();
  Json done;
  ASSERT_TRUE(wait_until(
      [&] {
        done = read_json(run.stats);
        return done.is_object() && done.value("state", "mapping") != "mapping" &&
               fused(run.summary) >= done["outbox"]["records"].get<std::uint64_t>();
      },
      120s))
      << run.launcher->output() << read_file(run.out / "mothership" / "mothership.log");
  run.launcher->send(SIGTERM);
  ASSERT_EQ(run.launcher->wait(90s), std::optional<int>(0)) << run.launcher->output();
  const Json mission = read_json(run.out / "mission.json");
  EXPECT_EQ(mission["stop_reason"], "signal");
  EXPECT_EQ(mission["mothership"]["restarts"], 1) << mission["mothership"].dump();
  EXPECT_EQ(mission["mothership"]["earlier_exit_codes"], Json::array({128 + SIGKILL}));
  EXPECT_EQ(mission["mothership"]["exit_code"], 0);
  EXPECT_EQ(mission["robots"][0]["restarts"], 0);
  const std::string log = read_file(run.out / "mothership" / "mothership.log");
  EXPECT_NE(log.find("--- speleo-mission: restart 1 after exit 137 ---"), std::string::npos) << log;
  const OutboxAgainstJournal o = expect_journal_holds_outbox_once(run.out / "robots" / "1" / "outbox.sgo", 1,
                                                                  run.out / "mothership" / "journal.sgj");
  EXPECT_GT(o.published, at_kill["keyframes_published"].get<std::uint64_t>()) << "nothing after the kill";
  std::cout << "mothership restart: killed at " << at_kill["keyframes_published"] << " published; "
            << o.published << " published in all, " << o.fused.size() << " fused" << std::endl;
}

// Without a mothership restart policy its death stops the mission (mothership_failed, exit 1).
TEST(MissionRestart, AMothershipDeathWithoutAPolicyStopsTheMission) {
  MissionRun run(211, "{on_failure: true}");
  ASSERT_FALSE(kill_mothership(run, 0, 1, 0).is_null());
  ASSERT_EQ(run.launcher->wait(60s), std::optional<int>(1)) << run.launcher->output();
  EXPECT_EQ(robot_pid(*run.launcher, 1, "mothership"), 0) << "restarted without a policy";
  const Json mission = read_json(run.out / "mission.json");
  EXPECT_EQ(mission["stop_reason"], "mothership_failed");
  EXPECT_EQ(mission["mothership"]["exit_code"], 128 + SIGKILL);
  EXPECT_EQ(mission["mothership"]["restarts"], 0);
}

}  // namespace
}  // namespace speleo::test
