// The link model against closed forms: bytes on the wire = rate x busy time, deliveries at the running sums
// of the sizes over the rate, TBF-like drops exactly when the backlog would exceed the queue.
#include "speleo/explore/link_model.hpp"

#include <random>

#include <gtest/gtest.h>

namespace speleo::explore {
namespace {

TEST(LinkModel, CarriesExactlyRateTimesTimeWhileBacklogged) {
  LinkOptions o;
  o.rate_bytes_per_second = 31250.0;  // 0.25 Mbit/s
  LinkModel link(o);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> size(1000, 6000);
  std::vector<std::size_t> sizes;
  double total = 0.0;
  for (int i = 0; i < 300; ++i) {
    sizes.push_back(static_cast<std::size_t>(size(rng)));
    total += static_cast<double>(sizes.back());
    ASSERT_TRUE(link.offer(0.0, sizes.back(), static_cast<std::uint64_t>(i)));
  }
  ASSERT_GT(total, o.rate_bytes_per_second * 20.0);  // still backlogged after 20 s
  std::vector<Delivery> delivered;
  for (int step = 1; step <= 200; ++step) {
    const double t = 0.1 * step;
    for (const Delivery& d : link.advance(t)) delivered.push_back(d);
    EXPECT_NEAR(link.transmitted_bytes(), o.rate_bytes_per_second * t, 1e-6) << "t " << t;
  }
  // Oracle: message k is delivered at (sum of sizes 0..k) / rate, the first ones whose sum fits in 20 s.
  double sum = 0.0;
  std::size_t expected = 0;
  for (std::size_t k = 0; k < sizes.size(); ++k) {
    sum += static_cast<double>(sizes[k]);
    if (sum / o.rate_bytes_per_second > 20.0 + 1e-12) break;
    ASSERT_LT(k, delivered.size());
    EXPECT_EQ(delivered[k].id, k);
    EXPECT_NEAR(delivered[k].delivered_at, sum / o.rate_bytes_per_second, 1e-9);
    ++expected;
  }
  EXPECT_EQ(delivered.size(), expected);
  EXPECT_EQ(link.stats().dropped_messages, 0u);
}

TEST(LinkModel, IdleLinkDeliversAfterTheTransmissionTime) {
  LinkOptions o;
  o.rate_bytes_per_second = 1000.0;
  LinkModel link(o);
  EXPECT_TRUE(link.advance(5.0).empty());
  ASSERT_TRUE(link.offer(5.0, 500, 1));
  EXPECT_TRUE(link.advance(5.49).empty());
  EXPECT_NEAR(link.transmitted_bytes(), 490.0, 1e-6);
  const std::vector<Delivery> d = link.advance(5.5);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NEAR(d[0].delivered_at, 5.5, 1e-12);
  EXPECT_NEAR(link.transmitted_bytes(), 500.0, 1e-9);
  EXPECT_NEAR(link.backlog_bytes(), 0.0, 1e-9);
  EXPECT_THROW((void)link.advance(4.0), std::invalid_argument);
}

TEST(LinkModel, DropDisciplineRefusesWhatOverflowsTheQueue) {
  LinkOptions o;
  o.rate_bytes_per_second = 10000.0;
  o.discipline = LinkDiscipline::drop;
  o.queue_bytes = 3000.0;
  LinkModel link(o);
  // Oracle: replay the same arrivals against backlog = max(0, busy_until - t) x rate.
  double busy_until = 0.0, accepted = 0.0;
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> size(200, 1500);
  for (int i = 0; i < 400; ++i) {
    const double t = 0.01 * i;
    const std::size_t b = static_cast<std::size_t>(size(rng));
    const double backlog = std::max(0.0, busy_until - t) * o.rate_bytes_per_second;
    const bool fits = backlog + static_cast<double>(b) <= o.queue_bytes;
    ASSERT_EQ(link.offer(t, b, static_cast<std::uint64_t>(i)), fits) << i;
    if (fits) {
      busy_until = std::max(busy_until, t) + static_cast<double>(b) / o.rate_bytes_per_second;
      accepted += static_cast<double>(b);
    }
    (void)link.advance(t);
    ASSERT_LE(link.backlog_bytes(), o.queue_bytes + 1e-6);
  }
  EXPECT_GT(link.stats().dropped_messages, 0u);  // offered ~85 kB/s into a 10 kB/s link
  EXPECT_NEAR(link.stats().offered_bytes - link.stats().dropped_bytes, accepted, 1e-6);
  (void)link.advance(100.0);
  EXPECT_NEAR(link.stats().delivered_bytes, accepted, 1e-6);
  // Over the 4 s of arrivals the wire carried at most rate x (4 s + the queue's drain time).
  EXPECT_LE(accepted, o.rate_bytes_per_second * 4.0 + o.queue_bytes + 1e-6);
}

TEST(LinkModel, UnlimitedDeliversEverythingAtOnce) {
  LinkOptions o;
  o.discipline = LinkDiscipline::drop;
  LinkModel link(o);
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(link.offer(1.0, 1'000'000, static_cast<std::uint64_t>(i)));
  EXPECT_EQ(link.advance(1.0).size(), 10u);
  EXPECT_DOUBLE_EQ(link.transmitted_bytes(), 1e7);
}

TEST(LinkModel, RejectsBadOptions) {
  LinkOptions o;
  o.rate_bytes_per_second = 0.0;
  EXPECT_THROW(LinkModel{o}, std::invalid_argument);
  o.rate_bytes_per_second = 1.0;
  o.queue_bytes = -1.0;
  EXPECT_THROW(LinkModel{o}, std::invalid_argument);
}

}  // namespace
}  // namespace speleo::explore
