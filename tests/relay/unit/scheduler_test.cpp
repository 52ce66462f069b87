/// @file scheduler_test.cpp
/// @brief The one scheduler against offline oracles: EDF feasibility (Jackson's rule) and the offline EDF
/// schedule's misses, a naive non-preemptive EDF simulation for staggered releases, supersession, goodput,
/// and byte accounting.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include "speleo/relay/discrete_event.hpp"
#include "speleo/relay/framing.hpp"

namespace speleo::relay {
namespace {

RelayConfig one_hop(double rate_bps, double delay_s, const char* framing = "rtps_udp_ipv4") {
  RelayConfig c = default_relay_config();
  HopConfig h;
  h.name = "only";
  h.rate_bps = rate_bps;
  h.delay_s = delay_s;
  h.framing = *framing_preset(framing);
  c.hops = {h};
  for (auto& k : c.classes) k = {0, 0.0, false};
  return c;
}

Product product(std::uint64_t id, DataClass c, double at, double deadline, std::uint64_t bytes,
                std::uint32_t robot = 1) {
  Product p;
  p.source_id = 1;
  p.product_id = id;
  p.data_class = c;
  p.robot_id = robot;
  p.offered_s = at;
  p.deadline_s = deadline;
  p.bytes = bytes;
  return p;
}

struct Job {
  std::uint64_t id;
  double release, deadline;
  std::uint64_t bytes;
};

/// Offline EDF with rejection, naive: at each decision instant take the released job with the earliest
/// deadline (ties: lower id); a job that would finish after its deadline is rejected (a miss).
std::set<std::uint64_t> offline_edf_misses(std::vector<Job> jobs, double rate_Bps, std::uint32_t header,
                                           std::uint32_t mtu, double delay,
                                           std::map<std::uint64_t, double>* done) {
  std::set<std::uint64_t> misses;
  std::vector<bool> taken(jobs.size(), false);
  double t = 0.0;
  for (std::size_t left = jobs.size(); left > 0;) {
    int best = -1;
    double next_release = INFINITY;
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      if (taken[i]) continue;
      if (jobs[i].release <= t) {
        if (best < 0 || jobs[i].deadline < jobs[best].deadline) best = static_cast<int>(i);
      } else {
        next_release = std::min(next_release, jobs[i].release);
      }
    }
    if (best < 0) {
      t = next_release;
      continue;
    }
    taken[best] = true;
    --left;
    const std::uint64_t packets = (jobs[best].bytes + mtu - 1) / mtu;
    const double finish = t + static_cast<double>(jobs[best].bytes + packets * header) / rate_Bps;
    if (finish + delay > jobs[best].deadline) {
      misses.insert(jobs[best].id);
    } else {
      t = finish;
      if (done) (*done)[jobs[best].id] = finish + delay;
    }
  }
  return misses;
}

/// Jackson's rule: jobs all released at 0 are feasible iff EDF order meets every deadline.
bool edf_feasible(std::vector<Job> jobs, double rate_Bps, std::uint32_t header, std::uint32_t mtu,
                  double delay) {
  std::stable_sort(jobs.begin(), jobs.end(),
                   [](const Job& a, const Job& b) { return a.deadline < b.deadline; });
  double t = 0.0;
  for (const Job& j : jobs) {
    t += static_cast<double>(j.bytes + ((j.bytes + mtu - 1) / mtu) * header) / rate_Bps;
    if (t + delay > j.deadline) return false;
  }
  return true;
}

std::set<std::uint64_t> chain_misses(const RelayChain& chain) {
  std::set<std::uint64_t> out;
  for (const auto& d : chain.drops()) {
    if (d.reason == DropReason::kDeadlineUnreachable) out.insert(d.product_id);
  }
  for (const auto& d : chain.deliveries()) {
    if (d.late) out.insert(d.product_id);
  }
  return out;
}

TEST(Scheduler, FeasibleLoadsMissNothingAndInfeasibleMissExactlyWhatOfflineEdfMisses) {
  const double rate = 250e3, delay = 3.0;
  const Framing f = *framing_preset("rtps_udp_ipv4");
  std::mt19937_64 rng(42);
  int feasible_cases = 0, infeasible_cases = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 5 + static_cast<int>(rng() % 30);
    std::uniform_int_distribution<std::uint64_t> size(100, 40000);
    std::vector<Job> jobs;
    double total = 0.0;
    for (int i = 0; i < n; ++i) {
      jobs.push_back({static_cast<std::uint64_t>(i), 0.0, 0.0, size(rng)});
      total += static_cast<double>(wire_bytes(f, jobs.back().bytes)) / (rate / 8.0);
    }
    const double slack = 0.3 + 0.1 * (trial % 12);  // below and above 1: both outcomes
    std::uniform_real_distribution<double> dl(0.2, 1.0);
    for (auto& j : jobs) j.deadline = delay + slack * total * dl(rng) + 1e-3;
    RelayChain chain(one_hop(rate, delay), true);
    std::vector<Product> offered;
    for (const auto& j : jobs)
      offered.push_back(product(j.id, DataClass::kKeyframe, 0.0, j.deadline, j.bytes));
    run_discrete_event(chain, offered);
    std::map<std::uint64_t, double> done;
    const auto oracle =
        offline_edf_misses(jobs, rate / 8.0, f.header_bytes, f.max_payload_bytes, delay, &done);
    const bool feasible = edf_feasible(jobs, rate / 8.0, f.header_bytes, f.max_payload_bytes, delay);
    EXPECT_EQ(feasible, oracle.empty());
    if (feasible) {
      ++feasible_cases;
      EXPECT_EQ(chain.stats()[0].deadline_misses, 0u) << "trial " << trial;
    } else {
      ++infeasible_cases;
    }
    EXPECT_EQ(chain_misses(chain), oracle) << "trial " << trial;
    EXPECT_EQ(chain.stats()[0].deadline_misses, oracle.size());
    for (const auto& d : chain.deliveries()) EXPECT_NEAR(d.t_s, done.at(d.product_id), 1e-6);
  }
  EXPECT_GT(feasible_cases, 5);
  EXPECT_GT(infeasible_cases, 5);
}

