#pragma once
/// @file wire_counter.hpp
/// @brief Counting what a participant's UDP transport receives: a Fast DDS ChainingTransport around UDPv4
/// that, for every datagram, parses the RTPS submessages and adds the datagram's bytes to a per-window
/// tally when it carries user traffic (DATA, DATA_FRAG, HEARTBEAT or GAP of a user writer, i.e. a writer
/// entity id whose kind is not builtin). Discovery and liveliness (builtin endpoints) are counted apart.
///
/// Framing. `rtps_bytes` is the datagram as UDP delivers it (RTPS header + submessages); `ip_bytes` adds
/// the 8-byte UDP and 20-byte IPv4 headers of each datagram (loopback has no link-layer framing; an
/// Ethernet or radio link adds its own). `payload_bytes` (DATA/DATA_FRAG serialized payload only) is
/// counted from the same datagrams.

#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include <fastdds/rtps/transport/TransportDescriptorInterface.h>

namespace speleo::probe {

/// Per-datagram overhead below RTPS on a loopback IPv4 link: UDP (8) + IPv4 (20) headers.
inline constexpr std::uint32_t kUdpIpHeaderBytes = 28;

/// @brief Totals for one window (or the whole run).
struct WireTally {
  std::uint64_t datagrams = 0;
  std::uint64_t rtps_bytes = 0;     ///< user-traffic datagrams, RTPS header included
  std::uint64_t ip_bytes = 0;       ///< rtps_bytes + 28 per datagram
  std::uint64_t payload_bytes = 0;  ///< serialized payload carried by DATA / DATA_FRAG
  std::uint64_t data_submessages = 0, data_frag_submessages = 0, heartbeats = 0, gaps = 0;
  std::uint64_t builtin_datagrams = 0, builtin_bytes = 0;  ///< discovery, liveliness (not user traffic)

  void add(const WireTally& o);
};

/// @brief Classifies one RTPS datagram (see the file comment). Malformed input: counted as builtin.
[[nodiscard]] WireTally classify_datagram(const std::uint8_t* data, std::uint32_t size);

/// @brief Thread-safe tally of user traffic in windows of @p window since the first user datagram.
class WireCounter {
 public:
  explicit WireCounter(std::chrono::milliseconds window) : window_(window) {}
  void record(const std::uint8_t* data, std::uint32_t size);
  /// Windows since the first user datagram (index 0 starts there), and the total.
  [[nodiscard]] std::vector<WireTally> windows() const;
  [[nodiscard]] WireTally total() const;
  [[nodiscard]] std::chrono::milliseconds window() const { return window_; }
  /// Time from the first to the last user datagram.
  [[nodiscard]] double active_s() const;
  /// Every user-traffic datagram: arrival (ms since the first) and its tally.
  struct Arrival {
    double t_ms = 0.0;
    WireTally tally;
  };
  [[nodiscard]] std::vector<Arrival> arrivals() const;

 private:
  std::chrono::milliseconds window_;
  mutable std::mutex mutex_;
  bool started_ = false;
  std::chrono::steady_clock::time_point first_, last_;
  std::vector<WireTally> windows_;
  std::vector<Arrival> arrivals_;
  WireTally total_;
};

/// @brief Wraps @p udp (a UDPv4 descriptor) in a ChainingTransport that reports every received datagram to
/// @p counter, then passes it on unchanged.
[[nodiscard]] std::shared_ptr<eprosima::fastdds::rtps::TransportDescriptorInterface> counting_transport(
    std::shared_ptr<eprosima::fastdds::rtps::TransportDescriptorInterface> udp,
    std::shared_ptr<WireCounter> counter);

}  // namespace speleo::probe
