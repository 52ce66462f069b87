/// @file planner_yaml_test.cpp
/// @brief The `planner:` section reader (speleo/planning/planner_yaml.hpp): every field reaches the option it
/// names, bad values are refused naming the file and the field, and whatever the reader accepts the core
/// accepts too (ExplorerOptions::validate and the Explorer's constructor are the oracle).

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>
#include <string>

#include "speleo/planning/explorer.hpp"
#include "speleo/planning/planner_yaml.hpp"

namespace speleo::planning {
namespace {

const char* const kFile = "team/robot-2.yaml";

[[nodiscard]] PlannerConfig read(const std::string& planner_yaml) {
  const YAML::Node root = YAML::Load("planner: " + planner_yaml);
  return read_planner_config(io::yaml::Fields(kFile, root["planner"], "planner"));
}

/// The message of the ReadError that reading @p planner_yaml throws ("" when it reads fine).
[[nodiscard]] std::string error_of(const std::string& planner_yaml) {
  try {
    (void)read(planner_yaml);
  } catch (const io::ReadError& e) {
    EXPECT_EQ(e.file(), kFile);
    return e.what();
  }
  return "";
}

TEST(PlannerYaml, AbsentSectionGivesTheDefaults) {
  const PlannerConfig c = read_planner_config(io::yaml::Fields(kFile, YAML::Node(), "planner"));
  const ExplorerOptions d;
  EXPECT_EQ(c.explorer.planner.budget, d.planner.budget);
  EXPECT_EQ(c.explorer.inter_robot.avoid_lower_ranked, d.inter_robot.avoid_lower_ranked);
  EXPECT_EQ(c.explorer.stop_without_plan, d.stop_without_plan);
  EXPECT_EQ(c.explorer.known_vertical_motion, d.known_vertical_motion);
  EXPECT_EQ(c.explorer.planner.library.speeds_z, d.planner.library.speeds_z);
  EXPECT_EQ(c.explorer.planner.library.timing.duration, d.planner.library.timing.duration);
  EXPECT_EQ(c.explorer.planner.information.sigma, d.planner.information.sigma);
  EXPECT_EQ(c.seed, PlannerConfig{}.seed);
  EXPECT_NO_THROW(c.explorer.validate());
}

TEST(PlannerYaml, EveryFieldReachesItsOption) {
  const PlannerConfig c = read(R"({
    budget: 77, horizon: 9.0, exploration: 1.5, rollout: false, replan_period: 0.5, priority: -3,
    robot_radius: 0.35, robot_height: 0.7, activation_radius: 9.5, max_cylinders: 5, collision_radius: 0.6,
    unknown: occupied, sensor_range: 4.5, beam_stride: 16, speeds_xy: [0, 0.5, 1.5],
    limits: {max_speed_xy: 1.8, max_speed_unknown: 0.9, max_speed_z: 0.3, max_yaw_rate: 0.6,
             max_acceleration: 1.5, max_yaw_acceleration: 0.8},
    seed: 42, lead_s: 0.2, stagger: false, avoid_lower_ranked: false, stop_without_plan: false,
    known_vertical_motion: false, headings: [0.0, 1.5707963], speeds_z: [-0.3, 0.3], yaw_rates: [0.6],
    unknown_lookahead: 3.5, timing: {duration: 3.0, sample_dt: 0.05, min_ramp: 0.4},
    information: {sigma: 0.1, truncation_sigmas: 0, clamped_cells_known: false, redundant_fraction: 2.0,
                  view_dt: 0.5}})");
  const ExplorerOptions& e = c.explorer;
  const PlannerOptions& p = e.planner;
  EXPECT_EQ(p.budget, 77u);
  EXPECT_DOUBLE_EQ(p.horizon, 9.0);
  EXPECT_DOUBLE_EQ(p.exploration, 1.5);
  EXPECT_FALSE(p.rollout);
  EXPECT_DOUBLE_EQ(p.replan_period, 0.5);
  EXPECT_EQ(e.rank.priority, -3);
  EXPECT_DOUBLE_EQ(e.inter_robot.robot_radius, 0.35);
  EXPECT_DOUBLE_EQ(e.inter_robot.robot_height, 0.7);
  EXPECT_DOUBLE_EQ(e.inter_robot.activation_radius, 9.5);
  EXPECT_EQ(e.inter_robot.max_cylinders, 5u);
  EXPECT_DOUBLE_EQ(p.collision.radius, 0.6);
  EXPECT_EQ(p.collision.unknown, UnknownPolicy::occupied);
  EXPECT_DOUBLE_EQ(p.sensor.max_range, 4.5);
  EXPECT_EQ(p.sensor.beam_stride, 16);
  EXPECT_EQ(p.library.speeds_xy, (std::vector<double>{0.0, 0.5, 1.5}));
  EXPECT_DOUBLE_EQ(p.limits.max_speed_xy, 1.8);
  EXPECT_DOUBLE_EQ(p.limits.max_speed_unknown, 0.9);
  EXPECT_DOUBLE_EQ(p.limits.max_speed_z, 0.3);
  EXPECT_DOUBLE_EQ(p.limits.max_yaw_rate, 0.6);
  EXPECT_DOUBLE_EQ(p.limits.max_acceleration, 1.5);
  EXPECT_DOUBLE_EQ(p.limits.max_yaw_acceleration, 0.8);
  EXPECT_EQ(c.seed, 42u);
  EXPECT_DOUBLE_EQ(c.lead_s, 0.2);
  EXPECT_FALSE(c.stagger);
  EXPECT_TRUE(read("{}").stagger);  // the default
  EXPECT_FALSE(e.inter_robot.avoid_lower_ranked);
  EXPECT_FALSE(e.stop_without_plan);
  EXPECT_FALSE(e.known_vertical_motion);
  EXPECT_EQ(p.library.headings, (std::vector<double>{0.0, 1.5707963}));
  EXPECT_EQ(p.library.speeds_z, (std::vector<double>{-0.3, 0.3}));
  EXPECT_EQ(p.library.yaw_rates, (std::vector<double>{0.6}));
  EXPECT_DOUBLE_EQ(p.library.unknown_lookahead, 3.5);
  EXPECT_DOUBLE_EQ(p.library.timing.duration, 3.0);
  EXPECT_DOUBLE_EQ(p.library.timing.sample_dt, 0.05);
  EXPECT_DOUBLE_EQ(p.library.timing.min_ramp, 0.4);
  EXPECT_DOUBLE_EQ(p.information.sigma, 0.1);
  EXPECT_DOUBLE_EQ(p.information.truncation_sigmas, 0.0);
  EXPECT_FALSE(p.information.clamped_cells_known);
  EXPECT_DOUBLE_EQ(p.information.redundant_fraction, 2.0);
  EXPECT_DOUBLE_EQ(p.information.view_dt, 0.5);
  // The library the planner builds from it: 3 speeds x 2 headings (one zero-speed set) x 2 x 1.
  const MctsPlanner planner(p);
  EXPECT_EQ(planner.library().size(), (1u + 2u * 2u) * 2u * 1u);
  EXPECT_EQ(p.depth(), 3);
}

struct BadField {
  const char* yaml;
  const char* field;  ///< the dotted field the message must name
};

TEST(PlannerYaml, BadValuesAreRefusedNamingTheFileAndTheField) {
  const BadField cases[] = {
      {"{avoid_lower_ranked: maybe}", "planner.avoid_lower_ranked"},
      {"{avoid_lower_ranked: [true]}", "planner.avoid_lower_ranked"},
      {"{stop_without_plan: 2}", "planner.stop_without_plan"},
      {"{known_vertical_motion: yesplease}", "planner.known_vertical_motion"},
      {"{budget: 0}", "planner.budget"},
      {"{budget: 1.5}", "planner.budget"},
      {"{horizon: 1.0}", "planner.horizon"},  // shorter than the 2 s primitive
      {"{horizon: 5.0, timing: {duration: 6.0}}", "planner.horizon"},
      {"{replan_period: 3.0}", "planner.replan_period"},  // longer than the 2 s primitive
      {"{exploration: -1}", "planner.exploration"},
      {"{rollout: often}", "planner.rollout"},
      {"{priority: 5000}", "planner.priority"},
      {"{robot_radius: 0}", "planner.robot_radius"},
      {"{max_cylinders: 0}", "planner.max_cylinders"},
      {"{unknown: maybe}", "planner.unknown"},
      {"{sensor_range: .nan}", "planner.sensor_range"},
      {"{beam_stride: 0}", "planner.beam_stride"},
      {"{beam_stride: 241}", "planner.beam_stride"},  // beyond the 240-pixel image height
      {"{speeds_xy: []}", "planner.speeds_xy"},
      {"{speeds_xy: [0, -1]}", "planner.speeds_xy[1]"},
      {"{speeds_xy: [0, 2.5]}", "planner.speeds_xy[1]"},
      {"{speeds_xy: [0, 1.9], limits: {max_speed_xy: 1.5, max_speed_unknown: 1.0}}", "planner.speeds_xy[1]"},
      {"{headings: [0, 13.0]}", "planner.headings[1]"},
      {"{headings: 0.5}", "planner.headings"},
      {"{speeds_z: [0.26]}", "planner.speeds_z[0]"},
      {"{speeds_z: [0.1, 0.3], limits: {max_speed_z: 0.2}}", "planner.speeds_z[1]"},
      {"{yaw_rates: [0, -0.6]}", "planner.yaw_rates[1]"},
      {"{yaw_rates: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]}", "planner.yaw_rates"},
      {"{unknown_lookahead: 0}", "planner.unknown_lookahead"},
      {"{timing: {duration: 0}}", "planner.timing.duration"},
      {"{timing: {sample_dt: 3.0}}", "planner.timing.sample_dt"},  // beyond the 2 s duration
      {"{timing: {min_ramp: -0.1}}", "planner.timing.min_ramp"},
      {"{timing: {dt: 0.1}}", "planner.timing.dt"},
      {"{timing: 2.0}", "planner.timing"},
      {"{information: {sigma: 0}}", "planner.information.sigma"},
      {"{information: {truncation_sigmas: abc}}", "planner.information.truncation_sigmas"},
      {"{information: {clamped_cells_known: 3}}", "planner.information.clamped_cells_known"},
      {"{information: {redundant_fraction: -0.5}}", "planner.information.redundant_fraction"},
      {"{information: {view_dt: 0}}", "planner.information.view_dt"},
      {"{information: {beams: 3}}", "planner.information.beams"},
      {"{limits: {max_speed_xy: 1.0, max_speed_unknown: 1.5}}", "planner.limits.max_speed_unknown"},
      {"{lead_s: 0.95}", "planner.lead_s"},                          // must leave 10 % of the 1 s period
      {"{stop_without_plans: true}", "planner.stop_without_plans"},  // misspelt: not ignored
  };
  for (const BadField& c : cases) {
    const std::string message = error_of(c.yaml);
    const std::string want = std::string(kFile) + ": " + c.field + ": ";
    EXPECT_EQ(message.rfind(want, 0), 0u)
        << c.yaml << "\n  got: '" << message << "'\n  want prefix: " << want;
  }
}

/// A value of one of the fields, drawn from a range wider than what the reader accepts.
[[nodiscard]] std::string random_planner(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto num = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
  auto maybe = [&] { return u(rng) < 0.5; };
  std::ostringstream y;
  y.precision(6);
  y << "{";
  if (maybe()) y << "budget: " << static_cast<int>(num(-5, 300)) << ", ";
  if (maybe()) y << "horizon: " << num(0.0, 12.0) << ", ";
  if (maybe()) y << "replan_period: " << num(0.0, 4.0) << ", ";
  if (maybe()) y << "lead_s: " << num(0.0, 1.5) << ", ";
  if (maybe()) y << "robot_radius: " << num(-0.2, 1.0) << ", ";
  if (maybe()) y << "avoid_lower_ranked: " << (maybe() ? "true" : "false") << ", ";
  if (maybe()) y << "stop_without_plan: " << (maybe() ? "true" : "false") << ", ";
  if (maybe()) y << "speeds_xy: [0, " << num(-0.5, 3.0) << "], ";
  if (maybe()) y << "speeds_z: [" << num(-0.4, 0.4) << "], ";
  if (maybe()) y << "yaw_rates: [" << num(-0.8, 0.8) << ", 0], ";
  if (maybe()) y << "headings: [" << num(-15.0, 15.0) << "], ";
  if (maybe()) y << "beam_stride: " << static_cast<int>(num(-10, 400)) << ", ";
  if (maybe()) y << "unknown_lookahead: " << num(-1.0, 5.0) << ", ";
  if (maybe()) {
    y << "timing: {duration: " << num(0.0, 4.0) << ", sample_dt: " << num(0.0, 0.5)
      << ", min_ramp: " << num(0.0, 1.0) << "}, ";
  }
  if (maybe()) {
    y << "information: {sigma: " << num(-0.05, 0.2) << ", truncation_sigmas: " << num(-2.0, 5.0)
      << ", redundant_fraction: " << num(-0.5, 2.0) << ", view_dt: " << num(-0.5, 2.0) << "}, ";
  }
  if (maybe()) {
    y << "limits: {max_speed_xy: " << num(0.0, 3.0) << ", max_speed_unknown: " << num(0.0, 2.0)
      << ", max_speed_z: " << num(0.0, 0.5) << ", max_yaw_rate: " << num(0.0, 1.0) << "}, ";
  }
  y << "seed: 3}";
  return y.str();
}

TEST(PlannerYaml, WhatTheReaderAcceptsTheExplorerAccepts) {
  std::mt19937_64 rng(8);
  int accepted = 0, refused = 0;
  for (int i = 0; i < 2000; ++i) {
    const std::string yaml = random_planner(rng);
    PlannerConfig c;
    try {
      c = read(yaml);
    } catch (const io::ReadError& e) {
      // Refusals name a field of the section, never only the section (the field checks come first).
      EXPECT_EQ(std::string(e.what()).rfind(std::string(kFile) + ": planner.", 0), 0u) << yaml << "\n"
                                                                                       << e.what();
      ++refused;
      continue;
    }
    ++accepted;
    EXPECT_NO_THROW(c.explorer.validate()) << yaml;
    EXPECT_NO_THROW(Explorer(FlatState{}, c.explorer)) << yaml;
  }
  // Both outcomes are exercised (otherwise the property says nothing).
  EXPECT_GT(accepted, 100);
  EXPECT_GT(refused, 100);
}

}  // namespace
}  // namespace speleo::planning
