#pragma once
/// @file packet.hpp
/// @brief What the relay schedules: one chunk of one data product (a MapProduct sample), and why the relay
/// may drop one.

#include <array>
#include <cstdint>
#include <limits>
#include <string_view>
#include <vector>

#include "speleo/relay/relay_config.hpp"

namespace speleo::relay {

inline constexpr double kNoDeadline = std::numeric_limits<double>::infinity();

/// @brief One chunk of one product. Times are mission seconds.
struct Packet {
  std::uint64_t uid = 0;  ///< unique in a run: product_id * 65536 + chunk_index (see packet_uid)
  std::uint32_t source_id = 0;
  std::uint64_t product_id = 0;
  DataClass data_class = DataClass::kKeyframe;
  std::uint32_t robot_id = 0;
  std::uint64_t robot_sequence = 0;
  std::uint32_t priority = 0;  ///< 0 is most urgent
  double offered_s = 0.0;      ///< when the first hop got it
  double deadline_s = kNoDeadline;
  std::uint32_t chunk_index = 0;
  std::uint32_t chunk_count = 1;
  std::uint64_t total_bytes = 0;      ///< the whole product
  std::uint64_t payload_bytes = 0;    ///< this chunk
  std::vector<std::uint8_t> payload;  ///< the bytes (empty when a sweep simulates sizes only)
};

[[nodiscard]] constexpr std::uint64_t packet_uid(std::uint32_t source_id, std::uint64_t product_id,
                                                 std::uint32_t chunk_index) {
  return (static_cast<std::uint64_t>(source_id) << 56) ^ (product_id << 20) ^ chunk_index;
}

/// Why a packet left the relay without reaching Earth.
enum class DropReason : std::uint8_t {
  kSuperseded,           ///< a newer product of the same (source, class, robot) replaced it
  kDeadlineUnreachable,  ///< even alone on the chain it could no longer make its deadline
  kInvalid,              ///< the offered sample was malformed (real-time mode)
};
inline constexpr std::size_t kDropReasonCount = 3;
[[nodiscard]] std::string_view to_string(DropReason r);

}  // namespace speleo::relay