TEST(Scheduler, StaggeredReleasesFollowTheNaiveNonPreemptiveEdf) {
  const double rate = 100e3, delay = 0.5;
  const Framing f = *framing_preset("rtps_udp_ipv4");
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<Job> jobs;
    std::uniform_real_distribution<double> rel(0.0, 20.0), dl(0.5, 8.0);
    std::uniform_int_distribution<std::uint64_t> size(500, 30000);
    for (int i = 0; i < 25; ++i) {
      const double r = rel(rng);
      jobs.push_back({static_cast<std::uint64_t>(i), r, r + dl(rng), size(rng)});
    }
    std::vector<Job> by_time = jobs;
    std::stable_sort(by_time.begin(), by_time.end(),
                     [](const Job& a, const Job& b) { return a.release < b.release; });
    std::vector<Product> offered;
    for (const auto& j : by_time)
      offered.push_back(product(j.id, DataClass::kKeyframe, j.release, j.deadline, j.bytes));
    RelayChain chain(one_hop(rate, delay), true);
    run_discrete_event(chain, offered);
    std::map<std::uint64_t, double> done;
    EXPECT_EQ(chain_misses(chain),
              offline_edf_misses(jobs, rate / 8.0, f.header_bytes, f.max_payload_bytes, delay, &done))
        << "trial " << trial;
    for (const auto& d : chain.deliveries()) EXPECT_NEAR(d.t_s, done.at(d.product_id), 1e-6);
  }
}

TEST(Scheduler, PriorityBeforeDeadline) {
  RelayConfig c = one_hop(8000.0, 0.0, "none");
  c.classes[static_cast<std::size_t>(DataClass::kOdometry)].priority = 0;
  c.classes[static_cast<std::size_t>(DataClass::kKeyframe)].priority = 1;
  RelayChain chain(c, true);
  // A keyframe with the earlier deadline, odometry with a later one but higher priority, both at t = 0.
  run_discrete_event(chain, {product(0, DataClass::kKeyframe, 0.0, 100.0, 1000),
                             product(1, DataClass::kOdometry, 0.0, 200.0, 1000)});
  ASSERT_EQ(chain.deliveries().size(), 2u);
  EXPECT_EQ(chain.deliveries()[0].product_id, 1u);
  EXPECT_DOUBLE_EQ(chain.deliveries()[0].t_s, 1.0);
  EXPECT_DOUBLE_EQ(chain.deliveries()[1].t_s, 2.0);
}

