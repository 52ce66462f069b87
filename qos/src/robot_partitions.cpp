/// @file robot_partitions.cpp
/// @brief Robot topics and the discovered writers' partitions.

#include "speleo/qos/robot_partitions.hpp"

#include <algorithm>
#include <array>

#include <fastdds/rtps/builtin/data/WriterProxyData.h>

#include "speleo/idl/topics.hpp"
#include "speleo/qos/security_options.hpp"

namespace speleo::qos {

using eprosima::fastdds::dds::DomainParticipant;
using eprosima::fastdds::dds::SampleInfo;
using eprosima::fastrtps::rtps::WriterDiscoveryInfo;

bool is_robot_topic(std::string_view topic) {
  static constexpr std::array<idl::TopicInfo, 6> kRobotTopics{idl::kKeyframes,    idl::kOdometry,
                                                              idl::kTrajectories, idl::kRobotStatus,
                                                              idl::kOgChangeSets, idl::kOctomapChangeSets};
  return std::any_of(kRobotTopics.begin(), kRobotTopics.end(),
                     [&](const idl::TopicInfo& t) { return t.topic == topic; });
}

void WriterPartitions::on_publisher_discovery(DomainParticipant* /*participant*/,
                                              WriterDiscoveryInfo&& info) {
  const std::lock_guard lock(mutex_);
  if (info.status == WriterDiscoveryInfo::REMOVED_WRITER) {
    writers_.erase(info.info.guid());
  } else {
    writers_[info.info.guid()] = info.info.m_qos.m_partition.names();
  }
}

bool WriterPartitions::speaks_for(const SampleInfo& info, std::uint32_t robot_id) const {
  const std::string own = robot_partition(robot_id);
  const std::lock_guard lock(mutex_);
  const auto it = writers_.find(info.sample_identity.writer_guid());
  return it != writers_.end() && std::find(it->second.begin(), it->second.end(), own) != it->second.end();
}

}  // namespace speleo::qos
