/// @file framing.cpp
/// @brief Framing presets (numbers and sources in framing.hpp).

#include "speleo/relay/framing.hpp"

namespace speleo::relay {

std::optional<Framing> framing_preset(std::string_view name) {
  if (name == "rtps_udp_ipv4") return Framing{"rtps_udp_ipv4", 1404, 20 + 8 + 20 + 12 + 36};
  if (name == "ccsds_prox1") return Framing{"ccsds_prox1", 2048 - 5 - 4 - 6, 3 + 5 + 4 + 6};
  if (name == "ccsds_tm_rs") return Framing{"ccsds_tm_rs", 1115 - 6 - 6, 4 + 6 + 160 + 6};
  if (name == "none") return Framing{"none", 1u << 31, 0};
  return std::nullopt;
}

}  // namespace speleo::relay
