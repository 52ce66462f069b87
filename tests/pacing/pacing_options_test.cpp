/// @file pacing_options_test.cpp
/// @brief The link-pacing option (issue 4) without a network: `dds.link_budget.pacing` in a robot config
/// and `link_budget: {..., pacing}` in a mission file, read field by field into qos::LinkBudget::Pacing,
/// passed by the mission runner into each robot's config, turned into the pacer and the flow-controller
/// bound; bad values refused naming the file and the field.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "speleo/io/read_error.hpp"
#include "speleo/mission/mission_options.hpp"
#include "speleo/qos/participant_options.hpp"
#include "speleo/robot_agent/robot_options.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

/// A minimal robot config whose dds.link_budget ends with @p pacing_line (empty: no pacing key).
[[nodiscard]] std::string robot_yaml(const std::string& pacing, const std::string& method = "gmm") {
  std::string y =
      "robot: {id: 1, start_transform: [0, 0, 0, 0, 0, 0]}\n"
      "input: {kind: flight, world: 'procedural:seed=7', waypoints: [[0, 0, 0], [1, 0, 0]]}\n"
      "method: " +
      method +
      "\n"
      "dds:\n"
      "  domain_id: 144\n"
      "  link_budget:\n"
      "    bytes_per_period: 3125\n"
      "    period_ms: 100\n";
  if (!pacing.empty()) y += "    pacing: " + pacing + "\n";
  return y;
}

[[nodiscard]] robot_agent::RobotOptions load(const ScratchDir& dir, const std::string& yaml) {
  write_file(dir / "robot.yaml", yaml);
  return robot_agent::load_robot_options(dir / "robot.yaml");
}

/// The error of loading @p yaml (empty when it loads).
[[nodiscard]] std::string error_of(const std::string& yaml) {
  ScratchDir dir;
  try {
    (void)load(dir, yaml);
  } catch (const io::ReadError& e) {
    return e.what();
  }
  return "";
}

TEST(RobotPacingOption, AbsentOrFalseLeavesThePacerOff) {
  ScratchDir dir;
  const robot_agent::RobotOptions none = load(dir, robot_yaml(""));
  ASSERT_TRUE(none.dds.link_budget.has_value());
  EXPECT_FALSE(none.dds.link_budget->pacing.has_value());
  EXPECT_FALSE(load(dir, robot_yaml("false")).dds.link_budget->pacing.has_value());
  // Without pacing the flow controller holds the budget itself, per its own period.
  const auto fc = qos::make_flow_controller(*none.dds.link_budget);
  EXPECT_EQ(fc->max_bytes_per_period, 3125);
  EXPECT_EQ(fc->period_ms, 100u);
}

TEST(RobotPacingOption, TrueGivesTheDefaultsAndTheControllerBecomesABoundAboveThePacer) {
  ScratchDir dir;
  const robot_agent::RobotOptions o = load(dir, robot_yaml("true"));
  ASSERT_TRUE(o.dds.link_budget && o.dds.link_budget->pacing);
  const qos::LinkBudget& b = *o.dds.link_budget;
  EXPECT_EQ(b.pacing->window_ms, 1000u);
  EXPECT_EQ(b.pacing->jitter_margin_ms, 10u);
  EXPECT_DOUBLE_EQ(b.pacing->controller_factor, 1.1);
  const qos::LinkPacerOptions p = qos::pacer_options(b);
  EXPECT_DOUBLE_EQ(p.bytes_per_second, 3125.0 * 1000.0 / 100.0);  // 0.25 Mbit/s
  EXPECT_EQ(p.window.count(), 1000);
  EXPECT_EQ(p.jitter_margin.count(), 10);
  const auto fc = qos::make_flow_controller(b);
  EXPECT_EQ(fc->max_bytes_per_period, static_cast<std::int32_t>(std::ceil(1.1 * 31250.0)));
  EXPECT_EQ(fc->period_ms, 1000u);
}

