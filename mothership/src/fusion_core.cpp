/// @file fusion_core.cpp
/// @brief Per-robot decisions, journal, fusion (see fusion_core.hpp).

#include "speleo/mothership/fusion_core.hpp"

#include "speleo/gmm/wire_size.hpp"

namespace speleo::mothership {

gmm::KeyframeGmm to_mission_frame(const gmm::KeyframeGmm& kf, const KnownRobot& robot) {
  return {kf.mixture.transformed(robot.start_transform), robot.start_transform * kf.sensor_pose};
}

FusionCore::FusionCore(const MothershipOptions& options, const std::filesystem::path& journal_path)
    : options_(options), map_(options.reduction) {
  for (const KnownRobot& r : options_.robots) robots_[r.id];
  if (!journal_path.empty()) {
    journal_ = std::make_unique<Journal>(journal_path, options_.journal.fsync,
                                         [this](const JournalRecord& rec) { fuse_locked(rec); });
  }
}

void FusionCore::fuse_locked(const JournalRecord& rec) {
  RobotCounters& c = robots_[rec.robot_id];
  ++c.received;
  ++c.fused;
  c.bytes_received += rec.bytes_received;
  c.last_sequence = c.last_sequence ? std::max(*c.last_sequence, rec.sequence_number) : rec.sequence_number;
  fused_sequences_[rec.robot_id].insert(rec.sequence_number);
  (void)map_.add_keyframe(rec.robot_id, rec.sequence_number, rec.stamp_ns, rec.keyframe);
}

OfferResult FusionCore::offer(const IncomingKeyframe& kf) {
  return std::move(offer_batch(std::span<const IncomingKeyframe>(&kf, 1)).front());
}

std::vector<OfferResult> FusionCore::offer_batch(std::span<const IncomingKeyframe> batch) {
  // Outside the lock: each keyframe into the mission frame, through the journal's own encoding, so that what
  // is fused now is exactly what a replay will fuse (the paper form is float32 throughout, as the map).
  std::vector<JournalRecord> recs(batch.size());
  std::vector<std::vector<std::uint8_t>> papers(batch.size());
  for (std::size_t i = 0; i < batch.size(); ++i) {
    const IncomingKeyframe& kf = batch[i];
    const KnownRobot* robot = options_.robot(kf.robot_id);
    if (robot == nullptr || !kf.keyframe) continue;
    try {
      papers[i] = gmm::encode_paper(to_mission_frame(*kf.keyframe, *robot));
    } catch (const std::exception&) {
      continue;  // not encodable in the mission frame: rejected "not_transformable" below
    }
    gmm::DecodeResult round = gmm::decode_paper(papers[i]);
    if (round) recs[i].keyframe = std::move(*round.value);
    recs[i].robot_id = kf.robot_id;
    recs[i].sequence_number = kf.sequence_number;
    recs[i].stamp_ns = kf.stamp_ns;
    recs[i].bytes_received = kf.bytes;
  }
  std::vector<OfferResult> results(batch.size());
  std::vector<std::size_t> accepted;
  std::map<std::uint32_t, std::optional<std::uint64_t>> last_before;  // to undo a failed commit
  const std::lock_guard lock(mutex_);
  for (std::size_t i = 0; i < batch.size(); ++i) {
    const IncomingKeyframe& kf = batch[i];
    OfferResult& result = results[i];
    RobotCounters& c = robots_[kf.robot_id];
    ++c.received;
    c.bytes_received += kf.bytes;
    const auto reject = [&](const std::string& reason) {
      refused_sequences_[kf.robot_id].insert(kf.sequence_number);  // accounted for: never fused
      ++c.rejected;
      ++c.rejected_by_reason[reason];
      result.outcome = Outcome::kRejected;
      result.reason = reason;
    };
    if (options_.robot(kf.robot_id) == nullptr) {
      reject("unknown_robot");
      continue;
    }
    if (!kf.keyframe) {
      reject(kf.rejection.empty() ? "invalid" : kf.rejection);
      continue;
    }
    if (recs[i].keyframe.mixture.empty()) {
      reject("not_transformable");
      continue;
    }
    std::set<std::uint64_t>& seen = fused_sequences_[kf.robot_id];
    if (seen.count(kf.sequence_number) != 0) {
      ++c.duplicates;
      c.bytes_received -= kf.bytes;  // bytes of fused keyframes only once
      result.outcome = Outcome::kDuplicate;
      result.reason = "duplicate";
      continue;
    }
    if (c.last_sequence && kf.sequence_number < *c.last_sequence) {
      reject("sequence_back");
      continue;
    }
    last_before.try_emplace(kf.robot_id, c.last_sequence);
    c.last_sequence = kf.sequence_number;  // tentative until the commit: later samples of the batch see it
    seen.insert(kf.sequence_number);
    accepted.push_back(i);
  }
  if (accepted.empty()) return results;
  std::string error;
  if (journal_ && !commit_locked(accepted, recs, papers, error)) {
    for (const auto& [robot, last] : last_before) robots_[robot].last_sequence = last;
    for (const std::size_t i : accepted) {
      RobotCounters& c = robots_[batch[i].robot_id];
      fused_sequences_[batch[i].robot_id].erase(batch[i].sequence_number);
      ++c.rejected;
      ++c.rejected_by_reason["journal_failed"];
      results[i].outcome = Outcome::kJournalFailed;
      results[i].reason = error;
    }
    return results;
  }
  for (const std::size_t i : accepted) {
    JournalRecord& rec = recs[i];
    ++robots_[rec.robot_id].fused;
    results[i].fuse = map_.add_keyframe(rec.robot_id, rec.sequence_number, rec.stamp_ns, rec.keyframe);
    results[i].outcome = Outcome::kFused;
    results[i].mission_keyframe = std::move(rec.keyframe);
  }
  return results;
}

bool FusionCore::commit_locked(const std::vector<std::size_t>& accepted,
                               const std::vector<JournalRecord>& recs,
                               const std::vector<std::vector<std::uint8_t>>& papers, std::string& error) {
  std::vector<std::vector<std::uint8_t>> payloads;
  payloads.reserve(accepted.size());
  for (const std::size_t i : accepted) payloads.push_back(encode_record_payload(recs[i], papers[i]));
  return journal_->append_batch(payloads, error);
}

CoreSnapshot FusionCore::snapshot() const {
  const std::lock_guard lock(mutex_);
  CoreSnapshot s;
  s.map = map_.data();
  s.robots = robots_;
  if (journal_) {
    s.journal_bytes = journal_->size_bytes();
    s.replay = journal_->replay_report();
  }
  return s;
}

std::uint64_t FusionCore::held_keyframes(std::uint32_t robot_id) const {
  const std::lock_guard lock(mutex_);
  const auto fused = fused_sequences_.find(robot_id);
  const auto refused = refused_sequences_.find(robot_id);
  std::uint64_t n = fused == fused_sequences_.end() ? 0 : fused->second.size();
  if (refused != refused_sequences_.end()) {
    for (const std::uint64_t seq : refused->second)
      n += fused == fused_sequences_.end() || fused->second.count(seq) == 0 ? 1 : 0;
  }
  return n;
}

std::size_t FusionCore::keyframe_count() const {
  const std::lock_guard lock(mutex_);
  return map_.keyframe_count();
}

std::size_t FusionCore::component_count() const {
  const std::lock_guard lock(mutex_);
  return map_.component_count();
}

std::size_t FusionCore::memory_bytes() const {
  const std::lock_guard lock(mutex_);
  return map_.memory_bytes();
}

std::uint64_t FusionCore::journal_syncs() const {
  const std::lock_guard lock(mutex_);
  return journal_ ? journal_->syncs() : 0;
}

ReplayReport FusionCore::replay_report() const {
  const std::lock_guard lock(mutex_);
  return journal_ ? journal_->replay_report() : ReplayReport{};
}

}  // namespace speleo::mothership