TEST(Scheduler, NewerSummarySupersedesQueuedOlderOne) {
  RelayConfig c = one_hop(8000.0, 0.0, "none");  // 1000 B/s
  c.classes[static_cast<std::size_t>(DataClass::kMapSummary)] = {1, 0.0, true};
  RelayChain chain(c, true);
  run_discrete_event(chain, {product(0, DataClass::kKeyframe, 0.0, kNoDeadline, 10000),  // busy until 10 s
                             product(1, DataClass::kMapSummary, 1.0, kNoDeadline, 3000),
                             product(2, DataClass::kMapSummary, 2.0, kNoDeadline, 3000),
                             product(3, DataClass::kMapSummary, 3.0, kNoDeadline, 3000),
                             product(4, DataClass::kMapSummary, 4.0, kNoDeadline, 3000, 2)});  // other robot
  std::set<std::uint64_t> superseded, delivered;
  for (const auto& d : chain.drops()) {
    EXPECT_EQ(d.reason, DropReason::kSuperseded);
    superseded.insert(d.product_id);
  }
  for (const auto& d : chain.deliveries()) delivered.insert(d.product_id);
  EXPECT_EQ(superseded, (std::set<std::uint64_t>{1, 2}));
  EXPECT_EQ(delivered, (std::set<std::uint64_t>{0, 3, 4}));
  EXPECT_EQ(chain.stats()[0].dropped_bytes[static_cast<std::size_t>(DropReason::kSuperseded)], 6000u);
  EXPECT_EQ(chain.stats()[0].deadline_misses, 0u);
}

TEST(Scheduler, GoodputFillsTheContactWindowsWhileTheQueueIsNotEmpty) {
  RelayConfig c = default_relay_config();  // surface -> orbiter 8 min per sol, orbiter -> Earth
  c.hops.resize(1);                        // alone, so Earth sees when the hop finished
  std::vector<Product> offered;
  for (std::uint64_t i = 0; i < 200; ++i)
    offered.push_back(product(i, DataClass::kOgChanges, 0.0, kNoDeadline, 200000));
  RelayChain chain(c, true);
  run_discrete_event(chain, offered);
  ASSERT_EQ(chain.bytes_delivered(), 200u * 200000u);
  // Independent: the first hop's wire bytes over its capacity from 0 to its last transmission's end.
  double last = 0.0;
  for (const auto& d : chain.deliveries()) last = std::max(last, d.t_s);
  const double hop0_end = last;
  const Framing& f0 = c.hops[0].framing;
  double wire0 = 0.0;
  for (const auto& p : offered) {
    for (const auto& k : chunk_product(p, c)) wire0 += static_cast<double>(wire_bytes(f0, k.payload_bytes));
  }
  EXPECT_GT(hop0_end, 88775.0);  // needs more than one sol: the windows matter
  EXPECT_GE(wire0 / chain.timeline(0).capacity_bytes(0.0, hop0_end), 0.95);
  for (std::size_t h = 0; h < c.hops.size(); ++h) {
    const HopStats& s = chain.stats()[h];
    EXPECT_GE(static_cast<double>(s.wire_bytes) / s.busy_capacity_bytes, 0.95) << h;
    EXPECT_LE(static_cast<double>(s.wire_bytes) / s.busy_capacity_bytes, 1.0 + 1e-9) << h;
  }
}

