/// @file keyframe_outbox_fault_test.cpp
/// @brief The outbox never lets a sequence number be used twice across restarts, whatever fails
/// (keyframe_outbox.hpp): appends and claims made to fail by a file-size limit (RLIMIT_FSIZE, the kernel's
/// own EFBIG: a full disk for everything past the limit, a read-only file at 0, a torn write in between),
/// torn tails written by the test, the outbox closed and reopened as a restarted robot does. Oracle: the
/// test's own list of the numbers it handed out (a keyframe given to DDS, i.e. make_durable() said recorded
/// or claimed) and of the records reported appended; after every reopen the next number must be above every
/// number handed out before, and the records read back must be exactly those reported appended.

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "speleo/idl/keyframe_message.hpp"
#include "speleo/robot_agent/keyframe_outbox.hpp"
#include "test_env.hpp"

namespace speleo::robot_agent {
namespace {

using test::ScratchDir;
using Durability = KeyframeOutbox::Durability;

constexpr std::uint32_t kRobot = 3;
constexpr std::uint64_t kHeaderBytes = 48;  // magic, version, robot id, reserved, two claim slots

speleo::Keyframe message(std::uint64_t seq) {
  std::vector<gmm::Gaussian> g(3);
  for (std::size_t i = 0; i < g.size(); ++i) {
    g[i].weight = 1.0f / 3.0f;
    g[i].mean = {static_cast<float>(seq), static_cast<float>(i), 1.0f};
    g[i].cov = Eigen::Matrix3f::Identity() * 0.02f;
  }
  const gmm::KeyframeGmm kf{gmm::GaussianMixture(g, 500), geometry::Pose()};
  return idl::to_message(kf, {kRobot, seq, 7'000'000'000ull + seq}, {true, false});
}

/// Every write of this process past @p bytes fails with EFBIG while it lives (SIGXFSZ ignored).
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    EXPECT_EQ(::getrlimit(RLIMIT_FSIZE, &old_), 0);
    rlimit limit = old_;
    limit.rlim_cur = bytes;
    EXPECT_EQ(::setrlimit(RLIMIT_FSIZE, &limit), 0);
  }
  ~FileSizeLimit() { EXPECT_EQ(::setrlimit(RLIMIT_FSIZE, &old_), 0); }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

 private:
  rlimit old_{};
};

class KeyframeOutboxFault : public ::testing::Test {
 protected:
  void SetUp() override { old_handler_ = std::signal(SIGXFSZ, SIG_IGN); }
  void TearDown() override { std::signal(SIGXFSZ, old_handler_); }

