/// @file baseline_subscriber.cpp
/// @brief BaselineSubscriber: the method's change-set topic -> validated, reassembled voxels.

#include "speleo/robot_agent/baseline_subscriber.hpp"

#include <iostream>

namespace speleo::robot_agent {

BaselineSubscriber::BaselineSubscriber(qos::Participant& participant,
                                       const BaselineSubscriberOptions& options, Handler handler)
    : options_(options), handler_(std::move(handler)), assembler_(options.resolution) {
  reader_ = std::make_unique<qos::ChangeSetReader>(
      participant, options_.method, [this](const auto& chunk) { on_chunk(chunk); }, "baseline subscriber");
}

BaselineSubscriber::~BaselineSubscriber() {
  reader_.reset();
}

template <typename Msg>
void BaselineSubscriber::on_chunk(const Msg& chunk) {
  idl::ChunkOutcome outcome;
  {
    const std::lock_guard lock(mutex_);
    if (options_.ignore_robot_id && chunk.robot_id() == *options_.ignore_robot_id) {
      ++stats_.ignored_own;
      return;
    }
    outcome = assembler_.accept(chunk);
    stats_.assembler = assembler_.stats();
    if (!outcome.accepted) ++stats_.rejected_by_reason[outcome.error];
  }
  if (!outcome.accepted) {
    std::cerr << "baseline change set chunk " << chunk.sequence_number() << " of robot " << chunk.robot_id()
              << " refused: " << outcome.error << std::endl;
    return;
  }
  if (handler_) handler_(chunk.robot_id(), outcome.voxels, outcome.set_complete);
}

BaselineSubscriberStats BaselineSubscriber::stats() const {
  const std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace speleo::robot_agent
