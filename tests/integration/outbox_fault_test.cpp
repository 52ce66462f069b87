/// @file outbox_fault_test.cpp
/// @brief A robot's outbox failing under it, then a restart, over real DDS (issue 9, label integration): a
/// publisher (speleo-dds-probe publish-keyframes with an outbox, as speleo-robot's) publishes 10 keyframes
/// whose outbox fails from the 5th on (a file-size limit on the process, the kernel's own EFBIG): "full"
/// (appends fail, the numbers are claimed in the header) or "read-only" (nothing can be written: those
/// keyframes are held back). Restarted on the same outbox, it publishes 5 more. A receiver in another
/// process, up for both lives, drops a sample whose sequence number it already accepted. Oracles: what each
/// life says it handed out (its dump) against what the receiver accepted — the same keyframes, bit for bit,
/// each once, so no number was used for two keyframes; and the second life numbers after every number the
/// first one handed out. Before the claims, the second life reused 4..8 and the receiver dropped its new
/// keyframes as duplicates. Domains 208-209.

#include <gtest/gtest.h>

#include <map>
#include <set>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "probe_runner.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

using namespace std::chrono_literals;

struct OutboxFaultCase {
  std::string fault;
  std::uint32_t domain_id;
  std::size_t first_life_out;  ///< keyframes the first life hands out (the rest held back)
};

void PrintTo(const OutboxFaultCase& c, std::ostream* out) {
  *out << c.fault << " in domain " << c.domain_id;
}

/// sequence number -> fingerprint of a dump; a number twice is a failure.
std::map<std::uint64_t, std::string> by_number(const std::filesystem::path& dump) {
  std::map<std::uint64_t, std::string> out;
  for (const std::string& line : dump_lines(dump)) {
    const nlohmann::json j = nlohmann::json::parse(line);
    const auto seq = j["sequence_number"].get<std::uint64_t>();
    EXPECT_TRUE(out.emplace(seq, j["fingerprint"].get<std::string>()).second)
        << dump << ": " << seq << " twice";
  }
  return out;
}

class OutboxFault : public ::testing::TestWithParam<OutboxFaultCase> {};

TEST_P(OutboxFault, AFailingOutboxNeverLetsARestartedPublisherReuseANumberTheReceiverHolds) {
  const OutboxFaultCase& c = GetParam();
  const DdsCase udp{"udp", c.domain_id};
  ScratchDir dir;
  const std::string outbox = (dir / "outbox.sgo").string();
  const std::size_t expected_samples = c.first_life_out + 4 + 5;  // the second life replays the 4 recorded
  ChildProcess receiver(probe_args("receive-keyframes", udp,
                                   {"--expect", std::to_string(expected_samples), "--timeout-s", "60",
                                    "--dump", (dir / "received.jsonl").string()}),
                        dir / "receiver.log");
  const auto life = [&](int n, std::vector<std::string> extra) {
    std::vector<std::string> args = {
        "--count",        n == 1 ? "10" : "5",
        "--components",   "20",
        "--outbox",       outbox,
        "--wait-readers", "1",
        "--dump",         (dir / ("life" + std::to_string(n) + ".jsonl")).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const CommandResult r = run_command(probe_args("publish-keyframes", udp, args), 60);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    const std::string line = r.output.substr(r.output.rfind("{\"acknowledged\""));
    return parse_report(line.substr(0, line.find('\n')));
  };
  const nlohmann::json first = life(1, {"--outbox-fault", c.fault, "--outbox-fault-after", "4"});
  EXPECT_EQ(first["written"], c.first_life_out) << first.dump();
  EXPECT_EQ(first["held"], 10 - c.first_life_out) << first.dump();
  const nlohmann::json second = life(2, {});
  EXPECT_EQ(second["replayed"], 4) << "only the 4 appended before the fault are in the outbox";
  EXPECT_EQ(second["held"], 0);
  ASSERT_EQ(receiver.wait(30s), std::optional<int>(0)) << receiver.output();

  const std::map<std::uint64_t, std::string> out1 = by_number(dir / "life1.jsonl"),
                                             out2 = by_number(dir / "life2.jsonl"),
                                             got = by_number(dir / "received.jsonl");
  ASSERT_EQ(out1.size(), c.first_life_out);
  ASSERT_EQ(out2.size(), 5u);
  EXPECT_GT(out2.begin()->first, out1.rbegin()->first) << "the restart numbered below a number handed out";
  std::map<std::uint64_t, std::string> sent = out1;
  sent.insert(out2.begin(), out2.end());
  EXPECT_EQ(sent.size(), out1.size() + out2.size()) << "a number handed out by both lives";
  EXPECT_EQ(got, sent) << "the receiver's keyframes are not those handed out";
}

INSTANTIATE_TEST_SUITE_P(Faults, OutboxFault,
                         ::testing::Values(OutboxFaultCase{"full", 208, 10},
                                           OutboxFaultCase{"read-only", 209, 4}),
                         [](const ::testing::TestParamInfo<OutboxFaultCase>& i) {
                           return i.param.fault == "full" ? std::string("full") : std::string("read_only");
                         });

}  // namespace
}  // namespace speleo::test
