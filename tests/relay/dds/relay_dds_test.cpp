/// @file relay_dds_test.cpp
/// @brief The real-time DDS mode in real processes (speleo-relay offer -> run -> earth, UDP loopback, domain
/// 75) against the discrete-event mode (speleo-relay des) on the reference mission; the Earth station's map
/// against the offered keyframes; byte accounting across the two processes; bad config refused.

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "speleo/gmm/compact_codec.hpp"
#include "speleo/io/gmm_json.hpp"
#include "speleo/relay/offered_load.hpp"
#include "test_env.hpp"

namespace speleo::relay {
namespace {

using Key = std::pair<std::uint64_t, std::uint32_t>;  // product, chunk

std::map<Key, double> deliveries(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::map<Key, double> out;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string f[7];
    for (auto& x : f) std::getline(ss, x, ',');
    out[{std::stoull(f[1]), static_cast<std::uint32_t>(std::stoul(f[2]))}] = std::stod(f[5]);
  }
  return out;
}

std::set<std::uint64_t> dropped_products(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::set<std::uint64_t> out;
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) out.insert(std::stoull(line.substr(line.find(',') + 1)));
  return out;
}

nlohmann::json read_json(const std::filesystem::path& p) {
  return nlohmann::json::parse(test::read_file(p));
}

std::filesystem::path relay_bin() {
  return test::binary_dir() / "relay" / "speleo-relay";
}
std::filesystem::path reference() {
  return test::source_dir() / "tests" / "relay" / "reference-mission.yaml";
}

