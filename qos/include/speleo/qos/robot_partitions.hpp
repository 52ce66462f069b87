#pragma once
/// @file robot_partitions.hpp
/// @brief With DDS Security on, robot topics travel in per-robot partitions: robot N's writers publish in
/// partition robot_N (qos::robot_partition), and every reader of robot topics subscribes to them all with
/// the pattern robot_*. The permissions of identity robot_N allow publishing robot topics only in robot_N
/// (deploy/security/make-mission-pki.sh, checked locally and by every remote participant at discovery), and
/// a reader accepts a sample only when its writer's partitions include robot_<the sample's robot_id>
/// (WriterPartitions): a robot cannot publish under another robot's id. Without security nothing changes:
/// every endpoint stays in the default partition and every sample is accepted.

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

namespace speleo::qos {

/// The partition pattern readers of robot topics subscribe to when partitions are bound.
inline constexpr const char* kAllRobotsPartition = "robot_*";

/// True for the topics a robot publishes (keyframes, odometry, trajectories, status, change sets): the
/// ones the permissions bind to the robot's partition.
[[nodiscard]] bool is_robot_topic(std::string_view topic);

/// @brief The partitions of every remote writer a participant has discovered, from Fast DDS's discovery
/// callback (PDP::addWriterProxyData calls it before the writer is matched to any local reader, so a
/// sample's writer is always known by the time the sample arrives).
class WriterPartitions : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;

  /// True when the writer of the sample @p info lists partition robot_<robot_id>.
  [[nodiscard]] bool speaks_for(const eprosima::fastdds::dds::SampleInfo& info, std::uint32_t robot_id) const;

 private:
  mutable std::mutex mutex_;
  std::map<eprosima::fastrtps::rtps::GUID_t, std::vector<std::string>> writers_;
};

}  // namespace speleo::qos
