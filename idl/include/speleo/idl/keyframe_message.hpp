#pragma once
/// @file keyframe_message.hpp
/// @brief Conversion between a keyframe GMM (speleo::gmm::KeyframeGmm) and its IDL message
/// (speleo::Keyframe), with validation of received, untrusted samples.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "speleo/gmm/keyframe.hpp"
#include "speleo/idl/speleo.h"

namespace speleo::idl {

/// @brief What goes into a keyframe message besides the mixture.
struct KeyframeHeader {
  std::uint32_t robot_id = 0;
  std::uint64_t sequence_number = 0;
  std::uint64_t stamp_ns = 0;  ///< 0 = now (system clock) at conversion
};

/// @brief Which encodings of the mixture a message carries (at least one).
struct KeyframeEncoding {
  bool components = true;  ///< full float32 components (40 B each)
  bool compact = false;    ///< speleo::gmm::encode_compact bytes (68 + 17 K)
};

/// @brief Builds the message for @p kf. @throws std::invalid_argument when the mixture has more components
/// than MAX_KEYFRAME_COMPONENTS, is empty, or (compact encoding) cannot be encoded, or when @p encoding
/// selects nothing.
[[nodiscard]] speleo::Keyframe to_message(const gmm::KeyframeGmm& kf, const KeyframeHeader& header,
                                          const KeyframeEncoding& encoding = {});

/// Why a received keyframe was refused.
enum class KeyframeRejection : std::uint8_t {
  kNone = 0,
  kEmpty,                ///< no components and no compact bytes
  kTooManyComponents,    ///< more than the receiver's cap
  kNonFinite,            ///< a NaN or infinity anywhere
  kBadPose,              ///< sensor pose not a valid rigid transform
  kBadWeights,           ///< a negative weight, or weights not summing to 1
  kNotPositiveDefinite,  ///< a covariance that is not symmetric positive definite
  kBadCompact,           ///< compact bytes that do not decode
  kCount                 ///< number of reasons (array size)
};
inline constexpr std::size_t kKeyframeRejectionCount = static_cast<std::size_t>(KeyframeRejection::kCount);

/// Short stable name ("non_finite", ...) used as a JSON key.
[[nodiscard]] std::string_view to_string(KeyframeRejection reason);

/// @brief Limits a receiver applies.
struct KeyframeLimits {
  std::size_t max_components = speleo::MAX_KEYFRAME_COMPONENTS;
  double weight_tolerance = 1e-3;  ///< |sum of weights - 1| allowed
};

/// @brief A validated keyframe and where it came from.
struct ReceivedKeyframe {
  KeyframeHeader header;
  gmm::KeyframeGmm keyframe;  ///< in the sender's map frame
  bool from_compact = false;  ///< decoded from the compact bytes (no full components sent)
};

/// @brief The outcome of checking a received message: a keyframe, or the reason and a one-line message.
struct KeyframeCheck {
  std::optional<ReceivedKeyframe> value;
  KeyframeRejection reason = KeyframeRejection::kNone;
  std::string error;

  [[nodiscard]] bool ok() const { return value.has_value(); }
  [[nodiscard]] explicit operator bool() const { return ok(); }
};

/// @brief Validates @p msg and converts it; never throws on bad content. When both encodings are present
/// the full components are used and the compact bytes must still decode.
[[nodiscard]] KeyframeCheck from_message(const speleo::Keyframe& msg, const KeyframeLimits& limits = {});

}  // namespace speleo::idl
