#include "speleo/sim/flight.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "speleo/io/png_depth.hpp"
#include "speleo/io/read_error.hpp"
#include "speleo/sim/primitives.hpp"
#include "test_env.hpp"

namespace speleo::sim {
namespace {

double yaw_of(const geometry::Pose& p) {
  return std::atan2(p.rotation()(1, 0), p.rotation()(0, 0));
}
double wrap(double a) {
  return std::remainder(a, 2.0 * std::numbers::pi);
}

/// Finite-difference speeds between consecutive samples must stay within the limits.
void expect_within_limits(const std::vector<StampedPose>& traj, const FlightLimits& limits, double vxy_cap) {
  ASSERT_GE(traj.size(), 2u);
  for (std::size_t i = 1; i < traj.size(); ++i) {
    const double dt = traj[i].timestamp - traj[i - 1].timestamp;
    ASSERT_GT(dt, 0.0);
    const Eigen::Vector3d d = traj[i].pose.translation() - traj[i - 1].pose.translation();
    EXPECT_LE(d.head<2>().norm() / dt, vxy_cap + 1e-6) << "sample " << i;
    EXPECT_LE(std::abs(d.z()) / dt, limits.max_speed_z + 1e-6) << "sample " << i;
    EXPECT_LE(std::abs(wrap(yaw_of(traj[i].pose) - yaw_of(traj[i - 1].pose))) / dt,
              limits.max_yaw_rate + 1e-6)
        << "sample " << i;
  }
}

TEST(Flight, LegsRespectThePapersLimits) {
  FlightPlan plan;
  plan.waypoints = {{{0, 0, 1}, 0.0, false},
                    {{20, 0, 1}, 0.0, false},
                    {{20, 0, 3}, 0.0, false},
                    {{20, 1, 3}, 3.0, false},
                    {{30, 1, 3}, std::nullopt, true}};
  const auto traj = plan_trajectory(plan, 20.0);
  expect_within_limits(traj, plan.limits, plan.limits.max_speed_xy);
  // Leg times: 20 m at 2 m/s = 10 s; 2 m up at 0.25 m/s = 8 s; 3 rad at 0.5 rad/s = 6 s (1 m at 2 m/s
  // would be 0.5 s); 10 m toward unknown space at 1 m/s = 10 s (yaw 3 -> 0 rad: 6 s, within).
  EXPECT_NEAR(traj.back().timestamp, 10.0 + 8.0 + 6.0 + 10.0, 1e-9);
  EXPECT_NEAR((traj.back().pose.translation() - Eigen::Vector3d(30, 1, 3)).norm(), 0.0, 1e-9);
  // The leg toward unknown space flies at 1 m/s.
  for (const auto& s : traj) {
    if (s.timestamp > 24.5 && s.timestamp < 33.5) {
      EXPECT_NEAR(s.pose.translation().x(), 20.0 + (s.timestamp - 24.0), 1e-6);
    }
  }
  // Samples at the rate, from the start time.
  const auto shifted = plan_trajectory(plan, 20.0, 100.0);
  EXPECT_DOUBLE_EQ(shifted.front().timestamp, 100.0);
  EXPECT_NEAR(shifted[1].timestamp - shifted[0].timestamp, 0.05, 1e-12);
}

TEST(Flight, YawDefaultsToTheDirectionOfTravelAndTurnsTheShortWay) {
  FlightPlan plan;
  plan.waypoints = {{{0, 0, 0}, std::nullopt, false},
                    {{0, 10, 0}, std::nullopt, false},
                    {{0, 10, 0}, -3.0, false},
                    {{0, 10, 0}, 3.0, false}};
  const auto traj = plan_trajectory(plan, 10.0);
  EXPECT_NEAR(yaw_of(traj.front().pose), std::numbers::pi / 2, 1e-9);
  expect_within_limits(traj, plan.limits, plan.limits.max_speed_xy);
  // pi/2 -> -3 is 1.71 rad the short way (through pi), 3.42 s; -3 -> 3 is 0.28 rad through pi, 0.57 s.
  const double t_move = 5.0;
  const double t_turn1 = std::abs(wrap(-3.0 - std::numbers::pi / 2)) / 0.5;
  const double t_turn2 = std::abs(wrap(3.0 - -3.0)) / 0.5;
  EXPECT_NEAR(traj.back().timestamp, t_move + t_turn1 + t_turn2, 1e-9);
}

TEST(Flight, LimitsAboveThePapersAreRejected) {
  FlightPlan plan;
  plan.waypoints = {{{0, 0, 0}, 0.0, false}, {{1, 0, 0}, 0.0, false}};
  plan.limits.max_speed_xy = 2.5;
  EXPECT_THROW((void)plan_trajectory(plan, 10.0), std::invalid_argument);
  plan.limits = FlightLimits{};
  EXPECT_THROW((void)plan_trajectory(plan, 0.0), std::invalid_argument);
  plan.waypoints.clear();
  EXPECT_THROW((void)plan_trajectory(plan, 10.0), std::invalid_argument);
}

TEST(Flight, ReadsWaypointYaml) {
  test::ScratchDir dir;
  test::write_file(dir / "wp.yaml", R"(# a flight
limits:
  max_speed_xy: 1.5
  max_speed_z: 0.2
camera_pitch: 0.1
waypoints:
  - [0, 0, 1]
  - [5, 0, 1, 0.5]
  - {x: 5, y: 3, z: 2, unknown: true}
)");
  const FlightPlan plan = read_flight_plan(dir / "wp.yaml");
  ASSERT_EQ(plan.waypoints.size(), 3u);
  EXPECT_EQ(plan.limits.max_speed_xy, 1.5);
  EXPECT_EQ(plan.limits.max_speed_z, 0.2);
  EXPECT_EQ(plan.limits.max_yaw_rate, 0.5);
  EXPECT_EQ(plan.camera_pitch, 0.1);
  EXPECT_FALSE(plan.waypoints[0].yaw.has_value());
  EXPECT_EQ(*plan.waypoints[1].yaw, 0.5);
  EXPECT_TRUE(plan.waypoints[2].toward_unknown);
  EXPECT_EQ(plan.waypoints[2].position, Eigen::Vector3d(5, 3, 2));
}

TEST(Flight, BadWaypointFilesNameTheField) {
  test::ScratchDir dir;
  auto error_of = [&](const std::string& text) {
    test::write_file(dir / "bad.yaml", text);
    try {
      (void)read_flight_plan(dir / "bad.yaml");
    } catch (const io::ReadError& e) {
      EXPECT_NE(std::string(e.what()).find((dir / "bad.yaml").string()), std::string::npos);
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(error_of("waypoints:\n  - [0, 0]\n").find("waypoints[0]: expected 3 or 4 numbers"),
            std::string::npos);
  EXPECT_NE(error_of("waypoints:\n  - [0, 0, 0]\n  - [1, x, 0]\n").find("waypoints[1]"), std::string::npos);
  EXPECT_NE(error_of("limits: {max_speed_xy: 3}\nwaypoints: [[0,0,0]]\n").find("max_speed_xy"),
            std::string::npos);
  EXPECT_NE(error_of("limits: {warp: 3}\nwaypoints: [[0,0,0]]\n").find("limits/warp"), std::string::npos);
  EXPECT_NE(error_of("waypoints: []\n").find("waypoints"), std::string::npos);
  EXPECT_NE(error_of("waypoints: [[0, 0, 0]\n").find("YAML"), std::string::npos);
  EXPECT_NE(error_of("waypoints:\n  - {x: 1, y: 2}\n").find("waypoints[0]/z: missing"), std::string::npos);
}

TEST(Flight, RecordsATumDatasetThatReadsBack) {
  test::ScratchDir dir;
  const RayScene scene(make_box({20, 20, 20}));
  DepthCameraOptions options;
  options.intrinsics = sensors::CameraIntrinsics::kinect().decimated(4);
  options.intrinsics.max_range = 12.0;
  const DepthCamera camera(scene, options);
  FlightPlan plan;
  plan.waypoints = {{{-2, 0, 0}, 0.0, false}, {{2, 0, 0}, 0.0, false}};
  const auto traj = plan_trajectory(plan, 2.0, 1000.0);
  ASSERT_EQ(traj.size(), 5u);  // 4 m at 2 m/s = 2 s at 2 Hz
  RecordOptions ro;
  ro.world_spec = "box";
  record_dataset(dir / "ds", camera, traj, ro);
  EXPECT_THROW(record_dataset(dir / "ds", camera, traj, ro), std::runtime_error);  // exists
  const TumDataset ds = read_tum_dataset(dir / "ds");
  ASSERT_EQ(ds.frames.size(), 5u);
  EXPECT_EQ(ds.depth_scale, 5000.0);
  EXPECT_EQ(ds.intrinsics.width, options.intrinsics.width);
  EXPECT_DOUBLE_EQ(ds.intrinsics.fx, options.intrinsics.fx);
  EXPECT_DOUBLE_EQ(ds.intrinsics.max_range, 12.0);
  for (std::size_t i = 0; i < ds.frames.size(); ++i) {
    EXPECT_NEAR(ds.frames[i].timestamp, 1000.0 + 0.5 * static_cast<double>(i), 1e-6);
    ASSERT_TRUE(ds.frames[i].pose.has_value());
    // groundtruth.txt holds the optical frame.
    const geometry::Pose expected = DepthCamera::optical_pose(traj[i].pose);
    EXPECT_LT(ds.frames[i].pose->distance_to(expected), 1e-5);
    EXPECT_LT(ds.frames[i].pose->angle_to(expected), 1e-5);
    // Centre pixel sees the wall at x = 10 from x = -2 + i.
    const sensors::DepthImage img = ds.load_depth(i);
    const int cu = static_cast<int>(std::round(ds.intrinsics.cx)),
              cv = static_cast<int>(std::round(ds.intrinsics.cy));
    EXPECT_NEAR(img.at(cu, cv), 10.0 - (-2.0 + static_cast<double>(i)), 0.5 / 5000.0 + 1e-6);
  }
  // A failed recording leaves nothing behind.
  EXPECT_THROW(record_dataset(dir / "missing_parent" / "ds", camera, traj, ro), std::runtime_error);
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++entries;
  EXPECT_EQ(entries, 1u);
}

TEST(TumDataset, ReadsRecordedLayoutWithGivenIntrinsicsAndAssociatesByTime) {
  test::ScratchDir dir;
  std::filesystem::create_directories(dir.path() / "depth");
  sensors::DepthImage img{4, 3, std::vector<float>(12, 1.0f)};
  io::write_depth_png(dir / "depth/1.000000.png", img, 5000.0);
  io::write_depth_png(dir / "depth/2.000000.png", img, 5000.0);
  test::write_file(dir / "depth.txt",
                   "# depth maps\n1.000000 depth/1.000000.png\n2.000000 depth/2.000000.png\n");
  test::write_file(dir / "groundtruth.txt", "# gt\n0.995 1 2 3 0 0 0 1\n1.5 0 0 0 0 0 0 1\n");
  EXPECT_THROW((void)read_tum_dataset(dir.path()), io::ReadError);  // no camera.yaml, no intrinsics
  TumReadOptions o;
  o.intrinsics = sensors::CameraIntrinsics{2, 2, 1.5, 1, 4, 3, 0.1, 10};
  const TumDataset ds = read_tum_dataset(dir.path(), o);
  ASSERT_EQ(ds.frames.size(), 2u);
  ASSERT_TRUE(ds.frames[0].pose.has_value());
  EXPECT_EQ(ds.frames[0].pose->translation(), Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(ds.frames[1].pose.has_value());  // nearest ground truth is 0.5 s away
  EXPECT_NEAR(ds.load_depth(1).at(3, 2), 1.0, 1e-6);
  test::write_file(dir / "groundtruth.txt", "1.0 1 2 3 0 0 1\n");
  try {
    (void)read_tum_dataset(dir.path(), o);
    ADD_FAILURE() << "no error";
  } catch (const io::ReadError& e) {
    EXPECT_NE(std::string(e.what()).find("groundtruth.txt: line 1: expected 8 numbers"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace speleo::sim
