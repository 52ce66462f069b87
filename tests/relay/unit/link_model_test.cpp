/// @file link_model_test.cpp
/// @brief Framing arithmetic and contact-window timelines against brute-force integration.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "speleo/relay/framing.hpp"
#include "speleo/relay/link_timeline.hpp"

namespace speleo::relay {
namespace {

TEST(Framing, PresetsAddOneHeaderPerPacket) {
  for (const char* name : {"rtps_udp_ipv4", "ccsds_prox1", "ccsds_tm_rs"}) {
    const Framing f = *framing_preset(name);
    EXPECT_EQ(wire_bytes(f, 1), 1 + f.header_bytes) << name;
    EXPECT_EQ(wire_bytes(f, f.max_payload_bytes), f.max_payload_bytes + f.header_bytes) << name;
    EXPECT_EQ(wire_bytes(f, f.max_payload_bytes + 1), f.max_payload_bytes + 1 + 2 * f.header_bytes) << name;
    // Naive: count packets one at a time.
    for (std::uint64_t p : {1ull, 1768ull, 60000ull, 123457ull}) {
      std::uint64_t left = p, packets = 0;
      while (left > 0) {
        left -= std::min<std::uint64_t>(left, f.max_payload_bytes);
        ++packets;
      }
      EXPECT_EQ(wire_bytes(f, p), p + packets * f.header_bytes) << name << " " << p;
    }
  }
  EXPECT_FALSE(framing_preset("ethernet"));
}

/// Up-time of [0, t] by stepping in 1 ms.
double brute_uptime(const LinkTimeline& tl, double t) {
  double up = 0.0;
  for (double s = 0.0005; s < t; s += 0.001) up += tl.up(s) ? 0.001 : 0.0;
  return up;
}

TEST(LinkTimeline, PeriodicWindowsMatchBruteForce) {
  HopConfig h;
  h.rate_bps = 8000.0;  // 1000 B/s
  h.contacts.period_s = 10.0;
  h.contacts.windows = {{1.0, 3.0}, {6.0, 6.5}};
  const LinkTimeline tl(h);
  for (double t : {0.5, 1.0, 2.2, 3.0, 4.0, 6.25, 9.9, 10.0, 11.5, 27.3}) {
    EXPECT_NEAR(tl.uptime(t), brute_uptime(tl, t), 2e-3) << t;
  }
  EXPECT_FALSE(tl.up(0.5));
  EXPECT_TRUE(tl.up(1.0));
  EXPECT_FALSE(tl.up(3.0));
  EXPECT_DOUBLE_EQ(tl.next_up(3.5), 6.0);
  EXPECT_DOUBLE_EQ(tl.next_up(7.0), 11.0);
  // 2500 B from t = 0: 2000 B in [1, 3), 500 B in [6, 6.5) -> done at 6.5 exactly.
  EXPECT_NEAR(tl.finish_time(0.0, 2500.0), 6.5, 1e-9);
  EXPECT_NEAR(tl.finish_time(0.0, 2600.0), 11.1, 1e-9);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 40.0), b(1.0, 9000.0);
  for (int i = 0; i < 200; ++i) {
    const double t0 = u(rng), bytes = b(rng);
    const double f = tl.finish_time(t0, bytes);
    EXPECT_NEAR(tl.capacity_bytes(t0, f), bytes, 1e-6);
    EXPECT_LT(tl.capacity_bytes(t0, f - 1e-3), bytes);
  }
}

TEST(LinkTimeline, OneShotWindowsRunOut) {
  HopConfig h;
  h.rate_bps = 8000.0;
  h.contacts.windows = {{5.0, 6.0}};
  const LinkTimeline tl(h);
  EXPECT_NEAR(tl.finish_time(0.0, 500.0), 5.5, 1e-12);
  EXPECT_TRUE(std::isinf(tl.finish_time(0.0, 1500.0)));
  EXPECT_TRUE(std::isinf(tl.next_up(6.0)));
}

TEST(LinkTimeline, AlwaysUpIsRateTimesTime) {
  HopConfig h;
  h.rate_bps = 250e3;
  const LinkTimeline tl(h);
  EXPECT_DOUBLE_EQ(tl.capacity_bytes(2.0, 10.0), 8.0 * 250e3 / 8.0);
  EXPECT_DOUBLE_EQ(tl.finish_time(3.0, 31250.0), 4.0);
}

}  // namespace
}  // namespace speleo::relay