TEST(Scheduler, EveryByteIsDeliveredQueuedInTransitOrDroppedWithAReason) {
  RelayConfig c = default_relay_config(true);
  c.hops[0].loss = 0.05;
  c.hops[0].seed = 11;
  c.hops[2].loss = 0.02;
  c.classes[static_cast<std::size_t>(DataClass::kMapSummary)] = {1, 3000.0, true};
  c.classes[static_cast<std::size_t>(DataClass::kOdometry)] = {2, 200.0, true};
  std::mt19937_64 rng(5);
  std::vector<Product> offered;
  std::uniform_int_distribution<std::uint64_t> size(100, 150000);
  for (std::uint64_t i = 0; i < 400; ++i) {
    const auto cls = static_cast<DataClass>(rng() % 3);
    const double at = static_cast<double>(i) * 2.0;
    const double rel = c.of(cls).deadline_s;
    offered.push_back(product(i, cls, at, rel > 0 ? at + rel : (i % 4 == 0 ? at + 900.0 : kNoDeadline),
                              size(rng), 1 + static_cast<std::uint32_t>(rng() % 2)));
  }
  for (double end : {500.0, 2000.0, 0.0}) {
    RelayChain chain(c, true);
    run_discrete_event(chain, offered, end);
    std::uint64_t offered_bytes = 0;
    for (const auto& p : offered) offered_bytes += p.offered_s <= (end > 0 ? end : 1e18) ? p.bytes : 0;
    EXPECT_EQ(chain.bytes_offered(), offered_bytes);
    std::uint64_t dropped = 0, queued = 0, transit = 0, from_drop_log = 0, from_delivery_log = 0;
    for (std::size_t h = 0; h < chain.stats().size(); ++h) {
      const HopStats& s = chain.stats()[h];
      EXPECT_EQ(s.offered_bytes, s.delivered_bytes + s.queued_bytes + s.dropped_total()) << h;
      if (h + 1 < chain.stats().size()) {
        EXPECT_EQ(s.delivered_bytes, chain.stats()[h + 1].offered_bytes + s.in_transit_bytes) << h;
      }
      dropped += s.dropped_total();
      queued += s.queued_bytes;
      transit += s.in_transit_bytes;
    }
    for (const auto& d : chain.drops()) from_drop_log += d.bytes;
    for (const auto& d : chain.deliveries()) from_delivery_log += d.bytes;
    EXPECT_EQ(from_drop_log, dropped);
    EXPECT_EQ(from_delivery_log, chain.bytes_delivered());
    EXPECT_EQ(offered_bytes, chain.bytes_delivered() + queued + transit + dropped) << "end " << end;
    EXPECT_GT(dropped, 0u);
    if (end == 0.0) {
      EXPECT_EQ(queued + transit, 0u);
    } else {
      EXPECT_GT(queued + transit, 0u);
    }
  }
}

TEST(Scheduler, SameInputSameRun) {
  RelayConfig c = default_relay_config(true);
  c.hops[1].loss = 0.1;
  std::vector<Product> offered;
  for (std::uint64_t i = 0; i < 50; ++i)
    offered.push_back(product(i, DataClass::kKeyframe, i * 3.0, kNoDeadline, 5000 + 100 * i));
  RelayChain a(c, true), b(c, true);
  run_discrete_event(a, offered);
  run_discrete_event(b, offered);
  ASSERT_EQ(a.deliveries().size(), b.deliveries().size());
  for (std::size_t i = 0; i < a.deliveries().size(); ++i)
    EXPECT_EQ(a.deliveries()[i].t_s, b.deliveries()[i].t_s);
  std::uint64_t no_loss = 0;
  for (const auto& p : offered) {
    for (const auto& k : chunk_product(p, c)) no_loss += wire_bytes(c.hops[1].framing, k.payload_bytes);
  }
  EXPECT_GT(a.stats()[1].wire_bytes, no_loss);  // 10 % loss: packets were sent again
  EXPECT_EQ(a.stats()[0].wire_bytes, [&] {      // no loss on the first hop: framing only
    std::uint64_t w = 0;
    for (const auto& p : offered) {
      for (const auto& k : chunk_product(p, c)) w += wire_bytes(c.hops[0].framing, k.payload_bytes);
    }
    return w;
  }());
}

}  // namespace
}  // namespace speleo::relay
