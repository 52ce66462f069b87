#pragma once
/// @file commands.hpp
/// @brief The DDS probe's subcommands: small real publishers and subscribers the integration tests run as
/// separate processes. Each prints one JSON object on stdout and returns the exit code.

#include <cstdint>
#include <filesystem>
#include <string>

#include "probe_common.hpp"

namespace speleo::probe {

struct PublishKeyframesOptions {
  CommonOptions common;
  std::size_t count = 20;
  int components = 100;
  bool compact = false;         ///< also send the compact encoding
  double rate_hz = 0.0;         ///< 0 = as fast as write() returns
  int wait_readers = 0;         ///< readers to wait for before writing (0 = write at once)
  double wait_s = 15.0;         ///< bound on waiting for readers and acknowledgements
  std::filesystem::path dump;   ///< what was written, one line per keyframe (the oracle)
  std::filesystem::path ready;  ///< written once everything is written (and acknowledged, if readers)
  double hold_s = 0.0;          ///< then stay alive this long, or until SIGTERM/SIGINT
};

struct ReceiveKeyframesOptions {
  CommonOptions common;
  std::size_t expect = 20;
  double timeout_s = 20.0;
  std::filesystem::path dump;      ///< what arrived, in arrival order
  bool until_writer_lost = false;  ///< after everything arrived, wait until the writer is noticed gone
  double lost_timeout_s = 15.0;
};

struct PublishOdometryOptions {
  CommonOptions common;
  double rate_hz = 20.0;
  double active_s = 1.0;  ///< publish this long ...
  double silent_s = 1.5;  ///< ... then stay matched but silent this long
  int wait_readers = 1;
  double wait_s = 15.0;
};

struct WatchOdometryOptions {
  CommonOptions common;
  std::uint64_t expect_misses = 5;  ///< exit once this many requested deadlines were missed
  double timeout_s = 20.0;
};

[[nodiscard]] int publish_keyframes(const PublishKeyframesOptions& options);
[[nodiscard]] int receive_keyframes(const ReceiveKeyframesOptions& options);
[[nodiscard]] int publish_odometry(const PublishOdometryOptions& options);
[[nodiscard]] int watch_odometry(const WatchOdometryOptions& options);

}  // namespace speleo::probe