TEST(RobotPacingOption, EveryFieldIsRead) {
  ScratchDir dir;
  const robot_agent::RobotOptions o =
      load(dir, robot_yaml("{window_ms: 500, jitter_margin_ms: 4, controller_factor: 1.5}"));
  ASSERT_TRUE(o.dds.link_budget && o.dds.link_budget->pacing);
  EXPECT_EQ(o.dds.link_budget->pacing->window_ms, 500u);
  EXPECT_EQ(o.dds.link_budget->pacing->jitter_margin_ms, 4u);
  EXPECT_DOUBLE_EQ(o.dds.link_budget->pacing->controller_factor, 1.5);
  const auto fc = qos::make_flow_controller(*o.dds.link_budget);
  EXPECT_EQ(fc->max_bytes_per_period, static_cast<std::int32_t>(std::ceil(1.5 * 31250.0 * 0.5)));
  EXPECT_EQ(fc->period_ms, 500u);
}

TEST(RobotPacingOption, DatagramUnitShapesBelowTheWriterAtItsMtu) {
  ScratchDir dir;
  const robot_agent::RobotOptions def = load(dir, robot_yaml("true"));
  EXPECT_FALSE(def.dds.link_budget->pacing->shape_datagrams);  // whole samples unless asked
  const robot_agent::RobotOptions o = load(dir, robot_yaml("{unit: datagram}"));
  ASSERT_TRUE(o.dds.link_budget && o.dds.link_budget->pacing);
  EXPECT_TRUE(o.dds.link_budget->pacing->shape_datagrams);
  EXPECT_EQ(o.dds.link_budget->pacing->datagram_mtu_bytes, 1200u);
  // The shaper is the bound: the controller is only kept from holding samples back (4 budgets per window).
  EXPECT_EQ(qos::make_flow_controller(*o.dds.link_budget)->max_bytes_per_period,
            static_cast<std::int32_t>(std::ceil(4.0 * 31250.0)));
  const robot_agent::RobotOptions m = load(dir, robot_yaml("{unit: datagram, datagram_mtu_bytes: 900}"));
  EXPECT_EQ(m.dds.link_budget->pacing->datagram_mtu_bytes, 900u);
  EXPECT_FALSE(load(dir, robot_yaml("{unit: sample}")).dds.link_budget->pacing->shape_datagrams);
}

TEST(RobotPacingOption, BadValuesAreRefusedNamingTheFileAndTheField) {
  const struct {
    std::string pacing, field;
  } cases[] = {
      {"{window_ms: 0}", "dds.link_budget.pacing.window_ms"},
      {"{window_ms: 1.5}", "dds.link_budget.pacing.window_ms"},
      {"{window_ms: 100, jitter_margin_ms: 101}", "dds.link_budget.pacing.jitter_margin_ms"},
      {"{jitter_margin_ms: -1}", "dds.link_budget.pacing.jitter_margin_ms"},
      {"{controller_factor: 0.9}", "dds.link_budget.pacing.controller_factor"},
      {"{controller_factor: fast}", "dds.link_budget.pacing.controller_factor"},
      {"{windw_ms: 1000}", "dds.link_budget.pacing.windw_ms"},
      {"{unit: packet}", "dds.link_budget.pacing.unit"},
      {"{unit: datagram, datagram_mtu_bytes: 100}", "dds.link_budget.pacing.datagram_mtu_bytes"},
      {"maybe", "dds.link_budget.pacing"},
      {"[1000]", "dds.link_budget.pacing"},
  };
  for (const auto& c : cases) {
    const std::string e = error_of(robot_yaml(c.pacing));
    EXPECT_NE(e.find(c.field), std::string::npos) << c.pacing << " -> " << e;
    EXPECT_NE(e.find("robot.yaml"), std::string::npos) << c.pacing << " -> " << e;
  }
}

TEST(RobotPacingOption, RefusedForTheBaselinesWhoseChangeSetsNeedTheControllersOwnBudget) {
  const std::string e = error_of(robot_yaml("true", "og"));
  EXPECT_NE(e.find("dds.link_budget.pacing"), std::string::npos) << e;
  EXPECT_EQ(error_of(robot_yaml("false", "og")), "");
}

