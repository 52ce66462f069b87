/// @file baseline_subscriber.cpp
/// @brief BaselineSubscriber: the method's change-set topic -> validated, reassembled voxels.

#include "speleo/robot_agent/baseline_subscriber.hpp"

#include <iostream>
#include <stdexcept>

#include "speleo/idl/speleoPubSubTypes.h"
#include "speleo/idl/topics.hpp"
#include "speleo/qos/topic_endpoints.hpp"

namespace speleo::robot_agent {

class BaselineSubscriber::Readers {
 public:
  std::unique_ptr<qos::TopicReader<speleo::OgChangeSet, speleo::OgChangeSetPubSubType>> og;
  std::unique_ptr<qos::TopicReader<speleo::OctomapChangeSet, speleo::OctomapChangeSetPubSubType>> om;
};

BaselineSubscriber::BaselineSubscriber(qos::Participant& participant,
                                       const BaselineSubscriberOptions& options, Handler handler)
    : options_(options), handler_(std::move(handler)), assembler_(options.resolution) {
  readers_ = std::make_unique<Readers>();
  switch (options_.method) {
    case baselines::MapMethod::kOg:
      readers_->og = std::make_unique<qos::TopicReader<speleo::OgChangeSet, speleo::OgChangeSetPubSubType>>(
          participant, idl::kOgChangeSets, [this](const speleo::OgChangeSet& c) { on_chunk(c); });
      break;
    case baselines::MapMethod::kOm:
      readers_->om =
          std::make_unique<qos::TopicReader<speleo::OctomapChangeSet, speleo::OctomapChangeSetPubSubType>>(
              participant, idl::kOctomapChangeSets,
              [this](const speleo::OctomapChangeSet& c) { on_chunk(c); });
      break;
    case baselines::MapMethod::kGmm:
      throw std::invalid_argument("baseline subscriber: method must be og or om");
  }
}

BaselineSubscriber::~BaselineSubscriber() {
  readers_.reset();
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
