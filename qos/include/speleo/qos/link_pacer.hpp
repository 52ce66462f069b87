#pragma once
/// @file link_pacer.hpp
/// @brief Pacing a writer's samples to a link budget in front of DDS (issue 4): a sample is released only
/// when its bytes on the wire, added to what was released in the trailing window, stay within the budget
/// for that window, and no sooner than its slot on a fixed-rate grid (so a backlog goes out evenly, not as
/// a burst at each window start).
///
/// Why in front of the writer: Fast DDS 2.9's flow controller restarts its period when its thread wakes
/// (periods stretch 4-33 % on a loaded host), fragments a sample to the whole per-period budget and idles a
/// period holding a short tail, and counts neither UDP/IP headers nor the heartbeats it does not send: it
/// used 58-74 % of the budget (docs/benchmarks.md). The pacer keeps its own clock on a fixed grid and
/// charges each sample its computed wire cost (WireCost).
///
/// Granularity. A sample-granular pacer can guarantee "never above the budget in any window W" only by
/// leaving up to one sample's cost unused per window: at most floor(budget_W / c) samples of cost c fit.

#include <chrono>
#include <cstdint>
#include <deque>
#include <mutex>

namespace speleo::qos {

/// @brief Bytes a sample of a given serialized size costs on the link (UDP/IPv4 over RTPS, Fast DDS 2.9.1, a
/// reliable keyed writer with one matched reader). The whole-sample (DATA) case was measured on the wire
/// (docs/benchmarks.md, "paced in front of the writer"); the DATA_FRAG case (for_mtu) is not verified yet.
struct WireCost {
  /// Serialized payload bytes carried per DATA_FRAG datagram; 0 = one datagram per sample (no fragmentation).
  std::uint32_t fragment_payload_bytes = 0;
  /// Headers of the datagram carrying a whole sample (DATA).
  std::uint32_t data_datagram_bytes = 112;
  /// Headers of each DATA_FRAG datagram.
  std::uint32_t fragment_datagram_bytes = 112;
  /// A HEARTBEAT submessage in the datagram of the sample's last piece.
  std::uint32_t piggyback_bytes = 32;
  /// Separate heartbeat datagrams the writer sends per sample, and the IP bytes of each.
  std::uint32_t heartbeat_datagrams = 1;
  std::uint32_t heartbeat_datagram_bytes = 96;

  /// Wire bytes of one sample of @p payload_bytes serialized bytes (encapsulation included).
  [[nodiscard]] std::uint64_t of(std::uint64_t payload_bytes) const;
  /// The cost on a link whose IP datagrams are at most @p mtu_bytes (qos::LinkBudget::mtu_bytes).
  [[nodiscard]] static WireCost for_mtu(std::uint32_t mtu_bytes);
};

struct LinkPacerOptions {
  double bytes_per_second = 31250.0;  ///< the link budget (0.25 Mbit/s)
  /// The window over which the budget holds: bytes released in any window of this length stay within
  /// bytes_per_second x window. Must hold the largest sample's cost.
  std::chrono::milliseconds window{1000};
  /// Added to the window to absorb delivery jitter (a sample delivered late next to one delivered early).
  std::chrono::milliseconds jitter_margin{10};
  /// The fixed grid runs at this fraction of the budget (1.0: the window bound alone binds at the end).
  double grid_fraction = 1.0;

  /// @throws std::invalid_argument naming the first field out of range.
  void validate() const;
};

/// @brief Releases samples so that their wire bytes never exceed the budget over any window (see the file
/// comment). Thread-safe; reserve() is the pure computation, wait_for_slot() sleeps until the slot.
class LinkPacer {
 public:
  using Clock = std::chrono::steady_clock;
  /// @throws std::invalid_argument when the options are invalid.
  explicit LinkPacer(const LinkPacerOptions& options);

  /// @brief Books @p cost bytes at the earliest time >= @p now allowed, and returns that time. A sample
  /// whose cost exceeds one window's budget is given a window of its own (released when the trailing
  /// window is empty): it is never refused, and counted in oversize().
  [[nodiscard]] Clock::time_point reserve(std::uint64_t cost, Clock::time_point now);
  /// reserve(cost, now()) and sleep until the returned time. Returns the time waited.
  Clock::duration wait_for_slot(std::uint64_t cost);

  [[nodiscard]] std::uint64_t bytes_released() const;
  [[nodiscard]] std::uint64_t oversize() const;
  [[nodiscard]] const LinkPacerOptions& options() const { return options_; }

 private:
  struct Release {
    Clock::time_point at;
    std::uint64_t cost;
  };
  LinkPacerOptions options_;
  double window_budget_;  // bytes allowed in one window
  Clock::duration span_;  // window + jitter margin
  mutable std::mutex mutex_;
  std::deque<Release> recent_;  // releases within the trailing span, oldest first
  std::uint64_t in_span_ = 0;   // sum of recent_ costs
  Clock::time_point grid_{};    // next slot on the fixed-rate grid
  bool started_ = false;
  std::uint64_t released_ = 0, oversize_ = 0;
};

}  // namespace speleo::qos
