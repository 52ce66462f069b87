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
  OfferResult result;
  const KnownRobot* robot = options_.robot(kf.robot_id);
  // The mission-frame keyframe, through the journal's own encoding so that what is fused now is exactly
  // what a replay will fuse (the paper form is float32 throughout, as the map).
  JournalRecord rec;
  if (robot != nullptr && kf.keyframe) {
    const gmm::KeyframeGmm mission = to_mission_frame(*kf.keyframe, *robot);
    gmm::DecodeResult round = gmm::decode_paper(gmm::encode_paper(mission));
    if (round) {
      rec.keyframe = std::move(*round.value);
    }
  }
  const std::lock_guard lock(mutex_);
  RobotCounters& c = robots_[kf.robot_id];
  ++c.received;
  c.bytes_received += kf.bytes;
  const auto reject = [&](const std::string& reason) {
    ++c.rejected;
    ++c.rejected_by_reason[reason];
    result.outcome = Outcome::kRejected;
    result.reason = reason;
    return result;
  };
  if (robot == nullptr) return reject("unknown_robot");
  if (!kf.keyframe) return reject(kf.rejection.empty() ? "invalid" : kf.rejection);
  if (rec.keyframe.mixture.empty()) return reject("not_transformable");
  std::set<std::uint64_t>& seen = fused_sequences_[kf.robot_id];
  if (seen.count(kf.sequence_number) != 0) {
    ++c.duplicates;
    c.bytes_received -= kf.bytes;  // bytes of fused keyframes only once
    result.outcome = Outcome::kDuplicate;
    result.reason = "duplicate";
    return result;
  }
  if (c.last_sequence && kf.sequence_number < *c.last_sequence) return reject("sequence_back");
  rec.robot_id = kf.robot_id;
  rec.sequence_number = kf.sequence_number;
  rec.stamp_ns = kf.stamp_ns;
  rec.bytes_received = kf.bytes;
  if (journal_) {
    std::string error;
    if (!journal_->append(rec, error)) {
      ++c.rejected;
      ++c.rejected_by_reason["journal_failed"];
      result.outcome = Outcome::kJournalFailed;
      result.reason = error;
      return result;
    }
  }
  ++c.fused;
  c.last_sequence = kf.sequence_number;
  seen.insert(kf.sequence_number);
  result.fuse = map_.add_keyframe(rec.robot_id, rec.sequence_number, rec.stamp_ns, rec.keyframe);
  result.outcome = Outcome::kFused;
  result.mission_keyframe = std::move(rec.keyframe);
  return result;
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

ReplayReport FusionCore::replay_report() const {
  const std::lock_guard lock(mutex_);
  return journal_ ? journal_->replay_report() : ReplayReport{};
}

}  // namespace speleo::mothership
