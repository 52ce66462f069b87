/// @file shaper_queue_test.cpp
/// @brief qos::ShaperQueue: a fragment already waiting for every destination is dropped, a heartbeat
/// replaces the same reader's waiting one in place, a GAP always goes, each lane keeps its order and the
/// lanes take turns. Oracle of the randomized test: a plain list of what is waiting, scanned whole for every
/// decision, and the costs summed again.

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <vector>

#include "speleo/qos/shaper_queue.hpp"

namespace speleo::qos {
namespace {

using eprosima::fastdds::rtps::Locator;

[[nodiscard]] Locator locator(std::uint32_t port) {
  Locator l;
  l.kind = LOCATOR_KIND_UDPv4;
  l.port = port;
  l.address[12] = 10;
  l.address[15] = static_cast<eprosima::fastrtps::rtps::octet>(port % 200);
  return l;
}

[[nodiscard]] SampleRef fragment(std::int64_t sn, std::uint32_t first, std::uint8_t reader = 7) {
  SampleRef s;
  s.sequence = sn;
  s.first_fragment = first;
  s.reader[3] = reader;
  return s;
}

[[nodiscard]] HeartbeatRef heartbeat(std::uint8_t reader = 7) {
  HeartbeatRef h;
  h.reader[3] = reader;
  h.submessage_id = 0x07;
  return h;
}

/// A datagram tagged @p tag (its one byte) to @p ports, costing @p cost.
[[nodiscard]] ShapedDatagram datagram(std::uint8_t tag, std::vector<std::uint32_t> ports,
                                      std::uint64_t cost = 100) {
  ShapedDatagram d;
  d.bytes = {tag};
  for (const std::uint32_t p : ports) d.destinations.push_back(locator(p));
  d.cost = cost;
  return d;
}

[[nodiscard]] WriterDatagram parsed(std::vector<SampleRef> samples, std::vector<HeartbeatRef> hbs = {},
                                    bool other = false) {
  WriterDatagram w;
  w.carries_writer = true;
  w.samples = std::move(samples);
  w.heartbeats = std::move(hbs);
  w.other = other;
  return w;
}

TEST(ShaperQueue, AFragmentWaitingForEveryDestinationIsDroppedUntilItIsSent) {
  ShaperQueue q;
  EXPECT_EQ(q.push(datagram(1, {1}), parsed({fragment(5, 1)})), QueuedAs::kAdded);
  EXPECT_EQ(q.push(datagram(2, {1}), parsed({fragment(5, 1)})), QueuedAs::kDuplicate);
  EXPECT_EQ(q.push(datagram(3, {2}), parsed({fragment(5, 1)})), QueuedAs::kAdded) << "another destination";
  EXPECT_EQ(q.push(datagram(4, {1, 2}), parsed({fragment(5, 1)})), QueuedAs::kDuplicate);
  EXPECT_EQ(q.push(datagram(5, {1, 3}), parsed({fragment(5, 1)})), QueuedAs::kAdded) << "3 has none";
  EXPECT_EQ(q.push(datagram(6, {1}), parsed({fragment(5, 1), fragment(5, 2)})), QueuedAs::kAdded);
  EXPECT_EQ(q.push(datagram(7, {1}), parsed({fragment(5, 1, 9)})), QueuedAs::kAdded) << "another reader";
  EXPECT_EQ(q.size(), 5u);
  EXPECT_EQ(q.cost(), 500u);
  EXPECT_EQ(q.pop().bytes[0], 1);  // lane {1} first
  EXPECT_EQ(q.push(datagram(8, {1}), parsed({fragment(5, 1)})), QueuedAs::kDuplicate)
      << "datagram 6 still holds fragment (5, 1) for port 1";
  while (!q.empty()) (void)q.pop();
  EXPECT_EQ(q.push(datagram(9, {1}), parsed({fragment(5, 1)})), QueuedAs::kAdded) << "sent: may go again";
}

TEST(ShaperQueue, AWaitingCopyForEveryReaderAtALocatorCoversARepairForOneOfThem) {
  ShaperQueue q;
  SampleRef to_all = fragment(5, 1, 0);  // no INFO_DST, reader id unknown: a new sample to everybody
  (void)q.push(datagram(1, {1, 2}), parsed({to_all}));
  SampleRef repair = fragment(5, 1, 7);  // INFO_DST and reader 7: a repair for one reader
  repair.destination[0] = 0x01;
  EXPECT_EQ(q.push(datagram(2, {1}), parsed({repair})), QueuedAs::kDuplicate);
  SampleRef for_participant = repair;
  for_participant.reader = {};
  EXPECT_EQ(q.push(datagram(3, {2}), parsed({for_participant})), QueuedAs::kDuplicate);
  (void)q.pop();
  EXPECT_EQ(q.push(datagram(4, {1}), parsed({repair})), QueuedAs::kAdded);
  SampleRef other_reader = repair;
  other_reader.reader[3] = 9;
  EXPECT_EQ(q.push(datagram(5, {1}), parsed({other_reader})), QueuedAs::kAdded)
      << "a copy for reader 7 does not reach reader 9";
}

TEST(ShaperQueue, AGapOrAnUnknownSubmessageAlwaysGoes) {
  ShaperQueue q;
  (void)q.push(datagram(1, {1}), parsed({fragment(5, 1)}));
  EXPECT_EQ(q.push(datagram(2, {1}), parsed({fragment(5, 1)}, {}, true)), QueuedAs::kAdded);
  EXPECT_EQ(q.push(datagram(3, {1}), parsed({}, {}, true)), QueuedAs::kAdded);
  EXPECT_EQ(q.size(), 3u);
}

TEST(ShaperQueue, AHeartbeatReplacesTheSameReadersWaitingOneInItsPlace) {
  ShaperQueue q;
  (void)q.push(datagram(1, {1}, 60), parsed({}, {heartbeat()}));
  (void)q.push(datagram(2, {1}), parsed({fragment(1, 1)}));
  EXPECT_EQ(q.push(datagram(3, {1}, 64), parsed({}, {heartbeat()})), QueuedAs::kHeartbeatReplaced);
  EXPECT_EQ(q.push(datagram(4, {1}, 60), parsed({}, {heartbeat(9)})), QueuedAs::kAdded) << "another reader";
  EXPECT_EQ(q.push(datagram(5, {1, 2}, 60), parsed({}, {heartbeat()})), QueuedAs::kAdded) << "other lane";
  EXPECT_EQ(q.push(datagram(6, {1}), parsed({fragment(1, 2)}, {heartbeat()})), QueuedAs::kAdded)
      << "a heartbeat behind data is not heartbeat-only";
  EXPECT_EQ(q.size(), 5u);
  EXPECT_EQ(q.cost(), 64u + 100 + 60 + 60 + 100);
  std::vector<int> order;
  while (!q.empty()) order.push_back(q.pop().bytes[0]);
  EXPECT_EQ(order, (std::vector<int>{3, 5, 2, 4, 6})) << "the newer bytes in the older one's place";
}

TEST(ShaperQueue, FragmentHeartbeatsAreNeverReplaced) {
  ShaperQueue q;
  (void)q.push(datagram(1, {1}), parsed({fragment(5, 1)}));
  EXPECT_EQ(q.push(datagram(2, {1}), parsed({fragment(5, 1)}, {heartbeat()})), QueuedAs::kDuplicate)
      << "a heartbeat riding with duplicate fragments goes with them (the periodic one says it again)";
  HeartbeatRef frag = heartbeat();
  frag.submessage_id = 0x13;  // HEARTBEAT_FRAG: about one sample's fragments
  (void)q.push(datagram(3, {1}), parsed({}, {frag}));
  EXPECT_EQ(q.push(datagram(4, {1}), parsed({}, {frag})), QueuedAs::kAdded);
  EXPECT_EQ(q.size(), 3u);
}

TEST(ShaperQueue, LanesTakeTurnsEachInOrder) {
  ShaperQueue q;
  for (std::uint8_t i = 0; i < 4; ++i)
    (void)q.push(datagram(static_cast<std::uint8_t>(10 + i), {1}), parsed({fragment(i, 1)}));
  for (std::uint8_t i = 0; i < 2; ++i)
    (void)q.push(datagram(static_cast<std::uint8_t>(20 + i), {2}), parsed({fragment(i, 1)}));
  (void)q.push(datagram(30, {1, 2}), parsed({fragment(9, 1)}));
  std::vector<int> order;
  while (!q.empty()) order.push_back(q.pop().bytes[0]);
  EXPECT_EQ(order, (std::vector<int>{10, 20, 30, 11, 21, 12, 13}));
}

/// The rules again, on a flat list scanned whole.
struct NaiveQueue {
  std::vector<ShapedDatagram> waiting;

