/// @file journal_test.cpp
/// @brief The journal: CRC-32 check value, replay, torn and corrupt tails; the fusion core's decisions and
/// its rebuild from the journal.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>

#include <filesystem>
#include <random>
#include <string>

#include "speleo/io/crc32.hpp"
#include "speleo/mothership/fusion_core.hpp"
#include "speleo/mothership/journal.hpp"
#include "test_env.hpp"

namespace speleo::mothership {
namespace {

gmm::KeyframeGmm keyframe(std::uint64_t seed, int k = 20) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  std::vector<gmm::Gaussian> gs;
  for (int i = 0; i < k; ++i) {
    gmm::Gaussian g;
    g.weight = 1.0f / static_cast<float>(k);
    g.mean = Eigen::Vector3f(u(rng), u(rng), u(rng));
    g.cov = Eigen::Vector3f(0.01f, 0.02f, 0.001f).asDiagonal();
    gs.push_back(g);
  }
  return {gmm::GaussianMixture(gs, 5000), geometry::Pose::from_xyz_rpy(0.5, 0, 0, 0, 0, 0.3)};
}

TEST(Crc32Test, StandardCheckValue) {
  const std::string s = "123456789";
  EXPECT_EQ(io::crc32({reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}), 0xCBF43926u);
}

std::vector<JournalRecord> write_records(const std::filesystem::path& path, int n) {
  std::vector<JournalRecord> recs;
  Journal j(path, true, {});
  for (int i = 0; i < n; ++i) {
    JournalRecord r;
    r.robot_id = 1 + static_cast<std::uint32_t>(i % 2);
    r.sequence_number = static_cast<std::uint64_t>(i / 2);
    r.stamp_ns = 1000u + static_cast<std::uint64_t>(i);
    r.bytes_received = 800;
    r.keyframe = keyframe(static_cast<std::uint64_t>(i));
    std::string error;
    EXPECT_TRUE(j.append(r, error)) << error;
    recs.push_back(r);
  }
  return recs;
}

std::vector<JournalRecord> replay(const std::filesystem::path& path, ReplayReport* report = nullptr) {
  std::vector<JournalRecord> out;
  Journal j(path, true, [&](const JournalRecord& r) { out.push_back(r); });
  if (report) *report = j.replay_report();
  return out;
}

TEST(JournalTest, ReplaysEveryRecordExactly) {
  test::ScratchDir dir;
  const auto recs = write_records(dir / "j.sgj", 6);
  ReplayReport rep;
  const auto back = replay(dir / "j.sgj", &rep);
  ASSERT_EQ(back.size(), 6u);
  EXPECT_TRUE(rep.tail_problem.empty());
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(back[i].robot_id, recs[i].robot_id);
    EXPECT_EQ(back[i].sequence_number, recs[i].sequence_number);
    EXPECT_EQ(back[i].stamp_ns, recs[i].stamp_ns);
    EXPECT_EQ(encode_record_payload(back[i]), encode_record_payload(recs[i]));  // bit for bit
  }
}

TEST(JournalTest, TornTailIsReportedAndTruncated) {
  test::ScratchDir dir;
  (void)write_records(dir / "j.sgj", 4);
  const auto full = std::filesystem::file_size(dir / "j.sgj");
  std::filesystem::resize_file(dir / "j.sgj", full - 37);  // a crash in the middle of the last write
  ReplayReport rep;
  EXPECT_EQ(replay(dir / "j.sgj", &rep).size(), 3u);
  EXPECT_NE(rep.tail_problem.find("torn"), std::string::npos) << rep.tail_problem;
  EXPECT_EQ(std::filesystem::file_size(dir / "j.sgj"), rep.good_bytes);
  // Appending after the truncation continues a clean journal.
  (void)write_records(dir / "j.sgj", 1);
  ReplayReport again;
  EXPECT_EQ(replay(dir / "j.sgj", &again).size(), 4u);
  EXPECT_TRUE(again.tail_problem.empty()) << again.tail_problem;
}

