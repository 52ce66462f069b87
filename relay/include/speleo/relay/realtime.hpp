#pragma once
/// @file realtime.hpp
/// @brief The real-time clock over DDS, as three programs' bodies: the relay (MapProducts in, the chain,
/// one DDS writer/reader pair per hop), the Earth station (reads the last hop), and the scripted offerer
/// (a stand-in for the mothership: publishes the mission file's relay.load as MapProducts on time).
/// All three share one mission clock (epoch and time scale), passed on their command lines.

#include <atomic>
#include <filesystem>

#include "speleo/qos/participant_options.hpp"
#include "speleo/relay/dds_hops.hpp"
#include "speleo/relay/relay_config.hpp"

namespace speleo::relay {

struct RealtimeOptions {
  std::filesystem::path output;  ///< DIR: the relay writes DIR/relay/, the Earth station DIR/earth/
  qos::ParticipantOptions dds;   ///< domain and transport (link budgets are set per hop)
  MissionClock clock;
  double end_s = 0.0;  ///< stop at this mission time; 0: when *stop is set
  const std::atomic<bool>* stop = nullptr;
};

/// Each returns the process exit code; errors are printed to stderr.
[[nodiscard]] int run_relay_realtime(const RelayConfig& config, const RealtimeOptions& options);
[[nodiscard]] int run_earth_realtime(const RelayConfig& config, const RealtimeOptions& options);
[[nodiscard]] int run_offer_realtime(const RelayConfig& config, const RealtimeOptions& options);

}  // namespace speleo::relay
