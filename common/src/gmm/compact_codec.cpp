#include "speleo/gmm/compact_codec.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <exception>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "speleo/wire/little_endian.hpp"

namespace speleo::gmm {
namespace {

constexpr double kMeanSteps = 65535.0;
constexpr double kSigmaSteps = 255.0;
constexpr double kQuatSteps = 32767.0;  // 15 bits
constexpr double kWeightSteps = 65535.0;
constexpr double kInvSqrt2 = 0.70710678118654752440;
constexpr double kSqrt2 = 1.41421356237309504880;
/// Eigenvalue floors (fractions of the largest) tried in turn when float rounding breaks positive
/// definiteness.
constexpr double kEigenFloors[] = {0.0, 1e-6, 1e-5, 1e-4};

// ---- little-endian bytes -------------------------------------------------------------------------------

using wire::get_f32;
using wire::get_uint;
using wire::put_f32;
using wire::put_uint;

// ---- quantisers ----------------------------------------------------------------------------------------

/// round((x - lo) / (hi - lo) * steps), clamped to [0, steps]; 0 when the range is empty.
std::uint32_t quantise(double x, double lo, double hi, double steps) {
  if (!(hi > lo)) return 0;
  const double q = std::round((x - lo) / (hi - lo) * steps);
  return static_cast<std::uint32_t>(std::clamp(q, 0.0, steps));
}

double dequantise(std::uint32_t q, double lo, double hi, double steps) {
  return lo + static_cast<double>(q) / steps * (hi - lo);
}

/// Float nearest @p x that is not above it (not below it for @p up): the box must contain every mean.
float float_toward(double x, bool up) {
  float f = static_cast<float>(x);
  if (!up && static_cast<double>(f) > x) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  if (up && static_cast<double>(f) < x) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

/// Smallest-three packing of a unit quaternion into 47 bits (bit 47 left 0).
std::uint64_t pack_quaternion(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond qn = q_in.normalized();
  double e[4] = {qn.w(), qn.x(), qn.y(), qn.z()};
  int largest = 0;
  for (int i = 1; i < 4; ++i) {
    if (std::abs(e[i]) > std::abs(e[largest])) largest = i;
  }
  if (e[largest] < 0.0) {
    for (double& v : e) v = -v;
  }
  std::uint64_t bits = static_cast<std::uint64_t>(largest);
  int shift = 2;
  for (int i = 0; i < 4; ++i) {
    if (i == largest) continue;
    bits |= static_cast<std::uint64_t>(quantise(e[i], -kInvSqrt2, kInvSqrt2, kQuatSteps)) << shift;
    shift += 15;
  }
  return bits;
}

/// Unit quaternion from 47 bits, or nullopt when the three stored elements cannot belong to a unit
/// quaternion.
std::optional<Eigen::Quaterniond> unpack_quaternion(std::uint64_t bits) {
  const int largest = static_cast<int>(bits & 3u);
  double e[4] = {0.0, 0.0, 0.0, 0.0};
  double sum_sq = 0.0;
  int shift = 2;
  for (int i = 0; i < 4; ++i) {
    if (i == largest) continue;
    const auto q = static_cast<std::uint32_t>((bits >> shift) & 0x7FFFu);
    e[i] = static_cast<double>(q) / kQuatSteps * kSqrt2 - kInvSqrt2;
    sum_sq += e[i] * e[i];
    shift += 15;
  }
  if (sum_sq > 1.0) return std::nullopt;
  e[largest] = std::sqrt(1.0 - sum_sq);
  Eigen::Quaterniond q(e[0], e[1], e[2], e[3]);
  q.normalize();  // norm is at least 1/sqrt(2) here: a dropped element of 0 means the other three sum to 1
  return q;
}

/// True when the float matrix passes GaussianMixture::validate()'s positive-definiteness test.
bool positive_definite(const Eigen::Matrix3f& cov) {
  const Eigen::LLT<Eigen::Matrix3d> llt(cov.cast<double>());
  return llt.info() == Eigen::Success && llt.matrixL().toDenseMatrix().diagonal().minCoeff() > 0.0;
}

/// U diag(lambda) U^T rounded to float, exactly symmetric; small eigenvalues floored until it is SPD in
/// float.
std::optional<Eigen::Matrix3f> rebuild_covariance(const Eigen::Matrix3d& axes, Eigen::Vector3d lambda) {
  const double largest = lambda.maxCoeff();
  for (double floor : kEigenFloors) {
    const Eigen::Vector3d l = lambda.cwiseMax(floor * largest);
    const Eigen::Matrix3d c = axes * l.asDiagonal() * axes.transpose();
    Eigen::Matrix3f f;
    for (int r = 0; r < 3; ++r) {
      for (int col = r; col < 3; ++col) {
        f(r, col) = f(col, r) = static_cast<float>(0.5 * (c(r, col) + c(col, r)));
      }
    }
    if (f.allFinite() && positive_definite(f)) return f;
  }
  return std::nullopt;
}

DecodeResult fail(std::string why) {
  return DecodeResult{std::nullopt, "compact form: " + std::move(why)};
}

std::string at_component(std::size_t c) {
  return "component " + std::to_string(c) + ": ";
}

// ---- decoder -------------------------------------------------------------------------------------------

DecodeResult decode_checked(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < kCompactHeaderBytes) {
    return fail("truncated: " + std::to_string(bytes.size()) + " bytes, the header alone is " +
                std::to_string(kCompactHeaderBytes));
  }
  if (!std::equal(kCompactMagic.begin(), kCompactMagic.end(), bytes.begin())) return fail("wrong magic");
  if (bytes[4] != kCompactVersion) {
    return fail("unsupported version " + std::to_string(bytes[4]) + " (this decoder reads " +
                std::to_string(kCompactVersion) + ")");
  }
  if (bytes[5] != 0) return fail("reserved flags byte is " + std::to_string(bytes[5]) + ", not 0");
  const auto k = static_cast<std::size_t>(get_uint(bytes, 6, 2));
  if (k > kMaxWireComponents) {
    return fail(std::to_string(k) + " components, more than the cap of " +
                std::to_string(kMaxWireComponents));
  }
  if (bytes.size() != encoded_size_bytes(k)) {
    return fail(std::string(bytes.size() < encoded_size_bytes(k) ? "truncated" : "trailing bytes") + ": " +
                std::to_string(bytes.size()) + " bytes, " + std::to_string(k) + " components need " +
                std::to_string(encoded_size_bytes(k)));
  }
  const auto support = static_cast<std::uint32_t>(get_uint(bytes, 8, 4));

  geometry::PoseWire wire{};
  for (std::size_t i = 0; i < wire.size(); ++i) {
    wire[i] = get_f32(bytes, 12 + 4 * i);
    if (!std::isfinite(wire[i])) return fail("pose[" + std::to_string(i) + "] is not finite");
    if (i < 3 && std::abs(wire[i]) > kCompactMaxCoordinate)
      return fail("pose[" + std::to_string(i) + "] is beyond +-1e9 m");
  }
  const geometry::Pose pose = geometry::Pose::from_wire(wire);

  Eigen::Vector3d box_min;
  Eigen::Vector3d box_max;
  for (int i = 0; i < 3; ++i) {
    const float lo = get_f32(bytes, 36 + 4 * static_cast<std::size_t>(i));
    const float hi = get_f32(bytes, 48 + 4 * static_cast<std::size_t>(i));
    if (!std::isfinite(lo) || !std::isfinite(hi)) return fail("mean box is not finite");
    if (hi < lo) return fail("mean box maximum is below its minimum");
    if (std::abs(lo) > kCompactMaxCoordinate || std::abs(hi) > kCompactMaxCoordinate)
      return fail("mean box is beyond +-1e9 m");
    box_min[i] = lo;
    box_max[i] = hi;
  }
  const float lns_lo = get_f32(bytes, 60);
  const float lns_hi = get_f32(bytes, 64);
  if (!std::isfinite(lns_lo) || !std::isfinite(lns_hi)) return fail("ln(sigma) range is not finite");
  if (lns_hi < lns_lo || lns_lo < kCompactMinLogSigma || lns_hi > kCompactMaxLogSigma) {
    return fail("ln(sigma) range [" + std::to_string(lns_lo) + ", " + std::to_string(lns_hi) +
                "] is out of order or outside the documented limits");
  }

  const Eigen::Matrix3d pose_r = pose.rotation();
  const Eigen::Vector3d pose_t = pose.translation();
  std::vector<Gaussian> components(k);
  std::vector<std::uint32_t> weight_q(k);
  std::uint64_t weight_sum = 0;
  for (std::size_t c = 0; c < k; ++c) {
    const std::size_t at = kCompactHeaderBytes + c * kCompactComponentBytes;
    Eigen::Vector3d mean;
    for (int i = 0; i < 3; ++i) {
      const auto q = static_cast<std::uint32_t>(get_uint(bytes, at + 2 * static_cast<std::size_t>(i), 2));
      mean[i] = dequantise(q, box_min[i], box_max[i], kMeanSteps);
    }
    Eigen::Vector3d lambda;
    for (int i = 0; i < 3; ++i) {
      const double ln_sigma =
          dequantise(bytes[at + 6 + static_cast<std::size_t>(i)], lns_lo, lns_hi, kSigmaSteps);
      lambda[i] = std::exp(2.0 * ln_sigma);
    }
    const std::uint64_t rot_bits = get_uint(bytes, at + 9, 6);
    if ((rot_bits >> 47) != 0) return fail(at_component(c) + "reserved rotation bit is set");
    const std::optional<Eigen::Quaterniond> q = unpack_quaternion(rot_bits);
    if (!q) return fail(at_component(c) + "rotation is not a unit quaternion");
    weight_q[c] = static_cast<std::uint32_t>(get_uint(bytes, at + 15, 2));
    weight_sum += weight_q[c];

    Gaussian& g = components[c];
    g.mean = (pose_r * mean + pose_t).cast<float>();
    if (!g.mean.allFinite()) return fail(at_component(c) + "mean overflows float32 in the map frame");
    const std::optional<Eigen::Matrix3f> cov = rebuild_covariance(pose_r * q->toRotationMatrix(), lambda);
    if (!cov) return fail(at_component(c) + "covariance cannot be made positive definite in float32");
    g.cov = *cov;
  }
  if (k > 0 && weight_sum == 0) return fail("all weights are zero");
  for (std::size_t c = 0; c < k; ++c) {
    components[c].weight =
        static_cast<float>(static_cast<double>(weight_q[c]) / static_cast<double>(weight_sum));
  }
  GaussianMixture mixture(std::move(components), support);
  if (std::string problem = mixture.validate(1e-3); !problem.empty()) return fail(problem);
  return DecodeResult{KeyframeGmm{std::move(mixture), pose}, {}};
}

}  // namespace

std::vector<std::uint8_t> encode_compact(const KeyframeGmm& kf) {
  const std::vector<Gaussian>& in = kf.mixture.components();
  const std::size_t k = in.size();
  if (k > kMaxWireComponents) {
    throw std::invalid_argument("encode_compact: " + std::to_string(k) +
                                " components, more than the cap of " + std::to_string(kMaxWireComponents));
  }
  // The decoder only knows the float32 pose, so quantise in the frame of exactly that pose.
  const geometry::PoseWire wire = kf.sensor_pose.to_wire();
  const geometry::Pose pose = geometry::Pose::from_wire(wire);
  const Eigen::Matrix3d rt = pose.rotation().transpose();
  const Eigen::Vector3d t = pose.translation();

  std::vector<Eigen::Vector3d> means(k);
  std::vector<Eigen::Vector3d> ln_sigmas(k);
  std::vector<Eigen::Quaterniond> axes(k);
  double w_max = 0.0;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  double lns_lo = std::numeric_limits<double>::infinity();
  double lns_hi = -lns_lo;
  for (std::size_t c = 0; c < k; ++c) {
    const Gaussian& g = in[c];
    if (!std::isfinite(g.weight) || !g.mean.allFinite() || !g.cov.allFinite()) {
      throw std::invalid_argument("encode_compact: " + at_component(c) + "non-finite number");
    }
    if (g.weight < 0.0f)
      throw std::invalid_argument("encode_compact: " + at_component(c) + "negative weight");
    w_max = std::max(w_max, static_cast<double>(g.weight));
    means[c] = rt * (g.mean.cast<double>() - t);
    if (means[c].cwiseAbs().maxCoeff() > kCompactMaxCoordinate ||
        t.cwiseAbs().maxCoeff() > kCompactMaxCoordinate)
      throw std::invalid_argument("encode_compact: " + at_component(c) + "beyond +-1e9 m of the sensor");
    lo = lo.cwiseMin(means[c]);
    hi = hi.cwiseMax(means[c]);
    const Eigen::Matrix3d cov = g.cov.cast<double>();
    const Eigen::Matrix3d cov_s = rt * (0.5 * (cov + cov.transpose())) * rt.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov_s);
    Eigen::Matrix3d v = eig.eigenvectors();
    if (v.determinant() < 0.0) v.col(0) = -v.col(0);
    axes[c] = Eigen::Quaterniond(v);
    for (int i = 0; i < 3; ++i) {
      // ln(sqrt(lambda)), clamped to the documented sigma limits (a non-positive eigenvalue gets the floor).
      const double lambda = eig.eigenvalues()[i];
      const double ln_sigma =
          lambda > 0.0 ? 0.5 * std::log(lambda) : -std::numeric_limits<double>::infinity();
      ln_sigmas[c][i] = std::clamp(ln_sigma, static_cast<double>(kCompactMinLogSigma),
                                   static_cast<double>(kCompactMaxLogSigma));
      lns_lo = std::min(lns_lo, ln_sigmas[c][i]);
      lns_hi = std::max(lns_hi, ln_sigmas[c][i]);
    }
  }
  if (k > 0 && !(w_max > 0.0)) throw std::invalid_argument("encode_compact: all weights are zero");
  if (k == 0) {
    lo = hi = Eigen::Vector3d::Zero();
    lns_lo = lns_hi = 0.0;
  }