[[nodiscard]] std::string mission_yaml(const std::string& budget, const std::string& robot_budget = "") {
  return "mission: pacing\n"
         "dds: {domain_id: 144, transport: udp}\n"
         "link_budget: " +
         budget +
         "\n"
         "robots:\n"
         "  - id: 1\n"
         "    start_transform: [0, 0, 0, 0, 0, 0]\n" +
         (robot_budget.empty() ? "" : "    link_budget: " + robot_budget + "\n") +
         "    input: {kind: flight, world: 'procedural:seed=7', waypoints: [[0, 0, 0], [1, 0, 0]]}\n"
         "  - id: 2\n"
         "    start_transform: [1, 0, 0, 0, 0, 0]\n"
         "    input: {kind: flight, world: 'procedural:seed=7', waypoints: [[1, 0, 0], [2, 0, 0]]}\n";
}

/// Loads @p yaml as a mission, writes robot @p index's config as the runner does and loads that.
[[nodiscard]] robot_agent::RobotOptions robot_of_mission(const std::string& yaml, std::size_t index) {
  ScratchDir dir;
  write_file(dir / "mission.yaml", yaml);
  const mission::MissionOptions m = mission::load_mission(dir / "mission.yaml");
  write_file(dir / "robot.yaml", mission::robot_config_yaml(m, index));
  return robot_agent::load_robot_options(dir / "robot.yaml");
}

TEST(MissionPacingOption, TheRunnerPassesItIntoEachRobotsConfig) {
  const std::string yaml = mission_yaml(
      "{bytes_per_period: 3125, period_ms: 100, pacing: {window_ms: 800, jitter_margin_ms: 3, "
      "controller_factor: 1.25}}",
      "{bytes_per_period: 6250, period_ms: 100, pacing: true}");
  const robot_agent::RobotOptions shaped = robot_of_mission(
      mission_yaml(
          "{bytes_per_period: 3125, period_ms: 100, pacing: {unit: datagram, datagram_mtu_bytes: 1000}}"),
      1);
  ASSERT_TRUE(shaped.dds.link_budget && shaped.dds.link_budget->pacing);
  EXPECT_TRUE(shaped.dds.link_budget->pacing->shape_datagrams);
  EXPECT_EQ(shaped.dds.link_budget->pacing->datagram_mtu_bytes, 1000u);
  const robot_agent::RobotOptions r1 = robot_of_mission(yaml, 0);
  ASSERT_TRUE(r1.dds.link_budget && r1.dds.link_budget->pacing);
  EXPECT_EQ(r1.dds.link_budget->bytes_per_period, 6250u);  // the robot's own override
  EXPECT_EQ(r1.dds.link_budget->pacing->window_ms, 1000u);
  const robot_agent::RobotOptions r2 = robot_of_mission(yaml, 1);
  ASSERT_TRUE(r2.dds.link_budget && r2.dds.link_budget->pacing);
  EXPECT_EQ(r2.dds.link_budget->bytes_per_period, 3125u);
  EXPECT_EQ(r2.dds.link_budget->pacing->window_ms, 800u);
  EXPECT_EQ(r2.dds.link_budget->pacing->jitter_margin_ms, 3u);
  EXPECT_DOUBLE_EQ(r2.dds.link_budget->pacing->controller_factor, 1.25);
  // Without the key, no pacing reaches the robots.
  const robot_agent::RobotOptions plain =
      robot_of_mission(mission_yaml("{bytes_per_period: 3125, period_ms: 100}"), 1);
  ASSERT_TRUE(plain.dds.link_budget.has_value());
  EXPECT_FALSE(plain.dds.link_budget->pacing.has_value());
}

TEST(MissionPacingOption, BadValuesAreRefusedNamingTheFileAndTheField) {
  const struct {
    std::string budget, robot_budget, field;
  } cases[] = {
      {"{bytes_per_period: 3125, period_ms: 100, pacing: {window_ms: 5}}", "",
       "link_budget.pacing.window_ms"},
      {"{bytes_per_period: 3125, period_ms: 100, pacing: {controller_factor: 9}}", "",
       "link_budget.pacing.controller_factor"},
      {"{bytes_per_period: 3125, period_ms: 100, pacing: {speed: 1}}", "", "link_budget.pacing.speed"},
      {"{bytes_per_period: 3125, period_ms: 100}",
       "{bytes_per_period: 3125, period_ms: 100, pacing: yes please}", "robots[0].link_budget.pacing"},
  };
  for (const auto& c : cases) {
    ScratchDir dir;
    write_file(dir / "mission.yaml", mission_yaml(c.budget, c.robot_budget));
    std::string e;
    try {
      (void)mission::load_mission(dir / "mission.yaml");
    } catch (const io::ReadError& err) {
      e = err.what();
    }
    EXPECT_NE(e.find(c.field), std::string::npos) << c.budget << " -> " << e;
    EXPECT_NE(e.find("mission.yaml"), std::string::npos) << e;
  }
  ScratchDir dir;
  write_file(dir / "mission.yaml",
             "method: om\n" + mission_yaml("{bytes_per_period: 3125, period_ms: 100, pacing: true}"));
  EXPECT_THROW(
      {
        try {
          (void)mission::load_mission(dir / "mission.yaml");
        } catch (const io::ReadError& err) {
          EXPECT_NE(std::string(err.what()).find("link_budget.pacing"), std::string::npos) << err.what();
          throw;
        }
      },
      io::ReadError);
}

