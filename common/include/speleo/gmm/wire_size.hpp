#pragma once
/// @file wire_size.hpp
/// @brief The paper's wire form of a keyframe GMM (10 float32 per component, 6-float pose, uint32 support),
/// its size formula, and a real little-endian encoder/decoder of that form.
///
/// Byte layout of the paper form (all little-endian, no padding, no magic, no count: K comes from the
/// length):
///
/// | offset        | size | field                                                                 |
/// |---------------|------|-----------------------------------------------------------------------|
/// | 0             | 4    | support size, uint32                                                  |
/// | 4             | 24   | sensor pose, 6 float32: tx ty tz rx ry rz (geometry::Pose::to_wire()) |
/// | 28 + 40 k     | 40   | component k: 10 float32, in this order:                               |
/// |               |      |   weight, mean x y z, covariance xx xy xz yy yz zz (upper triangle)   |
///
/// Total: paper_bytes(K) = 40 K + 28 (4028 bytes for K = 100, the paper's §3.1 figure). Means, covariances
/// and the pose are in the publishing robot's map frame, as in KeyframeGmm.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "speleo/gmm/keyframe.hpp"

namespace speleo::gmm {

/// Bytes of the paper form before the components: support (uint32) + pose (6 float32).
inline constexpr std::size_t kPaperHeaderBytes = 4 + 6 * 4;
/// Bytes per component in the paper form: 10 float32.
inline constexpr std::size_t kPaperComponentBytes = 10 * 4;
/// Most components any Speleo wire decoder accepts (paper and compact forms); encoders refuse more.
inline constexpr std::size_t kMaxWireComponents = 4096;

/// @brief Size of the paper's wire form for @p k components: 40 k + 28 bytes.
[[nodiscard]] constexpr std::size_t paper_bytes(std::size_t k) {
  return kPaperComponentBytes * k + kPaperHeaderBytes;
}

/// @brief Outcome of decoding untrusted bytes: a keyframe, or a one-line reason it was refused.
struct DecodeResult {
  std::optional<KeyframeGmm> value;  ///< set on success
  std::string error;                 ///< empty on success; what was wrong otherwise

  [[nodiscard]] bool ok() const { return value.has_value(); }
  [[nodiscard]] explicit operator bool() const { return ok(); }
};

/// @brief Encodes @p kf in the paper's form (layout above), exactly paper_bytes(K) bytes.
/// @throws std::invalid_argument when K exceeds kMaxWireComponents.
[[nodiscard]] std::vector<std::uint8_t> encode_paper(const KeyframeGmm& kf);

/// @brief Decodes the paper's form. Never reads out of bounds and never throws on bad bytes: refuses a length
/// that is not 40 K + 28, K over kMaxWireComponents, non-finite numbers, a bad pose, negative weights,
/// weights not summing to 1 within 1e-3, and covariances that are not positive definite.
[[nodiscard]] DecodeResult decode_paper(std::span<const std::uint8_t> bytes);

}  // namespace speleo::gmm
