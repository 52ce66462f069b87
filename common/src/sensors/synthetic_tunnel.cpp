#include "speleo/sensors/synthetic_tunnel.hpp"

#include <cmath>
#include <random>

namespace speleo::sensors {

SyntheticTunnel::SyntheticTunnel(const SyntheticTunnelOptions& options) : options_(options) {
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);
  std::uniform_real_distribution<double> axial(0.2, 2.5);
  // Low angular orders carry most of the roughness; higher orders add small bumps.
  for (int order = 1; order <= 6; ++order) {
    const double amplitude = options.roughness / order;
    waves_.push_back({amplitude, static_cast<double>(order), axial(rng), phase(rng)});
  }
}

double SyntheticTunnel::wall_radius(double theta, double s) const {
  double r = options_.radius;
  for (const auto& w : waves_) r += w.amplitude * std::sin(w.angular * theta + w.axial * s + w.phase);
  return r;
}

double SyntheticTunnel::inside(const Eigen::Vector3d& p) const {
  const double x = p.x() - options_.offset_x;
  const double y = p.y() - options_.offset_y;
  return wall_radius(std::atan2(y, x), p.z()) - std::hypot(x, y);
}

DepthImage SyntheticTunnel::render(const PinholeCamera& camera) const {
  const auto& k = camera.intrinsics();
  DepthImage image{k.width, k.height, std::vector<float>(static_cast<std::size_t>(k.width) * k.height, 0.0f)};
  const double max_t = k.max_range * 2.0;  // along the ray; depth is checked afterwards
  const double step = 0.02;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d d = camera.ray_direction(u, v);
      double t0 = 0.0;
      for (double t = step; t < max_t; t += step) {
        if (inside(d * t) < 0.0) {  // bracketed: bisect to sub-millimetre
          double lo = t0, hi = t;
          for (int i = 0; i < 20; ++i) {
            const double mid = 0.5 * (lo + hi);
            (inside(d * mid) < 0.0 ? hi : lo) = mid;
          }
          const double z = d.z() * 0.5 * (lo + hi);
          if (camera.in_range(z)) image.at(u, v) = static_cast<float>(z);
          break;
        }
        t0 = t;
      }
    }
  }
  return image;
}

}  // namespace speleo::sensors
