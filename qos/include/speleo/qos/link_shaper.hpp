#pragma once
/// @file link_shaper.hpp
/// @brief Shaping one writer's datagrams to a link budget inside the UDP transport (issue 4): a Fast DDS
/// ChainingTransport hands every datagram of that writer (DATA, DATA_FRAG, HEARTBEAT, GAP) to a queue, and
/// a shaper thread sends them, oldest first, each when its IP bytes (datagram + 28 B UDP/IPv4, once per
/// destination) fit a LinkPacer's window bound and its slot on the pacer's fixed-rate grid. The queue keeps
/// one copy of each waiting fragment and one waiting heartbeat per reader (shaper_queue.hpp: why).
///
/// Why below the writer, not only in front of it. A pacer in front of the writer releases whole samples:
/// with 4.4 KB keyframes (14 % of a 0.25 Mbit/s second) a 1 s window holds 6 or 7 of them depending on
/// where it falls, so some windows read 0.85 of the budget however the samples are timed (a window holding
/// 8 would be above it). Datagrams are the link's own unit: with samples fragmented at the link's MTU the
/// shaper fills every window to within one datagram of the budget, and it charges the bytes that really
/// leave (no model), heartbeats and repairs included.
///
/// Threads. send() never blocks a Fast DDS thread (the flow controller's thread holds the writer's mutex
/// while it sends; sleeping there would stall the participant's receive thread on the writer's ACKNACKs):
/// it copies the datagram and returns. The queue is bounded by the publisher's back-pressure
/// (wait_backlog_at_most) and by keeping no fragment twice, not here. Datagrams of other writers, and every
/// datagram once stop() was called, go straight to the socket.

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <fastdds/rtps/common/Locator.h>
#include <fastdds/rtps/transport/TransportDescriptorInterface.h>

#include "speleo/qos/link_pacer.hpp"
#include "speleo/qos/shaper_queue.hpp"

namespace eprosima::fastrtps::rtps {
class SenderResource;
}

namespace speleo::qos {

/// UDP (8) + IPv4 (20) header bytes per datagram on the link.
inline constexpr std::uint32_t kUdpIpv4HeaderBytes = 28;

/// @brief Whether the RTPS datagram @p data carries a DATA, DATA_FRAG, HEARTBEAT or GAP submessage of the
/// writer whose entity id is @p writer (the writer's 4-byte entity id, as on the wire). Malformed: false.
[[nodiscard]] bool carries_writer(const std::uint8_t* data, std::uint32_t size,
                                  const std::array<std::uint8_t, 4>& writer);

struct LinkShaperStats {
  std::uint64_t offered_bytes = 0;      ///< IP bytes of the shaped writer's datagrams ever queued
  std::uint64_t datagrams = 0;          ///< shaped datagrams sent
  std::uint64_t ip_bytes = 0;           ///< their IP bytes, once per destination
  std::uint64_t max_backlog_bytes = 0;  ///< most IP bytes ever waiting
  std::uint64_t send_failures = 0;      ///< the socket refused a shaped datagram
  std::uint64_t dropped_at_stop = 0;    ///< datagrams still queued when stop() was called
  std::uint64_t duplicates_dropped =
      0;  ///< datagrams whose every fragment was already waiting (shaper_queue.hpp)
  std::uint64_t heartbeats_replaced = 0;  ///< heartbeats that replaced the same reader's waiting one
};

/// @brief See the file comment. Thread-safe.
class LinkShaper {
 public:
  /// @throws std::invalid_argument when @p pacer is invalid.
  explicit LinkShaper(const LinkPacerOptions& pacer);
  ~LinkShaper();
  LinkShaper(const LinkShaper&) = delete;
  LinkShaper& operator=(const LinkShaper&) = delete;

  /// @brief @p udp (a UDPv4 descriptor) wrapped so that the shaped writer's datagrams go through
  /// @p shaper. The shaper must outlive the participant's sends (stop() it before deleting the participant).
  [[nodiscard]] static std::shared_ptr<eprosima::fastdds::rtps::TransportDescriptorInterface> wrap(
      std::shared_ptr<LinkShaper> shaper,
      std::shared_ptr<eprosima::fastdds::rtps::TransportDescriptorInterface> udp);

  /// Shape the datagrams of the writer with entity id @p writer from now on.
  void shape_writer(const std::array<std::uint8_t, 4>& writer);
  /// Sends nothing more (what is queued is dropped and counted); later datagrams pass straight through.
  void stop();

  /// IP bytes queued and not yet sent.
  [[nodiscard]] std::uint64_t backlog_bytes() const;
  /// Waits until at most @p bytes are queued, or @p deadline, or stop(). Returns whether they are.
  [[nodiscard]] bool wait_backlog_at_most(std::uint64_t bytes,
                                          std::chrono::steady_clock::time_point deadline) const;
  /// Waits until at least @p offered IP bytes were ever queued (the writer's samples so far have reached the
  /// shaper: a datagram's IP bytes exceed the payload it carries) and at most @p backlog are queued, or
  /// @p deadline, or stop(). Returns whether both hold.
  [[nodiscard]] bool wait_caught_up(std::uint64_t offered, std::uint64_t backlog,
                                    std::chrono::steady_clock::time_point deadline) const;
  [[nodiscard]] LinkShaperStats stats() const;
  [[nodiscard]] const LinkPacer& pacer() const { return pacer_; }

  /// @brief The transport's hook: takes a copy of the datagram when it is the shaped writer's and returns
  /// true; returns false when the caller must send it itself.
  [[nodiscard]] bool offer(eprosima::fastrtps::rtps::SenderResource* low, const std::uint8_t* data,
                           std::uint32_t size, eprosima::fastdds::rtps::LocatorsIterator* begin,
                           eprosima::fastdds::rtps::LocatorsIterator* end);

 private:
  void run();

  LinkPacer pacer_;
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::optional<std::array<std::uint8_t, 4>> writer_;
  ShaperQueue queue_;
  std::uint64_t in_flight_ = 0;  // cost of the datagram being sent
  bool stop_ = false;
  LinkShaperStats stats_;
  std::thread thread_;  // last: started after everything it uses
};

}  // namespace speleo::qos
