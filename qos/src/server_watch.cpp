/// @file server_watch.cpp
/// @brief Counting a discovery server's losses and returns.

#include "speleo/qos/server_watch.hpp"

#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>

namespace speleo::qos {

using eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;

void ServerWatch::on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                           ParticipantDiscoveryInfo&& info) {
  if (info.info.m_guid.guidPrefix != server_) return;
  switch (info.status) {
    case ParticipantDiscoveryInfo::DROPPED_PARTICIPANT:
    case ParticipantDiscoveryInfo::REMOVED_PARTICIPANT:
      if (!lost_.exchange(true)) ++losses_;
      break;
    case ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT:
      if (lost_.exchange(false)) ++returns_;
      break;
    default:
      break;
  }
}

}  // namespace speleo::qos