  std::vector<std::uint8_t> out;
  out.reserve(encoded_size_bytes(k));
  out.insert(out.end(), kCompactMagic.begin(), kCompactMagic.end());
  out.push_back(kCompactVersion);
  out.push_back(0);  // flags
  put_uint(out, k, 2);
  put_uint(out, kf.mixture.support_size(), 4);
  for (float v : wire) put_f32(out, v);
  // Round the box outward and the sigma range inward-safe, then quantise against the stored float values.
  Eigen::Vector3d box_lo;
  Eigen::Vector3d box_hi;
  for (int i = 0; i < 3; ++i) {
    const float f = float_toward(lo[i], false);
    box_lo[i] = f;
    put_f32(out, f);
  }
  for (int i = 0; i < 3; ++i) {
    const float f = float_toward(hi[i], true);
    box_hi[i] = f;
    put_f32(out, f);
  }
  const float lns_lo_f = std::max(float_toward(lns_lo, false), kCompactMinLogSigma);
  const float lns_hi_f = std::min(float_toward(lns_hi, true), kCompactMaxLogSigma);
  put_f32(out, lns_lo_f);
  put_f32(out, lns_hi_f);

  for (std::size_t c = 0; c < k; ++c) {
    for (int i = 0; i < 3; ++i) put_uint(out, quantise(means[c][i], box_lo[i], box_hi[i], kMeanSteps), 2);
    for (int i = 0; i < 3; ++i) put_uint(out, quantise(ln_sigmas[c][i], lns_lo_f, lns_hi_f, kSigmaSteps), 1);
    put_uint(out, pack_quaternion(axes[c]), 6);
    const double w = in[c].weight;
    std::uint32_t wq = quantise(w, 0.0, w_max, kWeightSteps);
    if (w > 0.0) wq = std::max<std::uint32_t>(wq, 1);
    put_uint(out, wq, 2);
  }
  return out;
}

DecodeResult decode_compact(std::span<const std::uint8_t> bytes) {
  try {
    return decode_checked(bytes);
  } catch (const std::exception& e) {  // Pose or Eigen refusing something we did not foresee
    return fail(e.what());
  }
}

}  // namespace speleo::gmm
