/// @file outbox_journal_oracle.cpp
/// @brief The outbox read back against the mothership's journal, field by field.

#include "outbox_journal_oracle.hpp"

#include <gtest/gtest.h>

#include <map>
#include <vector>

#include "speleo/idl/keyframe_message.hpp"
#include "speleo/mothership/journal.hpp"
#include "speleo/robot_agent/keyframe_outbox.hpp"

namespace speleo::test {

OutboxAgainstJournal expect_journal_holds_outbox_once(const std::filesystem::path& outbox,
                                                      std::uint32_t robot_id,
                                                      const std::filesystem::path& journal) {
  OutboxAgainstJournal result;
  robot_agent::OutboxReadReport report;
  const std::vector<speleo::Keyframe> records = robot_agent::read_outbox(outbox, robot_id, &report);
  EXPECT_EQ(report.tail_problem, "");
  result.published = records.size();
  std::map<std::uint64_t, const speleo::Keyframe*> sent;
  for (const speleo::Keyframe& k : records) {
    EXPECT_TRUE(sent.emplace(k.sequence_number(), &k).second)
        << "keyframe " << k.sequence_number() << " twice";
  }
  if (sent.empty()) {
    ADD_FAILURE() << outbox << ": no keyframe published";
    return result;
  }
  EXPECT_EQ(sent.rbegin()->first, sent.size() - 1) << "a gap in the robot's sequence numbers";

  std::map<std::uint64_t, mothership::JournalRecord> fused;
  const mothership::Journal j(journal, false, [&](const mothership::JournalRecord& r) {
    EXPECT_EQ(r.robot_id, robot_id);
    EXPECT_TRUE(fused.emplace(r.sequence_number, r).second)
        << "keyframe " << r.sequence_number << " journalled twice";
  });
  EXPECT_EQ(j.replay_report().tail_problem, "");
  for (const auto& [seq, r] : fused) result.fused.insert(seq);
  EXPECT_EQ(fused.size(), sent.size());
  for (const auto& [seq, msg] : sent) {
    const auto it = fused.find(seq);
    if (it == fused.end()) {
      ADD_FAILURE() << "keyframe " << seq << " published but never fused";
      continue;
    }
    EXPECT_EQ(it->second.stamp_ns, msg->stamp_ns()) << seq;
    const idl::KeyframeCheck check = idl::from_message(*msg);
    EXPECT_TRUE(check.ok()) << check.error;
    if (check.ok()) {
      EXPECT_EQ(it->second.keyframe.mixture.size(), check.value->keyframe.mixture.size()) << seq;
    }
  }
  for (const auto& [seq, r] : fused)
    EXPECT_TRUE(sent.count(seq)) << "keyframe " << seq << " fused, never published";
  return result;
}

}  // namespace speleo::test
