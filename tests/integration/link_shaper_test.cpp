/// @file link_shaper_test.cpp
/// @brief The link shaper on the real wire (issue 4): a saturating publisher whose keyframe writer's
/// datagrams are shaped (qos::LinkShaper, `pacing: {unit: datagram}`), and a receiver in another process that
/// counts every datagram of that writer (speleo-dds-probe bench-throughput runs both). Oracles: the
/// receiver's own count — every keyframe arrives once, every datagram the shaper charged arrives and nothing
/// else, byte for byte, and a datagram is never larger than the MTU (no sample left whole). Timing (how full
/// each window is) is a benchmark's business (docs/benchmarks.md), not asserted here. Domain 164.

#include <gtest/gtest.h>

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
  EXPECT_EQ(shaper["datagrams"].get<std::uint64_t>(), wire["datagrams"].get<std::uint64_t>());
  EXPECT_EQ(shaper["ip_bytes"].get<std::uint64_t>(), wire["ip_bytes"].get<std::uint64_t>());
  EXPECT_EQ(shaper["send_failures"].get<int>(), 0);
  EXPECT_EQ(wire["data"].get<int>(), 0) << "a keyframe left in one datagram, larger than the MTU";
  EXPECT_GE(wire["data_frag"].get<int>(), 4 * kCount);  // 4,064 B samples in datagrams of at most 1,200 B
  EXPECT_EQ(wire["payload_bytes"].get<double>(), kCount * u["bytes_per_keyframe"].get<double>());
  // Every datagram at most the MTU: the largest possible total is datagrams x MTU.
  EXPECT_LE(wire["ip_bytes"].get<double>(), wire["datagrams"].get<double>() * kMtu);
}

}  // namespace
}  // namespace speleo::test
