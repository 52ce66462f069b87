/// @file change_set_reader.cpp
/// @brief ChangeSetReader: a TopicReader on the og or om change-set topic.

#include "speleo/qos/change_set_reader.hpp"

#include <stdexcept>

#include "speleo/idl/speleoPubSubTypes.h"
#include "speleo/idl/topics.hpp"
#include "speleo/qos/topic_endpoints.hpp"

namespace speleo::qos {

class ChangeSetReader::Readers {
 public:
  std::unique_ptr<TopicReader<speleo::OgChangeSet, speleo::OgChangeSetPubSubType>> og;
  std::unique_ptr<TopicReader<speleo::OctomapChangeSet, speleo::OctomapChangeSetPubSubType>> om;
};

ChangeSetReader::ChangeSetReader(Participant& participant, baselines::MapMethod method, OgHandler og,
                                 OmHandler om, const std::string& owner)
    : readers_(std::make_unique<Readers>()) {
  switch (method) {
    case baselines::MapMethod::kOg:
      readers_->og = std::make_unique<TopicReader<speleo::OgChangeSet, speleo::OgChangeSetPubSubType>>(
          participant, idl::kOgChangeSets, std::move(og));
      break;
    case baselines::MapMethod::kOm:
      readers_->om =
          std::make_unique<TopicReader<speleo::OctomapChangeSet, speleo::OctomapChangeSetPubSubType>>(
              participant, idl::kOctomapChangeSets, std::move(om));
      break;
    case baselines::MapMethod::kGmm:
      throw std::invalid_argument(owner + ": method must be og or om");
  }
}

ChangeSetReader::~ChangeSetReader() = default;

}  // namespace speleo::qos
