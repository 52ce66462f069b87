#pragma once
/// @file synthetic_tunnel.hpp
/// @brief An analytic rough tunnel and its depth image: test and demo data the project makes itself.
///
/// The tunnel runs along +z of the camera's optical frame; its wall radius varies with the angle
/// around the axis and the distance along it as a seeded sum of sinusoids (a rough, cave-like wall).

#include <cstdint>

#include "speleo/sensors/depth_image.hpp"
#include "speleo/sensors/pinhole_camera.hpp"

namespace speleo::sensors {

struct SyntheticTunnelOptions {
  double radius = 2.0;      ///< mean wall radius, metres
  double roughness = 0.25;  ///< amplitude of the wall's undulation, metres
  double offset_x = 0.3;    ///< camera offset from the tunnel axis, metres (optical x)
  double offset_y = -0.2;   ///< (optical y)
  std::uint64_t seed = 7;
};

/// Wall radius at angle theta (radians, around the axis) and axial position s (metres).
class SyntheticTunnel {
 public:
  explicit SyntheticTunnel(const SyntheticTunnelOptions& options = {});
  [[nodiscard]] double wall_radius(double theta, double s) const;
  /// Depth (optical z) of the first wall hit along pixel (u, v)'s ray, or 0 when beyond max range.
  [[nodiscard]] DepthImage render(const PinholeCamera& camera) const;
  /// Signed distance-like value: > 0 inside the tunnel, < 0 beyond the wall, at optical-frame point p.
  [[nodiscard]] double inside(const Eigen::Vector3d& p) const;

 private:
  SyntheticTunnelOptions options_;
  struct Wave {
    double amplitude, angular, axial, phase;
  };
  std::vector<Wave> waves_;
};

}  // namespace speleo::sensors