 private:
  void (*old_handler_)(int) = SIG_DFL;
};

/// The number a restarted robot gives its next keyframe.
std::uint64_t next_number(const KeyframeOutbox& box) {
  return box.last_sequence() ? *box.last_sequence() + 1 : 0;
}

TEST_F(KeyframeOutboxFault, AFailedAppendsNumberIsClaimedAndNotUsedAgainAfterARestart) {
  ScratchDir dir;
  const auto path = dir / "outbox.sgo";
  {
    KeyframeOutbox box(path, kRobot);
    std::string error;
    for (std::uint64_t s = 0; s < 3; ++s)
      ASSERT_EQ(box.make_durable(message(s), error), Durability::kRecorded);
    const FileSizeLimit full(std::filesystem::file_size(path));  // the disk is full from here
    EXPECT_EQ(box.make_durable(message(3), error), Durability::kClaimed);
    EXPECT_NE(error.find(path.string() + ": write"), std::string::npos) << error;
    EXPECT_EQ(box.make_durable(message(4), error), Durability::kClaimed);  // the other slot
    EXPECT_EQ(box.last_claim(), std::optional<std::uint64_t>(4));
  }
  KeyframeOutbox box(path, kRobot);
  ASSERT_EQ(box.replayed().size(), 3u) << "claimed keyframes have no record to replay";
  EXPECT_EQ(box.read_report().tail_problem, "");
  EXPECT_EQ(box.last_claim(), std::optional<std::uint64_t>(4));
  EXPECT_EQ(next_number(box), 5u) << "3 and 4 went out without records: they must not be used again";
}

TEST_F(KeyframeOutboxFault, WhenNothingCanBeWrittenTheNumberIsNotDurableAndATornClaimKeepsTheOlderOne) {
  ScratchDir dir;
  const auto path = dir / "outbox.sgo";
  {
    KeyframeOutbox box(path, kRobot);
    std::string error;
    {
      const FileSizeLimit full(std::filesystem::file_size(path));
      ASSERT_EQ(box.make_durable(message(0), error), Durability::kClaimed);  // slot 0
    }
    {
      const FileSizeLimit read_only(0);
      EXPECT_EQ(box.make_durable(message(1), error), Durability::kNone) << "reported durable on a dead disk";
      EXPECT_NE(error.find("write claim"), std::string::npos) << error;
    }
    // Slot 1 (bytes 32..47) torn after 4 bytes: its CRC fails, slot 0's claim must survive.
    const FileSizeLimit torn(36);
    EXPECT_EQ(box.make_durable(message(1), error), Durability::kNone);
  }
  KeyframeOutbox box(path, kRobot);
  EXPECT_EQ(box.last_claim(), std::optional<std::uint64_t>(0));
  EXPECT_EQ(next_number(box), 1u) << "1 was never handed out: using it now is right";
}

TEST_F(KeyframeOutboxFault, ClaimsWinOverOlderRecordsAndRecordsOverOlderClaims) {
  ScratchDir dir;
  const auto path = dir / "outbox.sgo";
  {
    KeyframeOutbox box(path, kRobot);
    std::string error;
    ASSERT_TRUE(box.claim(9, error)) << error;
    ASSERT_TRUE(box.append(message(10), error)) << error;
  }
  {
    KeyframeOutbox box(path, kRobot);
    EXPECT_EQ(next_number(box), 11u);
    std::string error;
    ASSERT_TRUE(box.claim(20, error)) << error;
  }
  EXPECT_EQ(next_number(KeyframeOutbox(path, kRobot)), 21u);
}

/// The first @p bytes of a record of keyframe @p seq as the outbox writes it (made in a scratch outbox).
std::string record_prefix(const std::filesystem::path& scratch, std::uint64_t seq, std::size_t bytes) {
  std::filesystem::remove(scratch);
  {
    KeyframeOutbox box(scratch, kRobot, false);
    std::string error;
    EXPECT_TRUE(box.append(message(seq), error)) << error;
  }
  const std::string all = test::read_file(scratch).substr(kHeaderBytes);
  return all.substr(0, std::min(bytes, all.size() - 1));
}

/// What the test knows independently of the outbox.
struct Oracle {
  std::vector<std::uint64_t> handed_out;               ///< every number whose keyframe went out, in order
  std::map<std::uint64_t, speleo::Keyframe> recorded;  ///< the keyframes make_durable() said it recorded
  std::map<Durability, int> outcomes;
  int restarts_after_claimed_tail = 0;  ///< restarts whose last hand-out before had no record (the old bug)
  bool last_was_claim = false;
};

/// A file-size limit drawn for one make_durable(): none, the disk full (the current size), nothing
/// writable (0), a torn record (a few bytes past the end), a torn or whole claim (inside the header).
rlim_t draw_limit(std::mt19937& rng, std::uint64_t size) {
  switch (std::uniform_int_distribution<int>(0, 9)(rng)) {
    case 0:
    case 1:
      return static_cast<rlim_t>(size);
    case 2:
      return 0;
    case 3:
      return static_cast<rlim_t>(size + std::uniform_int_distribution<std::uint64_t>(1, 60)(rng));
    case 4:
      return static_cast<rlim_t>(std::uniform_int_distribution<std::uint64_t>(17, kHeaderBytes)(rng));
    default:
      return RLIM_INFINITY;
  }
}

/// One life of the robot: open (checked against the oracle), make @p count keyframes durable under drawn
/// faults, then die, leaving a torn record behind sometimes.
void live(const std::filesystem::path& dir, std::mt19937& rng, int count, Oracle& o) {
  const auto path = dir / "outbox.sgo";
  std::uint64_t next = 0;
  {
    KeyframeOutbox box(path, kRobot);
    std::vector<std::uint64_t> back;
    for (const speleo::Keyframe& k : box.replayed()) back.push_back(k.sequence_number());
    std::vector<std::uint64_t> expected;
    for (const auto& [seq, msg] : o.recorded) expected.push_back(seq);
    ASSERT_EQ(back, expected) << "the records read back are not those reported appended";
    next = next_number(box);
    if (!o.handed_out.empty()) {
      ASSERT_GT(next, o.handed_out.back()) << "a handed-out number would be reused";
    }
    if (o.last_was_claim) ++o.restarts_after_claimed_tail;
    for (int i = 0; i < count; ++i) {
      const speleo::Keyframe msg = message(next);
      std::string error;
      Durability d = Durability::kNone;
      {
        const FileSizeLimit limit(draw_limit(rng, box.size_bytes()));
        d = box.make_durable(msg, error);
      }
      ++o.outcomes[d];
      if (d == Durability::kNone)
        continue;  // held back: the same number is tried again, as the publisher does
      if (d == Durability::kRecorded) o.recorded.emplace(next, msg);
      o.last_was_claim = d == Durability::kClaimed;
      o.handed_out.push_back(next++);
    }
  }
  if (std::uniform_int_distribution<int>(0, 2)(rng) == 0) {  // killed in the middle of the next append
    std::ofstream(path, std::ios::binary | std::ios::app)
        << record_prefix(dir / "scratch.sgo", next, std::uniform_int_distribution<std::size_t>(1, 400)(rng));
  }
}

TEST_F(KeyframeOutboxFault, NumbersHandedOutAreUniqueAndMonotoneOverManyRestartsUnderDrawnFaults) {
  ScratchDir dir;
  std::mt19937 rng(20240917);
  Oracle o;
  for (int life = 0; life < 40; ++life) {
    live(dir.path(), rng, 12, o);
    if (HasFatalFailure()) return;
  }
  for (std::size_t i = 1; i < o.handed_out.size(); ++i)
    ASSERT_LT(o.handed_out[i - 1], o.handed_out[i]) << "at " << i;
  // The last reopen checks the final file too.
  const std::vector<speleo::Keyframe> back = read_outbox(dir / "outbox.sgo", kRobot);
  ASSERT_EQ(back.size(), o.recorded.size());
  for (const speleo::Keyframe& k : back) {
    const auto it = o.recorded.find(k.sequence_number());
    ASSERT_NE(it, o.recorded.end()) << k.sequence_number();
    EXPECT_EQ(k.stamp_ns(), it->second.stamp_ns());
    EXPECT_EQ(k.components().size(), it->second.components().size());
  }
  // Every path was taken, the old bug's case included.
  EXPECT_GT(o.outcomes[Durability::kRecorded], 50);
  EXPECT_GT(o.outcomes[Durability::kClaimed], 20);
  EXPECT_GT(o.outcomes[Durability::kNone], 20);
  EXPECT_GT(o.restarts_after_claimed_tail, 3);
  std::cout << "outbox faults: " << o.handed_out.size() << " numbers handed out over 40 lives ("
            << o.outcomes[Durability::kRecorded] << " recorded, " << o.outcomes[Durability::kClaimed]
            << " claimed, " << o.outcomes[Durability::kNone] << " held back), "
            << o.restarts_after_claimed_tail << " restarts right after a claimed-only keyframe" << std::endl;
}

}  // namespace
}  // namespace speleo::robot_agent
