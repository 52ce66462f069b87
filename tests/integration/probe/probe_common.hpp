#pragma once
/// @file probe_common.hpp
/// @brief What the DDS probe's subcommands share: options, signals, synthetic keyframes, dumps, JSON.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "speleo/gmm/keyframe.hpp"
#include "speleo/idl/speleo.h"
#include "speleo/qos/participant_options.hpp"

namespace speleo::probe {

/// Options every subcommand takes.
struct CommonOptions {
  std::uint32_t domain_id = 40;
  std::string transport = "udp";
  std::uint32_t robot_id = 1;
};

[[nodiscard]] qos::ParticipantOptions participant_options(const CommonOptions& common,
                                                          const std::string& name);

/// Blocks SIGINT and SIGTERM in this thread (call first in main, before any DDS thread starts, so every
/// thread inherits the mask); wait_for_stop_signal() then receives them synchronously.
void block_stop_signals();
/// Waits up to @p timeout for SIGINT/SIGTERM; returns whether one came.
[[nodiscard]] bool wait_for_stop_signal(std::chrono::milliseconds timeout);

/// Nanoseconds since the Unix epoch, system clock (the clock Keyframe.stamp_ns uses).
[[nodiscard]] std::uint64_t now_ns();
[[nodiscard]] std::chrono::milliseconds seconds(double s);

/// @p count keyframes of about @p components components: one GMM fitted (speleo::gmm::fit_gmm) to the
/// synthetic tunnel's depth frame, then seen from a sensor flying 0.5 m further along the tunnel per
/// keyframe (mixture and pose transformed into the robot's map frame).
[[nodiscard]] std::vector<gmm::KeyframeGmm> synthetic_keyframes(std::size_t count, int components);

/// Every field of @p msg, floats by their bit patterns, as hex: equal strings mean bit-exact samples.
[[nodiscard]] std::string fingerprint(const speleo::Keyframe& msg);

/// One JSON object per line: {"robot_id", "sequence_number", "fingerprint"}.
void append_dump_line(std::ofstream& out, const speleo::Keyframe& msg);

/// Writes @p text to @p path atomically (temporary file, then rename).
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

/// p-quantile (0..1) of @p values (nearest rank); NaN when empty.
[[nodiscard]] double quantile(std::vector<double> values, double p);

}  // namespace speleo::probe
