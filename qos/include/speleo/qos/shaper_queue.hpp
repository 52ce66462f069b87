#pragma once
/// @file shaper_queue.hpp
/// @brief The link shaper's queue of one writer's datagrams: a lane per set of destinations, oldest first
/// within a lane and the lanes taken in turn, keeping at most one copy of each sample fragment and one
/// heartbeat per reader waiting.
///
/// Why. Fast DDS hands a datagram to the transport and counts it sent; the shaper's queue is invisible to
/// its reliability timers. Every HEARTBEAT (every 100 ms) that reaches a reader missing samples brings back
/// an ACKNACK for all of them, and the writer queues every one again. After a 60 s outage a robot with 30
/// keyframes for two readers had ~10 heartbeats a second waiting ahead of each repair, so each second of
/// queue bought ten more repairs of everything: its queue grew to 9.8 MB (390 s of its 0.2 Mbit/s link) and
/// one reader was never served (tests/multihost/fault_test.cpp, 2026-12-21). Here a datagram whose every
/// DATA / DATA_FRAG is already waiting for each of its destinations (for its reader, or for every reader
/// there: no INFO_DST, reader id unknown, as Fast DDS sends new samples) is dropped (the waiting copy goes
/// out first and is the same bytes' worth; a heartbeat riding with it is said again by the next periodic
/// one), and a heartbeat-only datagram (HEARTBEAT, not HEARTBEAT_FRAG) replaces, in its place, the one still
/// waiting for the same destinations and reader (the newer says all the older did): the queue holds at most
/// the writer's history once per reader, plus one heartbeat each.
///
/// Lanes: repairs go to one reader at a time, so with one queue a reader whose repairs were asked for second
/// heard nothing until the first reader's backlog had drained (18 s for 30 keyframes at 0.2 Mbit/s), longer
/// than its stall watch waits (10 s), and it recreated its reader, which asked for the whole history again.
/// Taking the lanes in turn (a datagram each) drains every reader's backlog at once, each in order.

#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <vector>

#include <fastdds/rtps/common/Locator.h>

#include "speleo/qos/rtps_datagram.hpp"

namespace eprosima::fastrtps::rtps {
class SenderResource;
}

namespace speleo::qos {

/// @brief One datagram to send: the bytes, where to, what it costs on the link (IP bytes x destinations).
struct ShapedDatagram {
  eprosima::fastrtps::rtps::SenderResource* low = nullptr;
  std::vector<std::uint8_t> bytes;
  std::vector<eprosima::fastdds::rtps::Locator> destinations;
  std::uint64_t cost = 0;
  // Set by ShaperQueue::push from the parsed datagram.
  std::vector<SampleRef> samples;
  std::optional<HeartbeatRef> heartbeat_only;
};

/// @brief What ShaperQueue::push did with a datagram.
enum class QueuedAs {
  kAdded,             ///< at the back of the queue
  kDuplicate,         ///< dropped: each of its fragments is already waiting for each of its destinations
  kHeartbeatReplaced  ///< its bytes replaced those of the same reader's waiting heartbeat, in its place
};

/// @brief See the file comment. Not thread-safe (the shaper locks around it).
class ShaperQueue {
 public:
  /// Queues @p d, which @p parsed describes (parse_writer_datagram of its bytes).
  [[nodiscard]] QueuedAs push(ShapedDatagram d, const WriterDatagram& parsed);
  /// The oldest datagram of the lane whose turn it is; the queue must not be empty.
  [[nodiscard]] ShapedDatagram pop();
  [[nodiscard]] bool empty() const { return size_ == 0; }
  [[nodiscard]] std::size_t size() const { return size_; }
  /// The sum of the waiting datagrams' costs.
  [[nodiscard]] std::uint64_t cost() const { return cost_; }
  void clear();

 private:
  using LocatorKey = std::array<std::uint8_t, 24>;  // kind, port, address
  using LaneKey = std::vector<LocatorKey>;          // a datagram's destinations, in its order
  using PendingKey = std::pair<LocatorKey, SampleRef>;
  [[nodiscard]] static LocatorKey key_of(const eprosima::fastdds::rtps::Locator& l);
  [[nodiscard]] static LaneKey lane_of(const ShapedDatagram& d);
  /// A copy of @p s waiting for @p at: for its reader, or for every reader or participant there.
  [[nodiscard]] bool covered(const LocatorKey& at, const SampleRef& s) const;
  [[nodiscard]] bool all_waiting(const ShapedDatagram& d) const;

  std::map<LaneKey, std::deque<ShapedDatagram>> lanes_;  // only lanes with datagrams waiting
  std::deque<LaneKey> turn_;                             // those lanes, the next to send first
  std::size_t size_ = 0;
  std::map<PendingKey, std::uint32_t> waiting_;  // fragments waiting, per destination
  std::uint64_t cost_ = 0;
};

}  // namespace speleo::qos
