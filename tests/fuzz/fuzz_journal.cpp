/// @file fuzz_journal.cpp
/// @brief speleo::mothership::Journal replay on an arbitrary journal file: good records replayed and the
/// bad tail cut (the file then re-opens with exactly those records and nothing dropped), or a
/// std::runtime_error for a file that is not a journal.

#include <stdexcept>

#include "fuzz_support.hpp"
#include "speleo/mothership/journal.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = speleo::fuzz::write_scratch("journal.sgj", data, size);
  std::uint64_t first = 0;
  try {
    speleo::mothership::Journal j(path, false,
                                  [&first](const speleo::mothership::JournalRecord&) { ++first; });
    if (j.replay_report().records != first) speleo::fuzz::fail("replay count differs from records replayed");
  } catch (const std::runtime_error&) {
    return 0;
  }
  std::uint64_t second = 0;
  speleo::mothership::Journal again(path, false,
                                    [&second](const speleo::mothership::JournalRecord&) { ++second; });
  if (second != first || again.replay_report().dropped_bytes != 0)
    speleo::fuzz::fail("a replayed journal does not re-open with the same records");
  return 0;
}
