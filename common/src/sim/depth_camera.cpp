#include "speleo/sim/depth_camera.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace speleo::sim {
namespace {

std::uint64_t mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// Two uniforms in (0, 1] from (seed, frame, pixel).
void uniforms(std::uint64_t seed, std::uint64_t frame, std::uint64_t pixel, double& u1, double& u2,
              double& u3) {
  const std::uint64_t base = mix(seed * 0x9E3779B97F4A7C15ull + mix(frame + 0x632BE59BD9B4E019ull));
  const std::uint64_t a = mix(base ^ (pixel * 0xD1B54A32D192ED03ull));
  const std::uint64_t b = mix(a + 0x9E3779B97F4A7C15ull);
  const std::uint64_t c = mix(b + 0x9E3779B97F4A7C15ull);
  u1 = (static_cast<double>(a >> 11) + 1.0) * 0x1.0p-53;
  u2 = (static_cast<double>(b >> 11) + 1.0) * 0x1.0p-53;
  u3 = (static_cast<double>(c >> 11) + 1.0) * 0x1.0p-53;
}

}  // namespace

void DepthNoiseOptions::validate() const {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("depth noise: ") + what);
  };
  require(std::isfinite(sigma_coefficient) && sigma_coefficient >= 0.0, "sigma_coefficient must be >= 0");
  require(std::isfinite(sigma_floor) && sigma_floor >= 0.0, "sigma_floor must be >= 0");
  require(std::isfinite(max_incidence_deg) && max_incidence_deg > 0.0 && max_incidence_deg <= 90.0,
          "max_incidence_deg must be in (0, 90]");
  require(std::isfinite(dropout_probability) && dropout_probability >= 0.0 && dropout_probability <= 1.0,
          "dropout_probability must be in [0, 1]");
}

DepthCamera::DepthCamera(const RayScene& scene, const DepthCameraOptions& options)
    : scene_(&scene), options_(options) {
  options_.intrinsics.validate();
  options_.noise.validate();
  cos_max_incidence_ = std::cos(options_.noise.max_incidence_deg * std::numbers::pi / 180.0);
}

Eigen::Matrix3d DepthCamera::body_from_optical() {
  Eigen::Matrix3d r;
  r << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return r;
}

geometry::Pose DepthCamera::optical_pose(const geometry::Pose& body_in_world) {
  return body_in_world * geometry::Pose(body_from_optical(), Eigen::Vector3d::Zero());
}

geometry::Pose DepthCamera::body_pose(const geometry::Pose& optical_in_world) {
  return optical_in_world * geometry::Pose(body_from_optical().transpose(), Eigen::Vector3d::Zero());
}

sensors::DepthImage DepthCamera::render(const geometry::Pose& body_in_world, std::uint64_t frame) const {
  sensors::DepthImage out;
  render(body_in_world, frame, out);
  return out;
}

void DepthCamera::render(const geometry::Pose& body_in_world, std::uint64_t frame,
                         sensors::DepthImage& out) const {
  const sensors::CameraIntrinsics& k = options_.intrinsics;
  const DepthNoiseOptions& noise = options_.noise;
  out.width = k.width;
  out.height = k.height;
  out.depth_m.assign(static_cast<std::size_t>(k.width) * k.height, 0.0f);
  const Eigen::Matrix3d r = body_in_world.rotation() * body_from_optical();
  const Eigen::Vector3f o = body_in_world.translation().cast<float>();
  // Ray direction for pixel (u, v) in the world: r * ((u - cx)/fx, (v - cy)/fy, 1) = c0 * x' + c1 * y' + c2;
  // with optical z = 1 the hit parameter t is the depth z itself.
  const Eigen::Vector3f c0 = r.col(0).cast<float>(), c1 = r.col(1).cast<float>(), c2 = r.col(2).cast<float>();
  const float fx_inv = static_cast<float>(1.0 / k.fx), fy_inv = static_cast<float>(1.0 / k.fy);
  const float cx = static_cast<float>(k.cx), cy = static_cast<float>(k.cy);
  const float max_range = static_cast<float>(k.max_range), min_range = static_cast<float>(k.min_range);
  RayPacket16 p;
  for (int v0 = 0; v0 < k.height; v0 += 4) {
    for (int u0 = 0; u0 < k.width; u0 += 4) {
      for (int i = 0; i < 16; ++i) {
        const int u = u0 + (i & 3), v = v0 + (i >> 2);
        p.valid[i] = (u < k.width && v < k.height) ? -1 : 0;
        const float x = (static_cast<float>(u) - cx) * fx_inv, y = (static_cast<float>(v) - cy) * fy_inv;
        const Eigen::Vector3f d = c0 * x + c1 * y + c2;
        p.ox[i] = o.x();
        p.oy[i] = o.y();
        p.oz[i] = o.z();
        p.dx[i] = d.x();
        p.dy[i] = d.y();
        p.dz[i] = d.z();
        p.tnear[i] = 0.0f;
        p.tfar[i] = max_range;
      }
      scene_->intersect(p);
      for (int i = 0; i < 16; ++i) {
        if (p.valid[i] == 0 || !std::isfinite(p.t[i])) continue;
        const int u = u0 + (i & 3), v = v0 + (i >> 2);
        float z = p.t[i];
        if (z < min_range || z > max_range) continue;
        if (noise.enabled) {
          const Eigen::Vector3f n(p.nx[i], p.ny[i], p.nz[i]);
          const Eigen::Vector3f d(p.dx[i], p.dy[i], p.dz[i]);
          const float denom = n.norm() * d.norm();
          const double cos_inc = denom > 0.0f ? std::abs(n.dot(d)) / denom : 0.0;
          if (cos_inc < cos_max_incidence_) continue;
          const std::uint64_t pixel = static_cast<std::uint64_t>(v) * static_cast<std::uint64_t>(k.width) + u;
          double u1, u2, u3;
          uniforms(noise.seed, frame, pixel, u1, u2, u3);
          if (u3 <= noise.dropout_probability) continue;
          const double sigma = noise.sigma_coefficient * z * z + noise.sigma_floor;
          const double g = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
          z = static_cast<float>(z + sigma * g);
          if (z < min_range || z > max_range) continue;
        }
        out.depth_m[static_cast<std::size_t>(v) * k.width + u] = z;
      }
    }
  }
}

}  // namespace speleo::sim
