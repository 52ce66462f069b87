#pragma once
/// @file participant.hpp
/// @brief An owned DomainParticipant: built from typed options after the XML profiles are loaded, torn down
/// (every contained entity) in the destructor.

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include <atomic>
#include <cstdint>
#include <string_view>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "speleo/qos/link_shaper.hpp"
#include "speleo/qos/participant_options.hpp"
#include "speleo/qos/profiles.hpp"
#include "speleo/qos/robot_partitions.hpp"
#include "speleo/qos/server_watch.hpp"

namespace speleo::qos {

/// @brief Owns one DomainParticipant. Publishers and subscribers built on it must be destroyed first.
class Participant {
 public:
  /// Loads @p profiles_file, validates @p options and creates the participant.
  /// @throws std::invalid_argument on bad options, std::runtime_error when Fast DDS refuses.
  explicit Participant(const ParticipantOptions& options,
                       const std::filesystem::path& profiles_file = default_profiles_file());
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  [[nodiscard]] eprosima::fastdds::dds::DomainParticipant& get() const { return *participant_; }
  [[nodiscard]] const ParticipantOptions& options() const { return options_; }
  /// The link shaper under the UDP transport when the link budget says pacing.shape_datagrams; null
  /// otherwise. The map writer registers itself with it (LinkShaper::shape_writer).
  [[nodiscard]] LinkShaper* shaper() const { return shaper_.get(); }
  /// The discovery server's losses and returns when this participant is its client; null otherwise.
  [[nodiscard]] const ServerWatch* server_watch() const { return server_watch_.get(); }

  /// True when robot topics are bound to per-robot partitions: with DDS Security on (robot_partitions.hpp).
  [[nodiscard]] bool binds_robot_partitions() const { return options_.security.enabled; }
  /// @brief The Publisher QoS of a writer on @p topic: partition robot_<options().robot_id> for a robot
  /// topic when partitions are bound, the default otherwise.
  /// @throws std::invalid_argument for a bound robot topic on a participant without a robot id.
  [[nodiscard]] eprosima::fastdds::dds::PublisherQos publisher_qos(std::string_view topic) const;
  /// @brief The Subscriber QoS of a reader on @p topic: partition robot_* for a robot topic when partitions
  /// are bound, the default otherwise.
  [[nodiscard]] eprosima::fastdds::dds::SubscriberQos subscriber_qos(std::string_view topic) const;
  /// @brief Whether a sample on @p topic that says it is robot @p robot_id's may be taken as such: always
  /// when partitions are not bound or the topic is not a robot topic; otherwise only when its writer
  /// publishes in robot_<robot_id> (which the permissions allow only robot_<robot_id>'s identity). Each
  /// refusal is counted (refused_unbound()).
  [[nodiscard]] bool accepts(std::string_view topic, const eprosima::fastdds::dds::SampleInfo& info,
                             std::uint32_t robot_id) const;
  /// Samples accepts() refused, over every topic.
  [[nodiscard]] std::uint64_t refused_unbound() const { return refused_unbound_.load(); }

  /// @brief The topic @p topic_name of type @p type, registering the type and creating the topic the first
  /// time. @throws std::runtime_error when Fast DDS refuses.
  [[nodiscard]] eprosima::fastdds::dds::Topic& topic(const std::string& topic_name,
                                                     eprosima::fastdds::dds::TypeSupport type);

 private:
  ParticipantOptions options_;
  /// The participant's one listener (StatusMask::none(): entity statuses stay with the entities' own
  /// listeners): participant discovery to server_watch_, writer discovery to writer_partitions_, each when
  /// in use.
  class Listener : public eprosima::fastdds::dds::DomainParticipantListener {
   public:
    explicit Listener(Participant& owner) : owner_(owner) {}
    void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                                  eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
    void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                                eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;

   private:
    Participant& owner_;
  };
  WriterPartitions writer_partitions_;  // fed by listener_ when partitions are bound
  mutable std::atomic<std::uint64_t> refused_unbound_{0};
  std::shared_ptr<LinkShaper> shaper_;         // before the participant: its thread sends through it
  std::unique_ptr<ServerWatch> server_watch_;  // fed by listener_ when this is a discovery client
  Listener listener_{*this};                   // the participant's listener: outlives it
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  std::mutex topics_mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

}  // namespace speleo::qos
