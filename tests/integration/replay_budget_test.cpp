/// @file replay_budget_test.cpp
/// @brief A restarted robot's replay keeps its link budget (issue 9, label integration): a
/// publisher (speleo-dds-probe publish-keyframes with an outbox, as speleo-robot's) writes 30 keyframes
/// with nobody listening and exits; restarted on the same outbox under a link budget of 3,125 B per 100 ms,
/// it writes them again and 5 new ones; a receiver is started only once it runs. The receiver in another
/// process counts every datagram of the writer per 1 s window (wire_counter.hpp). Oracles: the receiver's
/// count — every one of the 35 keyframes arrives, and no window carries more than the budget's 31,250 IP
/// bytes — for each link-budget mode: the flow controller alone, whole-sample pacing, datagram shaping.
/// Before the fix, whole-sample pacing released the replay into a writer with no reader yet and that history
/// then went out at the flow controller's bound when the receiver matched (35 kB in its first second, two
/// runs of two). Domains 201-203.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "child_process.hpp"
#include "probe_runner.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

using namespace std::chrono_literals;

constexpr int kBefore = 30;  // keyframes of the first life, all in the outbox
constexpr int kAfter = 5;    // new keyframes of the restarted life
constexpr std::uint32_t kBudgetBytes = 3125;
constexpr std::uint32_t kBudgetPeriodMs = 100;

struct BudgetMode {
  std::string name;
  std::uint32_t domain_id;
  std::vector<std::string> flags;  ///< publish-keyframes options beyond the link budget
};

void PrintTo(const BudgetMode& m, std::ostream* out) {
  *out << m.name << " in domain " << m.domain_id;
}

class ReplayBudget : public ::testing::TestWithParam<BudgetMode> {};

TEST_P(ReplayBudget, ARestartedPublishersReplayAndNewKeyframesStayWithinTheLinkBudgetInEveryWindow) {
  const BudgetMode& mode = GetParam();
  const DdsCase udp{"udp", mode.domain_id};
  ScratchDir dir;
  const std::string outbox = (dir / "outbox.sgo").string();
  const CommandResult first = run_command(
      probe_args("publish-keyframes", udp, {"--count", std::to_string(kBefore), "--outbox", outbox}), 60);
  ASSERT_EQ(first.exit_code, 0) << first.output;

  // Restarted before anybody listens (the mothership comes later): its replay must wait for a reader.
  const std::filesystem::path started = dir / "started.json", report = dir / "wire.json";
  std::vector<std::string> args = {"--count",
                                   std::to_string(kAfter),
                                   "--outbox",
                                   outbox,
                                   "--started-file",
                                   started.string(),
                                   "--link-budget-bytes",
                                   std::to_string(kBudgetBytes),
                                   "--link-budget-period-ms",
                                   std::to_string(kBudgetPeriodMs),
                                   "--wait-readers",
                                   "1",
                                   "--wait-s",
                                   "45"};
  args.insert(args.end(), mode.flags.begin(), mode.flags.end());
  ChildProcess restarted(probe_args("publish-keyframes", udp, args), dir / "restarted.log");
  ASSERT_TRUE(wait_for_file(started, 20s)) << restarted.output();
  ChildProcess receiver(probe_args("receive-keyframes", udp,
                                   {"--expect", std::to_string(kBefore + kAfter), "--timeout-s", "45",
                                    "--count-wire", "--window-ms", "1000", "--report", report.string()}),
                        dir / "receiver.log");
  ASSERT_EQ(restarted.wait(50s), std::optional<int>(0)) << restarted.output();
  ASSERT_EQ(receiver.wait(30s), std::optional<int>(0)) << receiver.output();

  const nlohmann::json pub = parse_report(restarted.last_line());
  EXPECT_EQ(pub["replayed"], kBefore) << pub.dump();
  EXPECT_EQ(pub["write_failures"], 0) << pub.dump();
  const nlohmann::json got = nlohmann::json::parse(read_file(report));
  EXPECT_EQ(got["received"], kBefore + kAfter);
  EXPECT_EQ(got["sequence_gaps"], 0);
  const std::uint64_t window_budget = std::uint64_t{kBudgetBytes} * (1000 / kBudgetPeriodMs);
  const nlohmann::json& windows = got["wire"]["windows"];
  ASSERT_GE(windows.size(), 4u) << "35 keyframes of 4 kB cannot pass a 31 kB/s link in under 4 s";
  std::string seen;
  for (std::size_t i = 0; i < windows.size(); ++i) {
    seen += std::to_string(windows[i]["ip_bytes"].get<std::uint64_t>()) + " ";
    EXPECT_LE(windows[i]["ip_bytes"].get<std::uint64_t>(), window_budget) << "window " << i;
  }
  std::cout << mode.name << ": IP bytes per 1 s window: " << seen << "(budget " << window_budget << ")"
            << std::endl;
}

INSTANTIATE_TEST_SUITE_P(
    Modes, ReplayBudget,
    ::testing::Values(BudgetMode{"flow_controller", 201, {}}, BudgetMode{"paced", 202, {"--pace"}},
                      BudgetMode{"shaped", 203, {"--pace", "--shape", "--shape-mtu", "800"}}),
    [](const ::testing::TestParamInfo<BudgetMode>& i) { return i.param.name; });

}  // namespace
}  // namespace speleo::test