TEST(JournalTest, CorruptRecordIsNeverReplayed) {
  test::ScratchDir dir;
  (void)write_records(dir / "j.sgj", 3);
  std::string bytes = test::read_file(dir / "j.sgj");
  bytes[bytes.size() - 100] ^= 0x5A;  // a flipped byte inside the last record's keyframe
  test::write_file(dir / "j.sgj", bytes);
  ReplayReport rep;
  EXPECT_EQ(replay(dir / "j.sgj", &rep).size(), 2u);
  EXPECT_NE(rep.tail_problem.find("CRC"), std::string::npos) << rep.tail_problem;
  EXPECT_GT(rep.dropped_bytes, 0u);
}

TEST(JournalTest, RefusesAFileThatIsNotAJournal) {
  test::ScratchDir dir;
  test::write_file(dir / "j.sgj", std::string(64, 'x'));
  EXPECT_THROW(Journal(dir / "j.sgj", true, {}), std::runtime_error);
}

MothershipOptions two_robots(const std::filesystem::path& out) {
  MothershipOptions o;
  o.output_dir = out;
  o.robots = {{1, geometry::Pose::from_xyz_rpy(10, 0, 0, 0, 0, 1.0)}, {2, geometry::Pose()}};
  return o;
}

IncomingKeyframe incoming(std::uint32_t robot, std::uint64_t seq, std::uint64_t seed) {
  IncomingKeyframe kf;
  kf.robot_id = robot;
  kf.sequence_number = seq;
  kf.stamp_ns = seq * 10;
  kf.bytes = 900;
  kf.keyframe = keyframe(seed);
  return kf;
}

TEST(FusionCoreTest, DecisionsAndCounters) {
  test::ScratchDir dir;
  FusionCore core(two_robots(dir.path()), dir / "journal.sgj");
  EXPECT_EQ(core.offer(incoming(1, 0, 1)).outcome, Outcome::kFused);
  EXPECT_EQ(core.offer(incoming(1, 1, 2)).outcome, Outcome::kFused);
  EXPECT_EQ(core.offer(incoming(1, 1, 2)).outcome, Outcome::kDuplicate);
  const OfferResult back = core.offer(incoming(1, 0, 3));
  EXPECT_EQ(back.outcome, Outcome::kDuplicate);                       // (1, 0) was fused: a re-delivery
  EXPECT_EQ(core.offer(incoming(1, 5, 4)).outcome, Outcome::kFused);  // a gap is fine
  const OfferResult old = core.offer(incoming(1, 3, 5));
  EXPECT_EQ(old.outcome, Outcome::kRejected);
  EXPECT_EQ(old.reason, "sequence_back");
  EXPECT_EQ(core.offer(incoming(7, 0, 6)).reason, "unknown_robot");
  IncomingKeyframe bad = incoming(2, 0, 7);
  bad.keyframe.reset();
  bad.rejection = "non_finite";
  EXPECT_EQ(core.offer(bad).reason, "non_finite");
  EXPECT_EQ(core.offer(incoming(2, 0, 8)).outcome, Outcome::kFused);  // a rejected seq does not block it

  const CoreSnapshot s = core.snapshot();
  EXPECT_EQ(s.map.keyframes.size(), 4u);
  const RobotCounters& r1 = s.robots.at(1);
  EXPECT_EQ(r1.received, 6u);
  EXPECT_EQ(r1.fused, 3u);
  EXPECT_EQ(r1.duplicates, 2u);
  EXPECT_EQ(r1.rejected, 1u);
  EXPECT_EQ(r1.rejected_by_reason.at("sequence_back"), 1u);
  EXPECT_EQ(r1.bytes_received, 4u * 900u);  // duplicates' bytes are not counted twice
  EXPECT_EQ(s.robots.at(7).rejected_by_reason.at("unknown_robot"), 1u);
  EXPECT_EQ(s.robots.at(2).rejected_by_reason.at("non_finite"), 1u);
  // What the stall watch compares with a robot's own count: distinct sequence numbers fused or refused.
  EXPECT_EQ(core.held_keyframes(1), 4u);  // fused 0, 1, 5; refused 3
  EXPECT_EQ(core.held_keyframes(7), 1u);  // refused 0 (unknown robot)
  EXPECT_EQ(core.held_keyframes(2), 1u);  // 0 refused, then fused: once
  EXPECT_EQ(core.held_keyframes(3), 0u);
}

