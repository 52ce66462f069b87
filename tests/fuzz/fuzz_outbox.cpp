/// @file fuzz_outbox.cpp
/// @brief speleo::robot_agent::KeyframeOutbox opened on an arbitrary outbox file (what a restarted robot
/// reads back, robot id 1): good records read back and the bad tail cut (the file then re-opens with exactly
/// those records, the same claims and nothing dropped; every record names robot 1 and the highest sequence
/// number is at least each record's), or a std::runtime_error for a file that is not robot 1's outbox.

#include <algorithm>

#include "fuzz_support.hpp"
#include "speleo/robot_agent/keyframe_outbox.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = speleo::fuzz::write_scratch("outbox.sgo", data, size);
  std::size_t first = 0;
  std::optional<std::uint64_t> last, claim;
  try {
    const speleo::robot_agent::KeyframeOutbox box(path, 1, false);
    first = box.replayed().size();
    if (box.read_report().records != first) speleo::fuzz::fail("report counts other records than read");
    for (const speleo::Keyframe& k : box.replayed()) {
      if (k.robot_id() != 1) speleo::fuzz::fail("a record of another robot was read back");
      if (!box.last_sequence() || *box.last_sequence() < k.sequence_number())
        speleo::fuzz::fail("a record numbered above the outbox's last sequence number");
    }
    last = box.last_sequence();
    claim = box.last_claim();
  } catch (const std::runtime_error&) {
    return 0;
  }
  const speleo::robot_agent::KeyframeOutbox again(path, 1, false);
  if (again.replayed().size() != first || again.read_report().dropped_bytes != 0 ||
      again.last_sequence() != last || again.last_claim() != claim)
    speleo::fuzz::fail("a read-back outbox does not re-open with the same records and claims");
  return 0;
}
