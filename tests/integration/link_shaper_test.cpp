/// @file link_shaper_test.cpp
/// @brief The link shaper on the real wire (issue 4): a saturating publisher whose keyframe writer's
/// datagrams are shaped (qos::LinkShaper, `pacing: {unit: datagram}`), and a receiver in another process that
/// counts every datagram of that writer (speleo-dds-probe bench-throughput runs both). Oracles: the
/// receiver's own count — every keyframe arrives once, every datagram the shaper charged arrives and nothing
/// else, byte for byte but for a heartbeat or two at the ends, and a datagram is never larger than the MTU
/// (no sample left whole). Timing (how full each window is) is a benchmark's business (docs/benchmarks.md),
/// not asserted here. Domain 164.

#include <gtest/gtest.h>

#include <cstdlib>

#include "probe_runner.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

TEST(LinkShaper, ChargesExactlyTheBytesTheReceiverCountsAndCutsSamplesToTheMtu) {
  ScratchDir dir;
  const std::filesystem::path out = dir / "shaped.json";
  constexpr int kCount = 30;
  constexpr int kMtu = 1200;
  const CommandResult r =
      run_command({probe_path().string(), "bench-throughput", "--domain", "164", "--count",
                   std::to_string(kCount), "--pace", "--shape", "--shape-mtu", std::to_string(kMtu),
                   "--fc-factor", "4", "--work-dir", dir.path().string(), "--output", out.string()},
                  120);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(read_file(out));
  const nlohmann::json& u = j["transports"]["udp"];
  ASSERT_TRUE(u["ok"].get<bool>()) << u.dump();
  EXPECT_EQ(u["received"].get<int>(), kCount);
  EXPECT_EQ(u["sequence_gaps"].get<int>(), 0);
  const nlohmann::json& pub = u["publisher"];
  EXPECT_TRUE(pub["shaped"].get<bool>()) << pub.dump();
  EXPECT_EQ(pub["write_failures"].get<int>(), 0);
  const nlohmann::json& shaper = pub["shaper"];
  const nlohmann::json& wire = u["total"];
  // The two sides stop counting at different moments: the receiver once it holds every keyframe, the
  // publisher when it reports (after every keyframe was acknowledged, before its writer is deleted), so a
  // heartbeat (one small datagram, ~100-160 B) can fall on either side of either edge: at most two such
  // either way, nothing else (a missing or extra piece of data would be a kilobyte).
  const auto sent = shaper["datagrams"].get<std::int64_t>(), seen = wire["datagrams"].get<std::int64_t>();
  const auto sent_bytes = shaper["ip_bytes"].get<std::int64_t>(),
             seen_bytes = wire["ip_bytes"].get<std::int64_t>();
  EXPECT_LE(std::abs(sent - seen), 2) << sent << " datagrams sent, " << seen << " seen";
  EXPECT_LE(std::abs(sent_bytes - seen_bytes), 2 * 200)
      << sent_bytes << " B sent, " << seen_bytes << " B seen";
  EXPECT_EQ(shaper["send_failures"].get<int>(), 0);
  EXPECT_EQ(wire["data"].get<int>(), 0) << "a keyframe left in one datagram, larger than the MTU";
  EXPECT_GE(wire["data_frag"].get<int>(), 4 * kCount);  // 4,064 B samples in datagrams of at most 1,200 B
  // Every keyframe's bytes at least once (a repair of a fragment lost in a loopback buffer comes on top).
  EXPECT_GE(wire["payload_bytes"].get<double>(), kCount * u["bytes_per_keyframe"].get<double>());
  // Every datagram at most the MTU: the largest possible total is datagrams x MTU.
  EXPECT_LE(wire["ip_bytes"].get<double>(), wire["datagrams"].get<double>() * kMtu);
}

}  // namespace
}  // namespace speleo::test