TEST(FusionCoreTest, MovesKeyframesIntoTheMissionFrame) {
  test::ScratchDir dir;
  const MothershipOptions o = two_robots(dir.path());
  FusionCore core(o, {});
  const IncomingKeyframe kf = incoming(1, 0, 1);
  const OfferResult r = core.offer(kf);
  ASSERT_EQ(r.outcome, Outcome::kFused);
  const Eigen::Matrix3d rot = o.robots[0].start_transform.rotation();
  const Eigen::Vector3d t = o.robots[0].start_transform.translation();
  const auto& in = kf.keyframe->mixture.components();
  const auto& out = r.mission_keyframe->mixture.components();
  for (std::size_t i = 0; i < in.size(); ++i) {
    const Eigen::Vector3d mu = rot * in[i].mean.cast<double>() + t;
    const Eigen::Matrix3d cov = rot * in[i].cov.cast<double>() * rot.transpose();
    EXPECT_NEAR((out[i].mean.cast<double>() - mu).norm(), 0.0, 1e-5);
    EXPECT_NEAR((out[i].cov.cast<double>() - cov).norm(), 0.0, 1e-6);
  }
  const Eigen::Vector3d origin = rot * kf.keyframe->sensor_pose.translation() + t;
  EXPECT_NEAR((r.mission_keyframe->sensor_pose.translation() - origin).norm(), 0.0, 1e-5);
}

TEST(FusionCoreTest, RestartRebuildsTheSameMapAndRecognisesRedeliveries) {
  test::ScratchDir dir;
  std::uint64_t digest = 0;
  {
    FusionCore core(two_robots(dir.path()), dir / "journal.sgj");
    for (std::uint64_t i = 0; i < 10; ++i) {
      ASSERT_EQ(core.offer(incoming(1 + static_cast<std::uint32_t>(i % 2), i / 2, i)).outcome,
                Outcome::kFused);
    }
    digest = core.snapshot().map.digest();
  }
  FusionCore again(two_robots(dir.path()), dir / "journal.sgj");
  EXPECT_EQ(again.replay_report().records, 10u);
  EXPECT_EQ(again.snapshot().map.digest(), digest);
  for (std::uint64_t i = 0; i < 10; ++i) {  // the robots' transient-local history, delivered again
    EXPECT_EQ(again.offer(incoming(1 + static_cast<std::uint32_t>(i % 2), i / 2, i)).outcome,
              Outcome::kDuplicate);
  }
  EXPECT_EQ(again.snapshot().map.digest(), digest);
  EXPECT_EQ(again.offer(incoming(1, 5, 99)).outcome, Outcome::kFused);
}

/// The samples of DecisionsAndCounters in one list: fused, twins, a re-delivery, a gap, a step back, an
/// unknown robot, a refused message, and a twin inside the list itself.
std::vector<IncomingKeyframe> mixed_samples() {
  std::vector<IncomingKeyframe> v = {incoming(1, 0, 1), incoming(1, 1, 2), incoming(1, 1, 2),
                                     incoming(1, 0, 3), incoming(1, 5, 4), incoming(1, 3, 5),
                                     incoming(7, 0, 6), incoming(2, 0, 7), incoming(2, 0, 8),
                                     incoming(2, 1, 9), incoming(2, 1, 9)};
  v[7].keyframe.reset();
  v[7].rejection = "non_finite";
  return v;
}

