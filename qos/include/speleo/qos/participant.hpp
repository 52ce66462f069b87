#pragma once
/// @file participant.hpp
/// @brief An owned DomainParticipant: built from typed options after the XML profiles are loaded, torn down
/// (every contained entity) in the destructor.

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "speleo/qos/link_shaper.hpp"
#include "speleo/qos/participant_options.hpp"
#include "speleo/qos/profiles.hpp"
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

  /// @brief The topic @p topic_name of type @p type, registering the type and creating the topic the first
  /// time. @throws std::runtime_error when Fast DDS refuses.
  [[nodiscard]] eprosima::fastdds::dds::Topic& topic(const std::string& topic_name,
                                                     eprosima::fastdds::dds::TypeSupport type);

 private:
  ParticipantOptions options_;
  std::shared_ptr<LinkShaper> shaper_;         // before the participant: its thread sends through it
  std::unique_ptr<ServerWatch> server_watch_;  // the participant's listener: outlives it
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  std::mutex topics_mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

}  // namespace speleo::qos
