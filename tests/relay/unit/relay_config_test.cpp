/// @file relay_config_test.cpp
/// @brief The `relay:` section: defaults from the paper, and bad input rejected naming the field.

#include <gtest/gtest.h>

#include "speleo/io/read_error.hpp"
#include "speleo/relay/relay_config.hpp"

namespace speleo::relay {
namespace {

std::string error_of(const std::string& yaml) {
  try {
    (void)parse_relay_config(yaml, "mission.yaml");
  } catch (const io::ReadError& e) {
    return e.what();
  }
  return "";
}

TEST(RelayConfig, DefaultsAreThePapers) {
  const RelayConfig c = parse_relay_config("mission: x\n", "m.yaml");
  ASSERT_EQ(c.hops.size(), 2u);
  EXPECT_EQ(c.hops[0].name, "surface_orbiter");
  EXPECT_DOUBLE_EQ(c.hops[0].rate_bps, 521e3);
  ASSERT_EQ(c.hops[0].contacts.windows.size(), 1u);
  EXPECT_DOUBLE_EQ(c.hops[0].contacts.windows[0].end_s - c.hops[0].contacts.windows[0].start_s, 480.0);
  EXPECT_DOUBLE_EQ(c.hops[1].rate_bps, 256e3);
  EXPECT_DOUBLE_EQ(c.hops[1].delay_s, 180.0);
  const RelayConfig cave = parse_relay_config("relay: {with_cave: true}\n", "m.yaml");
  ASSERT_EQ(cave.hops.size(), 3u);
  EXPECT_DOUBLE_EQ(cave.hops[0].rate_bps, 250e3);
}

TEST(RelayConfig, ReadsHopsClassesAndLoad) {
  const RelayConfig c = parse_relay_config(R"(
relay:
  time_scale: 20
  hops:
    - {name: a, rate_bps: 1000, delay_s: 2, framing: none, contacts: {period_s: 100, windows: [[0, 10], [50, 60]]}}
    - {name: b, rate_bps: 2000, framing: {max_payload_bytes: 100, header_bytes: 7}, loss: 0.1, seed: 9}
  classes:
    odometry: {priority: 5, deadline_s: 30, supersede: true}
  load:
    - {class: odometry, robot_id: 2, start_s: 1, every_s: 2, count: 3, bytes: 52, deadline_s: 40}
)",
                                           "m.yaml");
  ASSERT_EQ(c.hops.size(), 2u);
  EXPECT_EQ(c.hops[0].contacts.windows.size(), 2u);
  EXPECT_EQ(c.hops[1].framing.header_bytes, 7u);
  EXPECT_DOUBLE_EQ(c.hops[1].loss, 0.1);
  EXPECT_EQ(c.of(DataClass::kOdometry).priority, 5u);
  EXPECT_TRUE(c.of(DataClass::kOdometry).supersede);
  ASSERT_EQ(c.load.size(), 1u);
  EXPECT_EQ(*c.load[0].deadline_s, 40.0);
  EXPECT_DOUBLE_EQ(c.time_scale, 20.0);
}

TEST(RelayConfig, BadInputNamesTheField) {
  const std::string hop = "relay:\n  hops:\n    - {name: a, rate_bps: ";
  auto e = error_of(hop + "-5}\n");
  EXPECT_NE(e.find("mission.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("relay.hops[0].rate_bps"), std::string::npos) << e;
  e = error_of(hop + "100, contacts: {windows: [[10, 5]]}}\n");
  EXPECT_NE(e.find("relay.hops[0].contacts.windows[0]"), std::string::npos) << e;
  EXPECT_NE(e.find("ends before it starts"), std::string::npos) << e;
  e = error_of("relay:\n  classes:\n    keyframe: {deadline_s: -3}\n");
  EXPECT_NE(e.find("relay.classes.keyframe.deadline_s"), std::string::npos) << e;
  EXPECT_NE(e.find("deadline in the past"), std::string::npos) << e;
  e = error_of("relay:\n  load:\n    - {class: odometry, start_s: 10, deadline_s: 5, bytes: 10}\n");
  EXPECT_NE(e.find("relay.load[0].deadline_s"), std::string::npos) << e;
  EXPECT_NE(e.find("deadline in the past"), std::string::npos) << e;
  e = error_of("relay:\n  classes:\n    telemetry: {priority: 1}\n");
  EXPECT_NE(e.find("relay.classes.telemetry"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown data class"), std::string::npos) << e;
  e = error_of("relay:\n  load:\n    - {class: video, bytes: 10}\n");
  EXPECT_NE(e.find("relay.load[0].class"), std::string::npos) << e;
  e = error_of("relay:\n  hops:\n    - {name: a, rate_bps: 10, speed: 3}\n");
  EXPECT_NE(e.find("relay.hops[0].speed"), std::string::npos) << e;
  e = error_of(hop + "100, loss: 1.5}\n");
  EXPECT_NE(e.find("relay.hops[0].loss"), std::string::npos) << e;
  e = error_of("relay:\n  load:\n    - {class: keyframe, bytes: 100}\n");
  EXPECT_NE(e.find("relay.load[0].bytes"), std::string::npos) << e;
  e = error_of(hop + "100}\n    - {name: a, rate_bps: 100}\n");
  EXPECT_NE(e.find("relay.hops[1].name"), std::string::npos) << e;
}

}  // namespace
}  // namespace speleo::relay
