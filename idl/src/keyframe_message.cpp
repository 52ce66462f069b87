/// @file keyframe_message.cpp
/// @brief KeyframeGmm <-> speleo::Keyframe, and the checks a receiver runs on untrusted samples.

#include "speleo/idl/keyframe_message.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "speleo/gmm/compact_codec.hpp"

namespace speleo::idl {
namespace {

[[nodiscard]] std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

[[nodiscard]] KeyframeCheck refuse(KeyframeRejection reason, std::string error) {
  KeyframeCheck check;
  check.reason = reason;
  check.error = std::move(error);
  return check;
}

template <std::size_t N>
[[nodiscard]] bool all_finite(const std::array<float, N>& values) {
  for (float v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

/// Upper triangle xx xy xz yy yz zz -> symmetric matrix.
[[nodiscard]] Eigen::Matrix3f cov_from_wire(const std::array<float, 6>& c) {
  Eigen::Matrix3f m;
  m << c[0], c[1], c[2], c[1], c[3], c[4], c[2], c[4], c[5];
  return m;
}

/// Checks the full components and builds the mixture (no throw).
[[nodiscard]] KeyframeCheck check_components(const speleo::Keyframe& msg, const KeyframeLimits& limits,
                                             gmm::GaussianMixture& out) {
  std::vector<gmm::Gaussian> components;
  components.reserve(msg.components().size());
  double weight_sum = 0.0;
  for (std::size_t i = 0; i < msg.components().size(); ++i) {
    const speleo::GmmComponent& c = msg.components()[i];
    const std::string at = "component " + std::to_string(i) + ": ";
    if (!std::isfinite(c.weight()) || !all_finite(c.mean()) || !all_finite(c.cov()))
      return refuse(KeyframeRejection::kNonFinite, at + "non-finite number");
    if (c.weight() < 0.0f) return refuse(KeyframeRejection::kBadWeights, at + "negative weight");
    gmm::Gaussian g;
    g.weight = c.weight();
    g.mean = Eigen::Vector3f(c.mean()[0], c.mean()[1], c.mean()[2]);
    g.cov = cov_from_wire(c.cov());
    const Eigen::LLT<Eigen::Matrix3d> llt(g.cov.cast<double>());
    if (llt.info() != Eigen::Success || !(llt.matrixL().toDenseMatrix().diagonal().minCoeff() > 0.0))
      return refuse(KeyframeRejection::kNotPositiveDefinite, at + "covariance is not positive definite");
    weight_sum += g.weight;
    components.push_back(g);
  }
  if (std::abs(weight_sum - 1.0) > limits.weight_tolerance)
    return refuse(KeyframeRejection::kBadWeights, "weights sum to " + std::to_string(weight_sum) + ", not 1");
  out = gmm::GaussianMixture(std::move(components), msg.support());
  if (const std::string why = out.validate(limits.weight_tolerance); !why.empty())
    return refuse(KeyframeRejection::kNotPositiveDefinite, why);
  return {};
}

}  // namespace

speleo::Keyframe to_message(const gmm::KeyframeGmm& kf, const KeyframeHeader& header,
                            const KeyframeEncoding& encoding) {
  if (!encoding.components && !encoding.compact)
    throw std::invalid_argument("to_message: the encoding selects neither components nor compact bytes");
  if (kf.mixture.empty()) throw std::invalid_argument("to_message: empty mixture");
  if (kf.mixture.size() > speleo::MAX_KEYFRAME_COMPONENTS) {
    throw std::invalid_argument("to_message: " + std::to_string(kf.mixture.size()) +
                                " components, more than MAX_KEYFRAME_COMPONENTS = " +
                                std::to_string(speleo::MAX_KEYFRAME_COMPONENTS));
  }
  speleo::Keyframe msg;
  msg.robot_id(header.robot_id);
  msg.sequence_number(header.sequence_number);
  msg.stamp_ns(header.stamp_ns != 0 ? header.stamp_ns : now_ns());
  const geometry::PoseWire pose = kf.sensor_pose.to_wire();
  msg.sensor_pose(pose);
  msg.support(kf.mixture.support_size());
  if (encoding.components) {
    msg.components().reserve(kf.mixture.size());
    for (const gmm::Gaussian& g : kf.mixture.components()) {
      speleo::GmmComponent c;
      c.weight(g.weight);
      c.mean({g.mean.x(), g.mean.y(), g.mean.z()});
      c.cov({g.cov(0, 0), g.cov(0, 1), g.cov(0, 2), g.cov(1, 1), g.cov(1, 2), g.cov(2, 2)});
      msg.components().push_back(c);
    }
  }
  if (encoding.compact) msg.compact(gmm::encode_compact(kf));
  return msg;
}

std::string_view to_string(KeyframeRejection reason) {
  switch (reason) {
    case KeyframeRejection::kNone:
      return "none";
    case KeyframeRejection::kEmpty:
      return "empty";
    case KeyframeRejection::kTooManyComponents:
      return "too_many_components";
    case KeyframeRejection::kNonFinite:
      return "non_finite";
    case KeyframeRejection::kBadPose:
      return "bad_pose";
    case KeyframeRejection::kBadWeights:
      return "bad_weights";
    case KeyframeRejection::kNotPositiveDefinite:
      return "not_positive_definite";
    case KeyframeRejection::kBadCompact:
      return "bad_compact";
    case KeyframeRejection::kCount:
      break;
  }
  return "unknown";
}

KeyframeCheck from_message(const speleo::Keyframe& msg, const KeyframeLimits& limits) {
  const std::size_t k = msg.components().size();
  if (k == 0 && msg.compact().empty())
    return refuse(KeyframeRejection::kEmpty, "neither components nor compact bytes");
  if (k > limits.max_components) {
    return refuse(KeyframeRejection::kTooManyComponents,
                  std::to_string(k) + " components, cap " + std::to_string(limits.max_components));
  }
  if (!all_finite(msg.sensor_pose())) return refuse(KeyframeRejection::kNonFinite, "sensor pose: non-finite");

  ReceivedKeyframe received;
  received.header = {msg.robot_id(), msg.sequence_number(), msg.stamp_ns()};
  try {
    received.keyframe.sensor_pose = geometry::Pose::from_wire(msg.sensor_pose());
  } catch (const std::exception& e) {
    return refuse(KeyframeRejection::kBadPose, std::string("sensor pose: ") + e.what());
  }
  if (!msg.compact().empty()) {
    gmm::DecodeResult decoded = gmm::decode_compact(msg.compact());
    if (!decoded) return refuse(KeyframeRejection::kBadCompact, "compact bytes: " + decoded.error);
    if (decoded.value->mixture.size() > limits.max_components)
      return refuse(KeyframeRejection::kTooManyComponents, "compact bytes: over the component cap");
    if (k == 0) {
      received.keyframe = std::move(*decoded.value);
      received.from_compact = true;
    }
  }
  if (k > 0) {
    KeyframeCheck check = check_components(msg, limits, received.keyframe.mixture);
    if (check.reason != KeyframeRejection::kNone) return check;
  }
  if (received.keyframe.mixture.support_size() == 0)
    return refuse(KeyframeRejection::kEmpty, "support size 0 (no points behind the mixture)");
  KeyframeCheck ok;
  ok.value = std::move(received);
  return ok;
}

}  // namespace speleo::idl
