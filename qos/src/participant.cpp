/// @file participant.cpp
/// @brief The owned DomainParticipant.

#include "speleo/qos/participant.hpp"

#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

namespace speleo::qos {

using namespace eprosima::fastdds::dds;

Participant::Participant(const ParticipantOptions& options, const std::filesystem::path& profiles_file)
    : options_(options) {
  load_profiles(profiles_file);
  const std::optional<LinkBudget>& budget = options_.link_budget;
  ParticipantOptions built = options_;
  if (budget && budget->pacing && budget->pacing->shape_datagrams &&
      options_.transport.kind == TransportKind::kUdp) {
    budget->validate();
    shaper_ = std::make_shared<LinkShaper>(pacer_options(*budget));
    built.wrap_udp_transport = [shaper = shaper_, inner = options_.wrap_udp_transport](auto udp) {
      return LinkShaper::wrap(shaper, inner ? inner(std::move(udp)) : std::move(udp));
    };
  }
  const DomainParticipantQos qos = make_participant_qos(built);
  if (options_.discovery_server) {
    server_watch_ = std::make_unique<ServerWatch>(discovery_server_prefix(*options_.discovery_server));
  }
  const bool listen = server_watch_ != nullptr || binds_robot_partitions();
  participant_ = DomainParticipantFactory::get_instance()->create_participant(
      options_.domain_id, qos, listen ? &listener_ : nullptr, StatusMask::none());
  if (participant_ == nullptr) {
    throw std::runtime_error("dds: could not create a participant in domain " +
                             std::to_string(options_.domain_id) + " over " +
                             std::string(to_string(options_.transport.kind)));
  }
}

namespace {

[[nodiscard]] const char* status_name(
    eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS s) {
  using Info = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
  switch (s) {
    case Info::DISCOVERED_PARTICIPANT:
      return "discovered";
    case Info::CHANGED_QOS_PARTICIPANT:
      return "changed";
    case Info::REMOVED_PARTICIPANT:
      return "removed";
    case Info::DROPPED_PARTICIPANT:
      return "dropped";
  }
  return "?";
}

/// UTC now as HH:MM:SS.mmm, to line the processes' logs up.
[[nodiscard]] std::string utc_now() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02d:%02d:%02d.%03d", tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>(ms));
  return buf;
}

}  // namespace

void Participant::Listener::on_participant_discovery(
    DomainParticipant* participant, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) {
  if (!owner_.server_watch_) return;
  // Through a discovery server, who joins and leaves is rare and what an operator debugging a link wants
  // to see (a robot that drops out and never comes back: README "Link outages").
  if (info.status != eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT) {
    std::ostringstream line;
    line << utc_now() << " dds: " << owner_.options_.name << ": participant "
         << info.info.m_participantName.to_string() << " (" << info.info.m_guid.guidPrefix << ") "
         << status_name(info.status) << "\n";
    std::clog << line.str() << std::flush;
  }
  owner_.server_watch_->on_participant_discovery(participant, std::move(info));
}

void Participant::Listener::on_publisher_discovery(DomainParticipant* participant,
                                                   eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) {
  if (owner_.binds_robot_partitions())
    owner_.writer_partitions_.on_publisher_discovery(participant, std::move(info));
}

Participant::~Participant() {
  if (shaper_) shaper_->stop();  // what is still queued is dropped; later datagrams pass straight through
  participant_->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

PublisherQos Participant::publisher_qos(std::string_view topic) const {
  PublisherQos q = PUBLISHER_QOS_DEFAULT;
  if (!binds_robot_partitions() || !is_robot_topic(topic)) return q;
  if (!options_.robot_id)
    throw std::invalid_argument(
        std::string(topic) +
        ": a robot topic's writer needs a robot participant (ParticipantOptions::robot_id)");
  q.partition().push_back(robot_partition(*options_.robot_id).c_str());
  return q;
}

SubscriberQos Participant::subscriber_qos(std::string_view topic) const {
  SubscriberQos q = SUBSCRIBER_QOS_DEFAULT;
  if (binds_robot_partitions() && is_robot_topic(topic)) q.partition().push_back(kAllRobotsPartition);
  return q;
}

bool Participant::accepts(std::string_view topic, const SampleInfo& info, std::uint32_t robot_id) const {
  if (!binds_robot_partitions() || !is_robot_topic(topic)) return true;
  // This participant's own writers are not discovered: they publish in its own robot's partition.
  const bool own = info.sample_identity.writer_guid().guidPrefix == participant_->guid().guidPrefix;
  if (own ? options_.robot_id == robot_id : writer_partitions_.speaks_for(info, robot_id)) return true;
  ++refused_unbound_;
  return false;
}

Topic& Participant::topic(const std::string& topic_name, TypeSupport type) {
  const std::lock_guard lock(topics_mutex_);
  if (auto it = topics_.find(topic_name); it != topics_.end()) return *it->second;
  const std::string type_name = type.get_type_name();
  if (participant_->find_type(type_name).empty() &&
      type.register_type(participant_) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("dds: could not register type " + type_name);
  }
  Topic* t = participant_->create_topic(topic_name, type_name, TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw std::runtime_error("dds: could not create topic " + topic_name);
  topics_.emplace(topic_name, t);
  return *t;
}

}  // namespace speleo::qos
