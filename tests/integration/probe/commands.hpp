#pragma once
/// @file commands.hpp
/// @brief The DDS probe's subcommands: small real publishers and subscribers the integration tests run as
/// separate processes. Each prints one JSON object on stdout and returns the exit code.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "probe_common.hpp"

namespace speleo::probe {

struct PublishKeyframesOptions {
  CommonOptions common;
  std::size_t count = 20;
  int components = 100;
  bool compact = false;           ///< also send the compact encoding
  double rate_hz = 0.0;           ///< 0 = as fast as write() returns
  int wait_readers = 0;           ///< readers to wait for before writing (0 = write at once)
  double wait_s = 15.0;           ///< bound on waiting for readers and acknowledgements
  std::filesystem::path dump;     ///< what was written, one line per keyframe (the oracle)
  std::filesystem::path ready;    ///< written once everything is written (and acknowledged, if readers)
  std::filesystem::path started;  ///< written once the publisher exists (its outbox replayed or queued)
  std::filesystem::path outbox;   ///< KeyframePublisherOptions::outbox (a restart replays what it holds)
  /// A disk fault under the outbox from keyframe outbox_fault_after on: each publish runs under a file-size
  /// limit (RLIMIT_FSIZE): "full" (the outbox's size then: appends fail, claims fit) or "read-only" (0).
  std::string outbox_fault;
  std::size_t outbox_fault_after = 0;
  double hold_s = 0.0;  ///< then stay alive this long, or until SIGTERM/SIGINT
  /// When > 0: publish through a flow controller of this many bytes per link_budget_period_ms (the robot's
  /// link budget, qos::use_link_budget), asynchronously.
  std::uint32_t link_budget_bytes = 0;
  std::uint64_t link_budget_period_ms = 100;
  std::uint32_t link_mtu_bytes = 0;  ///< qos::LinkBudget::mtu_bytes (0: Fast DDS defaults)
  /// With a link budget: pace writes with a qos::LinkPacer at the budget (1 s window), and keep the Fast DDS
  /// flow controller only as a hard bound above it (fc_factor x the budget, per 1 s period).
  bool pace = false;
  double fc_factor = 1.1;
  double pace_jitter_ms = 10.0;
  /// With pace: shape the writer's datagrams (qos::LinkShaper, datagrams capped at shape_mtu IP bytes)
  /// instead of pacing whole samples.
  bool shape = false;
  std::uint32_t shape_mtu = 1000;
};

struct ReceiveKeyframesOptions {
  CommonOptions common;
  std::size_t expect = 20;
  double timeout_s = 20.0;
  std::filesystem::path dump;      ///< what arrived, in arrival order
  bool until_writer_lost = false;  ///< after everything arrived, wait until the writer is noticed gone
  double lost_timeout_s = 15.0;
  std::filesystem::path report;  ///< also write the full report (latency quantiles, wire windows) here
  bool count_wire = false;       ///< UDP: count received user-traffic datagrams per window (wire_counter.hpp)
  double window_ms = 1000.0;     ///< the counting window
};

/// bench-latency / bench-throughput: start a receiver and a publisher (this program, as separate
/// processes), collect their reports and write one results file.
struct BenchOptions {
  std::uint32_t domain_id = 50;
  std::vector<std::string> transports = {"udp", "shm"};
  std::size_t count = 2000;
  int components = 100;
  double rate_hz = 200.0;  ///< latency: publishing rate; throughput: 0 (saturating)
  std::uint32_t link_budget_bytes = 3125;
  std::uint64_t link_budget_period_ms = 100;
  std::uint32_t link_mtu_bytes = 0;
  bool pace = false;  ///< PublishKeyframesOptions::pace
  double fc_factor = 1.1;
  double pace_jitter_ms = 10.0;
  bool shape = false;  ///< PublishKeyframesOptions::shape
  std::uint32_t shape_mtu = 1000;
  double window_ms = 1000.0;
  std::filesystem::path output;
  std::filesystem::path work_dir = "/tmp";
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
[[nodiscard]] int bench_latency(const BenchOptions& options);
[[nodiscard]] int bench_throughput(const BenchOptions& options);

}  // namespace speleo::probe
