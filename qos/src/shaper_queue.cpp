/// @file shaper_queue.cpp
/// @brief ShaperQueue: lanes per destinations taken in turn, one copy of each waiting fragment, one waiting
/// heartbeat per reader.

#include "speleo/qos/shaper_queue.hpp"

#include <algorithm>
#include <cstring>

namespace speleo::qos {
namespace {

constexpr std::uint8_t kHeartbeatId = 0x07;  // HEARTBEAT_FRAG (0x13) names one sample: never replaced

}  // namespace

ShaperQueue::LocatorKey ShaperQueue::key_of(const eprosima::fastdds::rtps::Locator& l) {
  LocatorKey k{};
  std::memcpy(k.data(), &l.kind, 4);
  std::memcpy(k.data() + 4, &l.port, 4);
  std::memcpy(k.data() + 8, l.address, 16);
  return k;
}

bool ShaperQueue::covered(const LocatorKey& at, const SampleRef& s) const {
  // A waiting copy for every participant at that locator (no INFO_DST) or for every reader of it (reader id
  // unknown) reaches this fragment's reader too.
  for (const bool any_participant : {false, true}) {
    for (const bool any_reader : {false, true}) {
      SampleRef c = s;
      if (any_participant) c.destination = {};
      if (any_reader) c.reader = {};
      if (waiting_.count({at, c})) return true;
    }
  }
  return false;
}

bool ShaperQueue::all_waiting(const ShapedDatagram& d) const {
  for (const auto& locator : d.destinations) {
    const LocatorKey at = key_of(locator);
    for (const SampleRef& s : d.samples) {
      if (!covered(at, s)) return false;
    }
  }
  return true;
}

ShaperQueue::LaneKey ShaperQueue::lane_of(const ShapedDatagram& d) {
  LaneKey lane;
  lane.reserve(d.destinations.size());
  for (const auto& l : d.destinations) lane.push_back(key_of(l));
  return lane;
}

QueuedAs ShaperQueue::push(ShapedDatagram d, const WriterDatagram& parsed) {
  d.samples = parsed.samples;
  d.heartbeat_only.reset();
  const bool plain = !parsed.malformed && !parsed.other;
  // Only a datagram of fragments (and heartbeats) is a duplicate: a GAP, or any submessage this queue does
  // not understand, always goes. A heartbeat riding with duplicate fragments goes with them: the writer's
  // periodic heartbeat (100 ms) says the same again, and this writer's liveliness is the participant's
  // (AUTOMATIC), not its heartbeats'. Keeping such datagrams whole let the duplicates back in: the queue grew
  // by a third and a peer robot's stall watch fired in 2 of 3 outage runs (2026-12-21).
  if (plain && !d.samples.empty() && all_waiting(d)) return QueuedAs::kDuplicate;
  LaneKey key = lane_of(d);
  std::deque<ShapedDatagram>& lane = lanes_[key];
  if (plain && d.samples.empty() && parsed.heartbeats.size() == 1 &&
      parsed.heartbeats.front().submessage_id == kHeartbeatId) {
    d.heartbeat_only = parsed.heartbeats.front();
    // In the waiting one's place: readers keep hearing heartbeats at the lane's pace while a backlog drains
    // (taken to the back, a heartbeat waited behind the whole backlog and a reader missing a sample it lost
    // on the link asked for it only then: a peer robot's stall watch fired, 1 run of 2, 2026-12-21). It may
    // announce samples still waiting behind it; their repairs are dropped as duplicates.
    for (auto it = lane.rbegin(); it != lane.rend(); ++it) {
      if (it->heartbeat_only != d.heartbeat_only) continue;
      cost_ = cost_ - it->cost + d.cost;
      it->bytes = std::move(d.bytes);
      it->cost = d.cost;
      return QueuedAs::kHeartbeatReplaced;
    }
  }
  for (const LocatorKey& at : key) {
    for (const SampleRef& s : d.samples) ++waiting_[{at, s}];
  }
  if (lane.empty()) turn_.push_back(std::move(key));
  cost_ += d.cost;
  ++size_;
  lane.push_back(std::move(d));
  return QueuedAs::kAdded;
}

ShapedDatagram ShaperQueue::pop() {
  LaneKey key = std::move(turn_.front());
  turn_.pop_front();
  const auto lane = lanes_.find(key);
  ShapedDatagram d = std::move(lane->second.front());
  lane->second.pop_front();
  if (lane->second.empty()) {
    lanes_.erase(lane);
  } else {
    turn_.push_back(std::move(key));
  }
  --size_;
  cost_ -= d.cost;
  for (const auto& locator : d.destinations) {
    const LocatorKey at = key_of(locator);
    for (const SampleRef& s : d.samples) {
      const auto it = waiting_.find({at, s});
      if (it != waiting_.end() && --it->second == 0) waiting_.erase(it);
    }
  }
  return d;
}

void ShaperQueue::clear() {
  lanes_.clear();
  turn_.clear();
  waiting_.clear();
  size_ = 0;
  cost_ = 0;
}

}  // namespace speleo::qos
