#include "speleo/gmm/wire_size.hpp"

#include <bit>
#include <cmath>
#include <exception>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "speleo/wire/little_endian.hpp"

namespace speleo::gmm {
namespace {

using wire::get_f32;
using wire::get_u32;
using wire::put_f32;
using wire::put_u32;

DecodeResult fail(std::string why) {
  return DecodeResult{std::nullopt, "paper form: " + std::move(why)};
}

DecodeResult decode_checked(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < kPaperHeaderBytes) {
    return fail("truncated: " + std::to_string(bytes.size()) + " bytes, the header alone is " +
                std::to_string(kPaperHeaderBytes));
  }
  const std::size_t body = bytes.size() - kPaperHeaderBytes;
  if (body % kPaperComponentBytes != 0) {
    return fail("length " + std::to_string(bytes.size()) + " is not 40 K + 28 for any K");
  }
  const std::size_t k = body / kPaperComponentBytes;
  if (k > kMaxWireComponents) {
    return fail(std::to_string(k) + " components, more than the cap of " +
                std::to_string(kMaxWireComponents));
  }

  const std::uint32_t support = get_u32(bytes, 0);
  geometry::PoseWire wire{};
  for (std::size_t i = 0; i < wire.size(); ++i) {
    wire[i] = get_f32(bytes, 4 + 4 * i);
    if (!std::isfinite(wire[i])) return fail("pose[" + std::to_string(i) + "] is not finite");
  }
  geometry::Pose pose = geometry::Pose::from_wire(wire);

  std::vector<Gaussian> components(k);
  for (std::size_t c = 0; c < k; ++c) {
    const std::size_t at = kPaperHeaderBytes + c * kPaperComponentBytes;
    float f[10];
    for (std::size_t i = 0; i < 10; ++i) {
      f[i] = get_f32(bytes, at + 4 * i);
      if (!std::isfinite(f[i])) return fail("component " + std::to_string(c) + ": non-finite number");
    }
    Gaussian& g = components[c];
    g.weight = f[0];
    if (g.weight < 0.0f) return fail("component " + std::to_string(c) + ": negative weight");
    g.mean = Eigen::Vector3f(f[1], f[2], f[3]);
    g.cov << f[4], f[5], f[6],  //
        f[5], f[7], f[8],       //
        f[6], f[8], f[9];
    const Eigen::LLT<Eigen::Matrix3d> llt(g.cov.cast<double>());
    if (llt.info() != Eigen::Success || !(llt.matrixL().toDenseMatrix().diagonal().minCoeff() > 0.0)) {
      return fail("component " + std::to_string(c) + ": covariance is not positive definite");
    }
  }
  GaussianMixture mixture(std::move(components), support);
  if (std::string problem = mixture.validate(1e-3); !problem.empty()) return fail(problem);
  return DecodeResult{KeyframeGmm{std::move(mixture), pose}, {}};
}

}  // namespace

std::vector<std::uint8_t> encode_paper(const KeyframeGmm& kf) {
  const std::size_t k = kf.mixture.size();
  if (k > kMaxWireComponents) {
    throw std::invalid_argument("encode_paper: " + std::to_string(k) + " components, more than the cap of " +
                                std::to_string(kMaxWireComponents));
  }
  std::vector<std::uint8_t> out;
  out.reserve(paper_bytes(k));
  put_u32(out, kf.mixture.support_size());
  for (float v : kf.sensor_pose.to_wire()) put_f32(out, v);
  for (const Gaussian& g : kf.mixture.components()) {
    put_f32(out, g.weight);
    for (int i = 0; i < 3; ++i) put_f32(out, g.mean[i]);
    // Upper triangle, row by row: xx xy xz yy yz zz.
    for (int r = 0; r < 3; ++r) {
      for (int c = r; c < 3; ++c) put_f32(out, g.cov(r, c));
    }
  }
  return out;
}

DecodeResult decode_paper(std::span<const std::uint8_t> bytes) {
  try {
    return decode_checked(bytes);
  } catch (const std::exception& e) {  // Pose or Eigen refusing something we did not foresee
    return fail(e.what());
  }
}

}  // namespace speleo::gmm