  /// A waiting datagram to @p at with @p s, or with s for every reader or participant there.
  [[nodiscard]] bool holds(const Locator& at, const SampleRef& s) const {
    const auto covers = [&](const SampleRef& w) {
      return w.sequence == s.sequence && w.first_fragment == s.first_fragment &&
             (w.destination == s.destination || w.destination == GuidPrefixBytes{}) &&
             (w.reader == s.reader || w.reader == EntityIdBytes{});
    };
    return std::any_of(waiting.begin(), waiting.end(), [&](const ShapedDatagram& d) {
      return std::count(d.destinations.begin(), d.destinations.end(), at) &&
             std::any_of(d.samples.begin(), d.samples.end(), covers);
    });
  }
  QueuedAs push(ShapedDatagram d, const WriterDatagram& p) {
    d.samples = p.samples;
    bool all = !p.other && !d.samples.empty();
    for (const Locator& at : d.destinations)
      for (const SampleRef& s : d.samples) all = all && holds(at, s);
    if (all) return QueuedAs::kDuplicate;
    if (!p.other && d.samples.empty() && p.heartbeats.size() == 1 && p.heartbeats[0].submessage_id == 0x07) {
      d.heartbeat_only = p.heartbeats[0];
      for (ShapedDatagram& w : waiting) {
        if (w.heartbeat_only == d.heartbeat_only && w.destinations == d.destinations) {
          w.cost = d.cost;
          w.bytes = d.bytes;
          return QueuedAs::kHeartbeatReplaced;
        }
      }
    }
    waiting.push_back(std::move(d));
    return QueuedAs::kAdded;
  }
  [[nodiscard]] std::uint64_t cost() const {
    std::uint64_t c = 0;
    for (const ShapedDatagram& d : waiting) c += d.cost;
    return c;
  }
  /// Removes @p d, which must be the oldest waiting for its destinations.
  void sent(const ShapedDatagram& d) {
    const auto it = std::find_if(waiting.begin(), waiting.end(),
                                 [&](const ShapedDatagram& w) { return w.destinations == d.destinations; });
    ASSERT_NE(it, waiting.end());
    EXPECT_EQ(it->bytes, d.bytes) << "a lane's oldest goes first";
    waiting.erase(it);
  }
};

TEST(ShaperQueue, AgreesWithAFlatListScannedWhole) {
  std::mt19937 rng(2026);
  ShaperQueue q;
  NaiveQueue naive;
  const std::vector<std::vector<std::uint32_t>> lanes = {{1}, {2}, {1, 2}, {3}};
  std::uint32_t tag = 0;
  std::map<QueuedAs, int> outcomes;
  for (int step = 0; step < 20000; ++step) {
    if (rng() % 3 == 0 && !q.empty()) {
      const ShapedDatagram d = q.pop();
      naive.sent(d);
    } else {
      ShapedDatagram d = datagram(0, lanes[rng() % lanes.size()], 50 + rng() % 100);
      d.bytes = {static_cast<std::uint8_t>(tag), static_cast<std::uint8_t>(tag >> 8),
                 static_cast<std::uint8_t>(tag >> 16)};
      ++tag;
      std::vector<SampleRef> samples;
      const unsigned n = rng() % 3;  // 0: heartbeat only
      for (unsigned i = 0; i < n; ++i) {
        samples.push_back(fragment(rng() % 6, 1 + rng() % 3, static_cast<std::uint8_t>(rng() % 2)));
        if (rng() % 2 != 0) samples.back().reader = {};
        if (rng() % 2 != 0) samples.back().destination[0] = 1;
      }
      std::vector<HeartbeatRef>
          hbs;  // heartbeat-only, or fragments with a heartbeat behind them now and then
      if (samples.empty() || rng() % 4 == 0) hbs.push_back(heartbeat(static_cast<std::uint8_t>(rng() % 2)));
      const WriterDatagram p = parsed(samples, hbs, rng() % 20 == 0);
      const QueuedAs expected = naive.push(d, p);
      ASSERT_EQ(q.push(std::move(d), p), expected) << "step " << step;
      ++outcomes[expected];
    }
    ASSERT_EQ(q.size(), naive.waiting.size()) << "step " << step;
    ASSERT_EQ(q.cost(), naive.cost()) << "step " << step;
  }
  for (const QueuedAs o : {QueuedAs::kAdded, QueuedAs::kDuplicate, QueuedAs::kHeartbeatReplaced})
    EXPECT_GT(outcomes[o], 500) << "each rule exercised: " << static_cast<int>(o);
}

}  // namespace
}  // namespace speleo::qos
