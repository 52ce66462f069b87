#pragma once
/// @file relay_outputs.hpp
/// @brief What a relay run leaves in DIR/relay/: summary.json, hop-<name>.csv per hop, deliveries.csv and
/// drops.csv, and PNG plots of queue depth, delivered bytes against capacity, and deadline misses.
///
/// hop-<name>.csv:
/// `t_s,queue_bytes,offered_bytes,delivered_bytes,capacity_bytes,dropped_bytes,deadline_misses,
/// delivered_wire_bytes`, one row per csv_period_s; every column but queue_bytes (the queue at t_s) is the
/// increment since the row before; bytes are product (payload) bytes except capacity_bytes, the wire capacity
/// of the interval, and delivered_wire_bytes, the delivered transmissions with their framing (and ARQ
/// resends).

#include <filesystem>
#include <string_view>

#include <nlohmann/json.hpp>

#include "speleo/relay/relay_chain.hpp"

namespace speleo::relay {

/// summary.json's content. @p mode is "discrete_event" or "real_time".
[[nodiscard]] nlohmann::json relay_summary(const RelayChain& chain, std::string_view mode, double end_s);

/// Writes everything into @p dir (created; files written atomically).
/// @throws std::runtime_error when a file cannot be written.
void write_relay_outputs(const RelayChain& chain, const std::filesystem::path& dir, std::string_view mode,
                         double end_s, const nlohmann::json& extra = nlohmann::json::object());

}  // namespace speleo::relay
