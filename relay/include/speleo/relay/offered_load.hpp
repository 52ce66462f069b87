#pragma once
/// @file offered_load.hpp
/// @brief Products offered to the relay: cutting a product into chunks, the scripted load of a mission file
/// (`relay.load`), and the deterministic payloads the scripted load carries (real compact GMM encodings for
/// the GMM classes, so the Earth station can decode and compare them).

#include <cstdint>
#include <vector>

#include "speleo/gmm/keyframe.hpp"
#include "speleo/relay/packet.hpp"

namespace speleo::relay {

/// @brief One offered product before chunking.
struct Product {
  std::uint32_t source_id = 0;
  std::uint64_t product_id = 0;
  DataClass data_class = DataClass::kKeyframe;
  std::uint32_t robot_id = 0;
  std::uint64_t robot_sequence = 0;
  double offered_s = 0.0;
  double deadline_s = kNoDeadline;  ///< absolute mission time
  std::uint64_t bytes = 0;
  std::vector<std::uint8_t> payload;  ///< empty: sizes only
};

/// Cuts @p product into chunks of at most @p chunk_bytes (priority from @p config's class).
[[nodiscard]] std::vector<Packet> chunk_product(const Product& product, const RelayConfig& config);

/// The scripted load of @p config, in offer order (time, then generator), product ids 0, 1, 2, ...;
/// payloads filled when @p with_payload. Deadlines: the generator's absolute one, else the class's relative
/// one, else none.
[[nodiscard]] std::vector<Product> scripted_products(const RelayConfig& config, bool with_payload,
                                                     std::uint32_t source_id = 1);

/// The deterministic test keyframe of (@p robot_id, @p sequence) with @p components Gaussians.
[[nodiscard]] gmm::KeyframeGmm test_keyframe(std::uint32_t robot_id, std::uint64_t sequence,
                                             std::size_t components);
/// The payload a scripted product of (@p c, @p robot_id, @p sequence, @p bytes) carries.
[[nodiscard]] std::vector<std::uint8_t> test_payload(DataClass c, std::uint32_t robot_id,
                                                     std::uint64_t sequence, std::uint64_t bytes);

}  // namespace speleo::relay
