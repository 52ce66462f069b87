#include "speleo/sim/depth_camera.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace speleo::sim {
namespace {

std::uint64_t mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

constexpr int kGaussBits = 12;

/// Standard normal quantiles at the centres of 2^12 equal-probability bins: a table lookup per pixel
/// instead of log/sqrt/cos (the quantisation, 1/4096 in probability, is far below sensor noise).
const std::vector<float>& gauss_table() {
  static const std::vector<float> table = [] {
    std::vector<float> t(1u << kGaussBits);
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double p = (static_cast<double>(i) + 0.5) / static_cast<double>(t.size());
      // Inverse normal CDF by Newton steps on erfc (converges in a few steps from 0).
      double x = 0.0;
      for (int it = 0; it < 60; ++it) {
        const double cdf = 0.5 * std::erfc(-x / std::sqrt(2.0));
        const double pdf = std::exp(-0.5 * x * x) / std::sqrt(2.0 * std::numbers::pi);
        const double step = (cdf - p) / std::max(pdf, 1e-300);
        x -= std::clamp(step, -1.0, 1.0);
        if (std::abs(step) < 1e-13) break;
      }
      t[i] = static_cast<float>(x);
    }
    return t;
  }();
  return table;
}

/// One 64-bit draw per (seed, frame, pixel).
std::uint64_t draw(std::uint64_t frame_key, std::uint64_t pixel) {
  return mix(frame_key ^ (pixel * 0xD1B54A32D192ED03ull));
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
  const std::vector<float>& gauss = gauss_table();
  const std::uint64_t frame_key =
      mix(noise.seed * 0x9E3779B97F4A7C15ull + mix(frame + 0x632BE59BD9B4E019ull));
  const float cos2_max_incidence = static_cast<float>(cos_max_incidence_ * cos_max_incidence_);
  const double dropout_threshold = noise.dropout_probability * 4294967296.0;
  const auto sigma_k = static_cast<float>(noise.sigma_coefficient);
  const auto sigma_floor = static_cast<float>(noise.sigma_floor);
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
          // Grazing: cos(incidence) = |n . d| / (|n| |d|), compared squared.
          const float nd = p.nx[i] * p.dx[i] + p.ny[i] * p.dy[i] + p.nz[i] * p.dz[i];
          const float nn = p.nx[i] * p.nx[i] + p.ny[i] * p.ny[i] + p.nz[i] * p.nz[i];
          const float dd = p.dx[i] * p.dx[i] + p.dy[i] * p.dy[i] + p.dz[i] * p.dz[i];
          if (nd * nd < cos2_max_incidence * nn * dd) continue;
          const std::uint64_t pixel = static_cast<std::uint64_t>(v) * static_cast<std::uint64_t>(k.width) + u;
          const std::uint64_t r = draw(frame_key, pixel);
          // Low 32 bits: the dropout draw; top 12 bits: the Gaussian quantile.
          if (static_cast<double>(r & 0xFFFFFFFFull) < dropout_threshold) continue;
          const float g = gauss[static_cast<std::size_t>(r >> (64 - kGaussBits))];
          z += (sigma_k * z * z + sigma_floor) * g;
          if (z < min_range || z > max_range) continue;
        }
        out.depth_m[static_cast<std::size_t>(v) * k.width + u] = z;
      }
    }
  }
}

}  // namespace speleo::sim
