#include "speleo/sim/depth_camera.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <optional>
#include <random>

#include "brute_force_ray.hpp"
#include "speleo/sim/mesh_loader.hpp"
#include "speleo/sim/primitives.hpp"
#include "speleo/sim/procedural_cave.hpp"
#include "test_env.hpp"

namespace speleo::sim {
namespace {

using oracle::brute_force;

using geometry::Pose;

/// Checks @p samples random pixels of a noise-free frame against the brute-force oracle.
void check_against_oracle(const TriangleMesh& mesh, const Pose& body, int samples) {
  const RayScene scene(mesh);
  DepthCameraOptions options;
  options.intrinsics.max_range = 30.0;
  const DepthCamera camera(scene, options);
  const sensors::DepthImage image = camera.render(body);
  const sensors::CameraIntrinsics& k = options.intrinsics;
  const Pose optical = DepthCamera::optical_pose(body);
  std::mt19937 rng(42);
  int compared = 0;
  for (int s = 0; s < samples; ++s) {
    const int u = static_cast<int>(rng() % static_cast<unsigned>(k.width));
    const int v = static_cast<int>(rng() % static_cast<unsigned>(k.height));
    // Optical-frame direction with z = 1, so the ray parameter is the depth.
    const Eigen::Vector3d d_opt((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
    const auto t = brute_force(mesh, optical.translation(), optical.rotation() * d_opt);
    const float z = image.at(u, v);
    if (!t || *t > k.max_range || *t < k.min_range) {
      EXPECT_EQ(z, 0.0f) << "pixel " << u << "," << v;
      continue;
    }
    EXPECT_NEAR(z, *t, 1e-3) << "pixel " << u << "," << v;
    ++compared;
  }
  EXPECT_GT(compared, samples / 2);
}

TEST(DepthCamera, AgreesWithBruteForceOnCaveStraight) {
  SPELEO_REQUIRE_DATA(path, "caves/subt_cave_straight/cave_straight.dae");
  const TriangleMesh mesh = load_mesh(path);
  check_against_oracle(mesh, Pose::from_xyz_rpy(-8.0, 0.3, 1.6, 0.05, 0.1, 0.2), 300);
  check_against_oracle(mesh, Pose::from_xyz_rpy(5.0, -1.0, 1.0, 0.0, -0.3, 2.8), 300);
}

TEST(DepthCamera, AgreesWithBruteForceInTheProceduralCave) {
  ProceduralCaveOptions o;
  o.length_m = 60;
  o.branches = 1;
  o.chambers = 1;
  const World w = generate_cave(o);
  const Eigen::Vector3d p = w.interior_points[4];
  check_against_oracle(w.mesh, Pose::from_xyz_rpy(p.x(), p.y(), p.z(), 0.0, 0.2, -0.4), 300);
}

/// A closed room: walls 10 m from the centre, with the camera at the origin.
TriangleMesh room() {
  return make_box({20.0, 20.0, 20.0});
}

TEST(DepthCamera, BodyFrameLooksAlongXWithImageRightAtMinusY) {
  TriangleMesh mesh = room();
  // A small block to the camera's right (world -y) at x = 5.
  mesh.append(make_box({1.0, 1.0, 1.0}).transformed(Pose::from_xyz_rpy(5.0, -2.0, 0.0, 0, 0, 0)));
  const RayScene scene(mesh);
  DepthCameraOptions options;
  options.intrinsics.max_range = 20.0;
  const DepthCamera camera(scene, options);
  const auto& k = options.intrinsics;
  const sensors::DepthImage img = camera.render(Pose());
  const int cu = static_cast<int>(std::round(k.cx)), cv = static_cast<int>(std::round(k.cy));
  // Straight ahead: the far wall at x = 10 (depth is z along the optical axis, so constant on it).
  EXPECT_NEAR(img.at(cu, cv), 10.0, 1e-4);
  EXPECT_NEAR(img.at(5, 5), 10.0, 1e-4);
  // The block's near face at x = 4.5 shows up right of centre: u = cx + fx * 2 / 4.5.
  const int u_block = static_cast<int>(std::round(k.cx + k.fx * 2.0 / 4.5));
  EXPECT_NEAR(img.at(u_block, cv), 4.5, 1e-4);
  const int u_mirror = static_cast<int>(std::round(k.cx - k.fx * 2.0 / 4.5));
  EXPECT_NEAR(img.at(u_mirror, cv), 10.0, 1e-4);
  // From (-5, 0, 0) pitched down by 45° (positive pitch, z up) the centre ray meets the floor z = -10
  // (range 10 sqrt(2)) before the wall x = 10. Image down = world -z: the bottom row looks steeper down
  // (near floor), the top row less steeply (the far wall). Expected depths from the plane equations.
  const Pose pitched = Pose::from_xyz_rpy(-5, 0, 0, 0, std::numbers::pi / 4, 0);
  const sensors::DepthImage down = camera.render(pitched);
  const Eigen::Matrix3d r = DepthCamera::optical_pose(pitched).rotation();
  auto expected = [&](int u, int v) {
    const Eigen::Vector3d d = r * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
    const double t_floor = d.z() < 0 ? -10.0 / d.z() : 1e9;
    const double t_wall = d.x() > 0 ? 15.0 / d.x() : 1e9;
    return std::min(t_floor, t_wall);
  };
  EXPECT_NEAR(down.at(cu, cv), 10.0 * std::sqrt(2.0), 0.02);
  EXPECT_NEAR(down.at(cu, cv), expected(cu, cv), 1e-3);
  EXPECT_NEAR(down.at(cu, 0), expected(cu, 0), 1e-3);
  EXPECT_NEAR(down.at(cu, k.height - 1), expected(cu, k.height - 1), 1e-3);
  EXPECT_LT(down.at(cu, k.height - 1) + 3.0, down.at(cu, 0));
}

TEST(DepthCamera, OpticalPoseRoundTripsAndCloudLandsOnTheWall) {
  const Pose body = Pose::from_xyz_rpy(1, 2, 3, 0.1, -0.2, 0.3);
  EXPECT_LT(DepthCamera::body_pose(DepthCamera::optical_pose(body)).distance_to(body), 1e-12);
  EXPECT_LT(DepthCamera::body_pose(DepthCamera::optical_pose(body)).angle_to(body), 1e-9);
  const RayScene scene(room());
  DepthCameraOptions options;
  options.intrinsics.max_range = 20.0;
  const DepthCamera camera(scene, options);
  const Pose looking = Pose::from_xyz_rpy(0, 0, 0, 0, 0, 0.2);
  const sensors::OrganisedCloud cloud =
      sensors::PinholeCamera(options.intrinsics).to_organised_cloud(camera.render(looking));
  const Pose optical = DepthCamera::optical_pose(looking);
  std::size_t on_wall = 0;
  for (const Eigen::Vector3f& p : cloud.valid_points()) {
    const Eigen::Vector3d w = optical.apply(p.cast<double>());
    EXPECT_NEAR(w.cwiseAbs().maxCoeff(), 10.0, 1e-3);
    on_wall += std::abs(w.x() - 10.0) < 1e-3 ? 1 : 0;
  }
  EXPECT_GT(on_wall, cloud.points.size() / 2);
}

TEST(DepthCamera, RangeLimitsGiveNoReturn) {
  const RayScene scene(room());
  DepthCameraOptions options;
  options.intrinsics.max_range = 9.0;  // the walls are 10 m away or more
  const DepthCamera far(scene, options);
  EXPECT_EQ(far.render(Pose()).valid_count(), 0u);
  options.intrinsics.max_range = 30.0;
  options.intrinsics.min_range = 1.0;
  const DepthCamera near(scene, options);
  // 0.5 m from the wall x = 10: everything is nearer than min_range, so nothing comes back.
  EXPECT_EQ(near.render(Pose::from_xyz_rpy(9.5, 0, 0, 0, 0, 0)).valid_count(), 0u);
  EXPECT_EQ(near.render(Pose::from_xyz_rpy(5.0, 0, 0, 0, 0, 0)).valid_count(),
            static_cast<std::size_t>(options.intrinsics.width * options.intrinsics.height));
}

TEST(DepthCamera, NoiseGrowsWithRangeAndIsReproducible) {
  const RayScene scene(room());
  DepthCameraOptions options;
  options.intrinsics.max_range = 30.0;
  options.noise.enabled = true;
  options.noise.dropout_probability = 0.0;
  options.noise.max_incidence_deg = 90.0;
  const DepthCamera camera(scene, options);
  auto stats = [&](double x, std::uint64_t frame, double& mean_err, double& sd) {
    const sensors::DepthImage img = camera.render(Pose::from_xyz_rpy(x, 0, 0, 0, 0, 0), frame);
    const double truth = 10.0 - x;
    double s = 0, s2 = 0;
    int n = 0;
    for (int v = 100; v < 140; ++v) {
      for (int u = 120; u < 200; ++u) {  // central pixels: all on the wall x = 10
        const double e = img.at(u, v) - truth;
        s += e;
        s2 += e * e;
        ++n;
      }
    }
    mean_err = s / n;
    sd = std::sqrt(s2 / n - mean_err * mean_err);
  };
  double m2, sd2, m6, sd6;
  stats(8.0, 1, m2, sd2);  // 2 m
  stats(4.0, 1, m6, sd6);  // 6 m
  const double expect2 = options.noise.sigma_coefficient * 4 + options.noise.sigma_floor;
  const double expect6 = options.noise.sigma_coefficient * 36 + options.noise.sigma_floor;
  EXPECT_NEAR(sd2, expect2, 0.15 * expect2);
  EXPECT_NEAR(sd6, expect6, 0.15 * expect6);
  EXPECT_NEAR(m6, 0.0, 4.0 * expect6 / std::sqrt(3200.0));
  const Pose pose = Pose::from_xyz_rpy(4, 0, 0, 0, 0, 0);
  EXPECT_EQ(camera.render(pose, 7).depth_m, camera.render(pose, 7).depth_m);
  EXPECT_NE(camera.render(pose, 7).depth_m, camera.render(pose, 8).depth_m);
}

TEST(DepthCamera, GrazingHitsAndRandomDropoutsWithNoiseOn) {
  const RayScene scene(room());
  DepthCameraOptions options;
  options.intrinsics.max_range = 30.0;
  options.noise.enabled = true;
  options.noise.sigma_coefficient = 0.0;
  options.noise.sigma_floor = 0.0;
  options.noise.dropout_probability = 0.0;
  options.noise.max_incidence_deg = 60.0;
  const DepthCamera camera(scene, options);
  // Looking along +x from near the floor: floor pixels far away are grazing.
  const auto& k = options.intrinsics;
  const sensors::DepthImage img = camera.render(Pose::from_xyz_rpy(-9.0, 0, -9.5, 0, 0, 0));
  int checked = 0;
  for (int v = static_cast<int>(k.cy) + 2; v < k.height; v += 7) {
    // Ray to the floor (z = -10, 0.5 m below) at image row v: tan(angle below axis) = (v - cy) / fy;
    // incidence to the floor normal = 90° - that angle. Pixels on the wall keep their depth.
    const double below = std::atan((v - k.cy) / k.fy);
    const double floor_depth = 0.5 / std::tan(below);
    if (floor_depth > 19.0) continue;  // hits the far wall first
    const double incidence = 90.0 - below * 180.0 / std::numbers::pi;
    const float z = img.at(static_cast<int>(k.cx), v);
    if (incidence > 61.0) {
      EXPECT_EQ(z, 0.0f) << "row " << v << " incidence " << incidence;
    } else if (incidence < 59.0) {
      EXPECT_NEAR(z, floor_depth, 1e-3) << "row " << v;
    }
    ++checked;
  }
  EXPECT_GT(checked, 5);
  options.noise.max_incidence_deg = 90.0;
  options.noise.dropout_probability = 0.2;
  const DepthCamera dropping(scene, options);
  const double kept = static_cast<double>(dropping.render(Pose(), 3).valid_count()) / (k.width * k.height);
  EXPECT_NEAR(kept, 0.8, 0.01);
}

}  // namespace
}  // namespace speleo::sim
