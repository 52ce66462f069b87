#pragma once
/// @file compact_codec.hpp
/// @brief Compact wire form of a keyframe GMM: 17 bytes per component plus a 68-byte header
/// (1768 bytes for K = 100, against the paper form's 4028), at a fidelity cost far below 0.02 nats/point.
///
/// Byte layout, version 1 (all multi-byte fields little-endian, no padding):
///
/// Header, kCompactHeaderBytes = 68 bytes:
/// | offset | size | field                                                                                |
/// |--------|------|--------------------------------------------------------------------------------------|
/// | 0      | 4    | magic "SGMC" (0x53 0x47 0x4D 0x43)                                                    |
/// | 4      | 1    | version, uint8 = 1                                                                   |
/// | 5      | 1    | flags, uint8, reserved: must be 0                                                    |
/// | 6      | 2    | K, number of components, uint16, at most kMaxWireComponents                          |
/// | 8      | 4    | support size, uint32                                                                 |
/// | 12     | 24   | sensor pose, 6 float32: tx ty tz rx ry rz (geometry::Pose::to_wire()), |t| <= 1e9 m    |
/// | 36     | 12   | mean box minimum, 3 float32 (x y z, sensor frame), |x| <= kCompactMaxCoordinate     |
/// | 48     | 12   | mean box maximum, 3 float32 (x y z, sensor frame), each >= the minimum               |
/// | 60     | 4    | ln(sigma) minimum, float32, in [kCompactMinLogSigma, kCompactMaxLogSigma]            |
/// | 64     | 4    | ln(sigma) maximum, float32, >= the minimum, in the same range                        |
///
/// Then K component records of kCompactComponentBytes = 17 bytes each, at offset 68 + 17 k:
/// | offset | size | field                                                                                |
/// |--------|------|--------------------------------------------------------------------------------------|
/// | 0      | 6    | mean, 3 uint16 (x y z): m = box_min + q / 65535 * (box_max - box_min), sensor frame   |
/// | 6      | 3    | standard deviations along the three principal axes, 3 uint8:                         |
/// |        |      |   ln(sigma_j) = lns_min + q / 255 * (lns_max - lns_min)                              |
/// | 9      | 6    | principal axes as a unit quaternion R (sensor frame; column j of R is the axis of     |
/// |        |      |   sigma_j), "smallest three", one 48-bit little-endian integer:                      |
/// |        |      |   bits 0-1 index (w=0 x=1 y=2 z=3) of the dropped largest-magnitude element, which is |
/// |        |      |   non-negative and rebuilt as sqrt(1 - a^2 - b^2 - c^2); bits 2-16, 17-31, 32-46 the  |
/// |        |      |   other three elements in w x y z order, each v = q / 32767 * sqrt(2) - 1 / sqrt(2);  |
/// |        |      |   bit 47 reserved: must be 0                                                         |
/// | 15     | 2    | weight, uint16, as a fraction of the largest weight (q = round(65535 w / w_max),     |
/// |        |      |   at least 1 for any positive weight); the decoder renormalises to sum 1            |
///
/// Means and principal axes are expressed in the sensor frame (the map-frame mixture transformed by the
/// inverse of the float32-rounded sensor pose), so the quantisation box hugs what one keyframe sees; the
/// decoder transforms back to the map frame with the same pose. Covariances are rebuilt as
/// R diag(sigma^2) R^T and are always symmetric positive definite in float32 (if float rounding of a
/// very anisotropic one would break that, its small eigenvalues are floored at 1e-6 of the largest).
///
/// Total: encoded_size_bytes(K) = 68 + 17 K.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "speleo/gmm/keyframe.hpp"
#include "speleo/gmm/wire_size.hpp"

namespace speleo::gmm {

inline constexpr std::array<std::uint8_t, 4> kCompactMagic = {'S', 'G', 'M', 'C'};
inline constexpr std::uint8_t kCompactVersion = 1;
inline constexpr std::size_t kCompactHeaderBytes = 68;
inline constexpr std::size_t kCompactComponentBytes = 17;
/// Standard deviations are clamped to [1e-6 m, 1e4 m]: these are ln(1e-6) and ln(1e4) as float32.
inline constexpr float kCompactMinLogSigma = -13.8155106f;
inline constexpr float kCompactMaxLogSigma = 9.21034037f;
/// Pose translations and mean boxes are within +-1e9 m (a planet, with room): beyond it, going between the
/// map and the sensor frame in float32 can overflow (a fuzzed stream near FLT_MAX did), so neither side
/// accepts it.
inline constexpr double kCompactMaxCoordinate = 1e9;

/// @brief Exact size of the compact form for @p k components: 68 + 17 k bytes (1768 for k = 100).
[[nodiscard]] constexpr std::size_t encoded_size_bytes(std::size_t k) {
  return kCompactHeaderBytes + kCompactComponentBytes * k;
}

/// @brief Encodes @p kf in the compact form (layout above), exactly encoded_size_bytes(K) bytes.
/// @throws std::invalid_argument when K exceeds kMaxWireComponents, a number is not finite, a weight is
/// negative, or all weights are zero.
[[nodiscard]] std::vector<std::uint8_t> encode_compact(const KeyframeGmm& kf);

/// @brief Decodes the compact form. Never reads out of bounds and never throws on bad bytes: refuses a short
/// or over-long buffer, a wrong magic, version or reserved bits, K over kMaxWireComponents, non-finite or
/// out-of-range header floats, an impossible quaternion, all-zero weights, and any result that is not a
/// valid mixture (finite, symmetric positive definite covariances, weights summing to 1).
[[nodiscard]] DecodeResult decode_compact(std::span<const std::uint8_t> bytes);

}  // namespace speleo::gmm
