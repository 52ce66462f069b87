#pragma once
/// @file outbox_journal_oracle.hpp
/// @brief The oracle of the kill -9 tests (issue 9): a robot's outbox, its own durable record of every
/// keyframe it published (keyframe_outbox.hpp), read back after it stopped, against the mothership's
/// journal of what it fused (journal.hpp).

#include <cstdint>
#include <filesystem>
#include <set>

namespace speleo::test {

/// @brief What the two files held.
struct OutboxAgainstJournal {
  std::uint64_t published = 0;    ///< records in the outbox
  std::set<std::uint64_t> fused;  ///< the robot's sequence numbers in the journal
};

/// Reads robot @p robot_id's outbox at @p outbox and the journal at @p journal and checks, as gtest
/// expectations: the outbox ends cleanly and numbers its keyframes 0 .. n-1, each once (numbering went on
/// across every restart, with no gap); the journal holds exactly that set, each once, of that robot only,
/// with the same stamps and mixture sizes. Call it when no process writes either file.
OutboxAgainstJournal expect_journal_holds_outbox_once(const std::filesystem::path& outbox,
                                                      std::uint32_t robot_id,
                                                      const std::filesystem::path& journal);

}  // namespace speleo::test