TEST(RelayDds, RealTimeAgreesWithDiscreteEventAndEarthRebuildsTheMap) {
  test::ScratchDir dir;
  const auto des = test::run_command({relay_bin(), "des", reference(), "--output", dir / "des"}, 60);
  ASSERT_EQ(des.exit_code, 0) << des.output;

  const auto now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  const std::string epoch = std::to_string(now_ns + 3'000'000'000LL);  // 3 s to start and discover
  const std::string rt = (dir / "rt").string();
  const std::vector<std::string> dds = {"--epoch-ns", epoch, "--domain", "75", "--transport", "udp"};
  auto args = [&](std::vector<std::string> a) {
    a.insert(a.end(), dds.begin(), dds.end());
    return a;
  };
  test::ChildProcess earth(args({relay_bin(), "earth", reference(), "--output", rt}), dir / "earth.log");
  test::ChildProcess relay(args({relay_bin(), "run", reference(), "--output", rt}), dir / "relay.log");
  test::ChildProcess offer(args({relay_bin(), "offer", reference()}), dir / "offer.log");
  // end_s 600 at time scale 30: 20 s of wall time after the epoch.
  const auto r = relay.wait(std::chrono::seconds(45));
  const auto e = earth.wait(std::chrono::seconds(10));
  const auto o = offer.wait(std::chrono::seconds(10));
  ASSERT_EQ(r, 0) << relay.output();
  ASSERT_EQ(e, 0) << earth.output();
  ASSERT_EQ(o, 0) << offer.output();

  // Delivered bytes and every chunk's delivery time within 1 %.
  const auto a = deliveries(dir / "des" / "earth" / "deliveries.csv");
  const auto b = deliveries(dir / "rt" / "earth" / "deliveries.csv");
  ASSERT_GT(a.size(), 50u);
  const auto des_summary = read_json(dir / "des" / "relay" / "summary.json");
  const auto rt_summary = read_json(dir / "rt" / "relay" / "summary.json");
  const auto earth_summary = read_json(dir / "rt" / "earth" / "summary.json");
  const double des_bytes = des_summary["bytes_delivered"].get<double>();
  EXPECT_NEAR(earth_summary["bytes_received"].get<double>(), des_bytes, 0.01 * des_bytes);
  std::size_t common = 0;
  for (const auto& [k, t] : a) {
    auto it = b.find(k);
    if (it == b.end()) continue;
    ++common;
    EXPECT_NEAR(it->second, t, 0.01 * t) << "product " << k.first << " chunk " << k.second;
  }
  EXPECT_GE(static_cast<double>(common), 0.99 * static_cast<double>(a.size()));
  EXPECT_EQ(rt_summary["deadline_misses"], des_summary["deadline_misses"]);

  // Accounting, relay process: every byte delivered by the last hop, queued, in transit or dropped; and the
  // Earth process received exactly what the last hop finished sending.
  const auto& hops = rt_summary["hops"];
  std::uint64_t sum = 0;
  for (const auto& h : hops) {
    EXPECT_EQ(h["bytes_offered"].get<std::uint64_t>(), h["bytes_delivered"].get<std::uint64_t>() +
                                                           h["bytes_queued"].get<std::uint64_t>() +
                                                           h["bytes_dropped"].get<std::uint64_t>());
    sum += h["bytes_dropped"].get<std::uint64_t>() + h["bytes_queued"].get<std::uint64_t>();
  }
  const std::uint64_t last_delivered = hops.back()["bytes_delivered"].get<std::uint64_t>();
  std::uint64_t transit_between = 0;
  for (std::size_t h = 0; h + 1 < hops.size(); ++h)
    transit_between += hops[h]["bytes_in_transit"].get<std::uint64_t>();
  EXPECT_EQ(rt_summary["bytes_offered"].get<std::uint64_t>(), last_delivered + sum + transit_between);
  EXPECT_EQ(earth_summary["bytes_received"].get<std::uint64_t>() +
                earth_summary["bytes_in_transit"].get<std::uint64_t>(),
            last_delivered);

  // The Earth map: every GMM product the relay did not drop, equal to what was offered (decoded).
  const auto config = load_relay_config(reference());
  const auto dropped = dropped_products(dir / "rt" / "relay" / "drops.csv");
  std::map<std::uint64_t, gmm::KeyframeGmm> expected;
  for (const Product& p : scripted_products(config, true)) {
    if ((p.data_class != DataClass::kKeyframe && p.data_class != DataClass::kMapSummary) ||
        dropped.count(p.product_id))
      continue;
    expected[p.product_id] = *gmm::decode_compact(p.payload).value;
  }
  const auto map = read_json(dir / "rt" / "earth" / "map.json");
  ASSERT_EQ(map["keyframes"].size(), expected.size());
  ASSERT_GT(expected.size(), 30u);
  for (const auto& kf : map["keyframes"]) {
    const auto id = kf["product_id"].get<std::uint64_t>();
    ASSERT_TRUE(expected.count(id)) << id;
    const gmm::KeyframeGmm got = io::parse_map_json(kf["map"].dump(), "map.json");
    const gmm::KeyframeGmm& want = expected[id];
    ASSERT_EQ(got.mixture.size(), want.mixture.size());
    for (std::size_t i = 0; i < want.mixture.size(); ++i) {
      const auto& g = got.mixture.components()[i];
      const auto& w = want.mixture.components()[i];
      EXPECT_NEAR(g.weight, w.weight, 1e-6);
      EXPECT_LT((g.mean - w.mean).norm(), 1e-5);
      EXPECT_LT((g.cov - w.cov).norm(), 1e-6);
    }
  }
}

TEST(RelayDds, BadConfigIsRefusedNamingTheField) {
  test::ScratchDir dir;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"relay:\n  hops:\n    - {name: a, rate_bps: -1}\n", "relay.hops[0].rate_bps"},
      {"relay:\n  hops:\n    - {name: a, rate_bps: 1000, contacts: {windows: [[9, 3]]}}\n",
       "relay.hops[0].contacts.windows[0]"},
      {"relay:\n  classes:\n    video: {priority: 1}\n", "unknown data class"},
      {"relay:\n  load:\n    - {class: odometry, start_s: 5, deadline_s: 1, bytes: 52}\n",
       "deadline in the past"}};
  for (const auto& [yaml, field] : cases) {
    test::write_file(dir / "bad.yaml", yaml);
    const auto r =
        test::run_command({relay_bin(), "des", (dir / "bad.yaml").string(), "--output", dir / "out"});
    EXPECT_NE(r.exit_code, 0) << yaml;
    EXPECT_NE(r.output.find(field), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("bad.yaml"), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir / "out" / "relay" / "summary.json"));
  }
}

}  // namespace
}  // namespace speleo::relay