TEST(MissionLinkOptions, MtuAndTheOgDropQueueReachEachRobotsConfig) {
  const std::string yaml = "method: og\nbaseline: {resolution: 0.2, queue_limit_s: 0.5}\n" +
                           mission_yaml("{bytes_per_period: 3125, period_ms: 100, mtu_bytes: 1500}", "none");
  const robot_agent::RobotOptions limited = robot_of_mission(yaml, 1);
  ASSERT_TRUE(limited.dds.link_budget.has_value());
  EXPECT_EQ(limited.dds.link_budget->mtu_bytes, 1500u);
  EXPECT_DOUBLE_EQ(limited.baseline.queue_limit_s, 0.5);
  EXPECT_DOUBLE_EQ(limited.baseline.resolution, 0.2);
  // Robot 1 has no budget (link_budget: none): nothing to drop beyond, so no queue limit either.
  const robot_agent::RobotOptions unlimited = robot_of_mission(yaml, 0);
  EXPECT_FALSE(unlimited.dds.link_budget.has_value());
  EXPECT_DOUBLE_EQ(unlimited.baseline.queue_limit_s, 0.0);
}

TEST(MissionSeed, VariesEveryRobotsNoiseAndEmSeedsAndDefaultsToTheIdPlusOne) {
  const std::string plain = mission_yaml("{bytes_per_period: 3125, period_ms: 100}");
  for (std::size_t i : {0u, 1u}) {
    const robot_agent::RobotOptions r = robot_of_mission(plain, i);
    EXPECT_EQ(r.camera.seed, i + 2);  // ids 1 and 2
    EXPECT_EQ(r.em_seed, i + 2);
    const robot_agent::RobotOptions s = robot_of_mission("seed: 7\n" + plain, i);
    EXPECT_EQ(s.camera.seed, 7000 + i + 2);
    EXPECT_EQ(s.em_seed, 7000 + i + 2);
  }
  // A robot config without gmm.seed: its id + 1, as before the key existed.
  ScratchDir dir;
  EXPECT_EQ(load(dir, robot_yaml("")).em_seed, 2u);
}

TEST(MissionLinkOptions, BadValuesAreRefusedNamingTheField) {
  const struct {
    std::string yaml, field;
  } cases[] = {
      {mission_yaml("{bytes_per_period: 3125, period_ms: 100, mtu_bytes: 100}"), "link_budget.mtu_bytes"},
      {"method: om\nbaseline: {queue_limit_s: 0.5}\n" +
           mission_yaml("{bytes_per_period: 3125, period_ms: 100}"),
       "baseline.queue_limit_s"},
      {"method: og\nbaseline: {queue_limit_s: -1}\n" +
           mission_yaml("{bytes_per_period: 3125, period_ms: 100}"),
       "baseline.queue_limit_s"},
  };
  for (const auto& c : cases) {
    ScratchDir dir;
    write_file(dir / "mission.yaml", c.yaml);
    std::string e;
    try {
      (void)mission::load_mission(dir / "mission.yaml");
    } catch (const io::ReadError& err) {
      e = err.what();
    }
    EXPECT_NE(e.find(c.field), std::string::npos) << c.yaml << " -> " << e;
  }
  // A robot config: og only, and only with a budget.
  EXPECT_NE(error_of(robot_yaml("") + "baseline: {queue_limit_s: 0.5}\n").find("baseline.queue_limit_s"),
            std::string::npos);
}

}  // namespace
}  // namespace speleo::test