TEST(FusionCoreTest, GroupCommitDecidesAsOneAtATimeWithOneSync) {
  // Oracle: the same samples offered one at a time to a second core.
  test::ScratchDir dir;
  std::filesystem::create_directories(dir / "a");
  std::filesystem::create_directories(dir / "b");
  const std::vector<IncomingKeyframe> samples = mixed_samples();
  FusionCore batched(two_robots(dir / "a"), dir / "a" / "journal.sgj");
  FusionCore single(two_robots(dir / "b"), dir / "b" / "journal.sgj");
  const std::vector<OfferResult> got = batched.offer_batch(samples);
  ASSERT_EQ(got.size(), samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const OfferResult want = single.offer(samples[i]);
    EXPECT_EQ(got[i].outcome, want.outcome) << "sample " << i;
    EXPECT_EQ(got[i].reason, want.reason) << "sample " << i;
  }
  EXPECT_EQ(batched.journal_syncs(), 1u);  // one fdatasync for the batch
  EXPECT_EQ(single.journal_syncs(), 5u);   // one per fused sample
  const CoreSnapshot a = batched.snapshot(), b = single.snapshot();
  EXPECT_EQ(a.map.digest(), b.map.digest());
  EXPECT_EQ(a.journal_bytes, b.journal_bytes);
  EXPECT_EQ(test::read_file(dir / "a" / "journal.sgj"), test::read_file(dir / "b" / "journal.sgj"));
  for (const auto& [id, c] : b.robots) {
    const RobotCounters& ca = a.robots.at(id);
    EXPECT_EQ(ca.received, c.received) << id;
    EXPECT_EQ(ca.fused, c.fused) << id;
    EXPECT_EQ(ca.duplicates, c.duplicates) << id;
    EXPECT_EQ(ca.rejected_by_reason, c.rejected_by_reason) << id;
    EXPECT_EQ(ca.bytes_received, c.bytes_received) << id;
  }
}

TEST(FusionCoreTest, AFailedGroupCommitFusesNothingOfItsBatchAndLeavesNoRecord) {
  test::ScratchDir dir;
  FusionCore core(two_robots(dir.path()), dir / "journal.sgj");
  ASSERT_EQ(core.offer(incoming(1, 0, 1)).outcome, Outcome::kFused);
  const std::uint64_t digest = core.snapshot().map.digest();
  const auto size = std::filesystem::file_size(dir / "journal.sgj");
  // A file size limit just past the journal makes the batch's write fail part-way (EFBIG, SIGXFSZ ignored).
  const std::vector<IncomingKeyframe> batch = {incoming(1, 1, 2), incoming(2, 0, 3), incoming(1, 2, 4)};
  rlimit old{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
  const auto previous = signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = size + 1000;  // less than one record (40 K + 28 + 36 bytes with K = 20)
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  const std::vector<OfferResult> failed = core.offer_batch(batch);
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &old), 0);
  signal(SIGXFSZ, previous);
  for (const OfferResult& r : failed) {
    EXPECT_EQ(r.outcome, Outcome::kJournalFailed);
    EXPECT_NE(r.reason.find("journal.sgj: append"), std::string::npos) << r.reason;
  }
  EXPECT_EQ(std::filesystem::file_size(dir / "journal.sgj"), size);  // the partial write was cut off
  EXPECT_EQ(core.snapshot().map.digest(), digest);
  EXPECT_EQ(core.snapshot().robots.at(1).rejected_by_reason.at("journal_failed"), 2u);
  // The same samples again (as a restart's re-delivery would bring them): none was marked fused.
  for (const OfferResult& r : core.offer_batch(batch)) EXPECT_EQ(r.outcome, Outcome::kFused) << r.reason;
  FusionCore again(two_robots(dir.path()), dir / "journal.sgj");
  EXPECT_EQ(again.replay_report().records, 4u);
  EXPECT_EQ(again.snapshot().map.digest(), core.snapshot().map.digest());
}

}  // namespace
}  // namespace speleo::mothership
