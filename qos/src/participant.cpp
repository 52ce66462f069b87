/// @file participant.cpp
/// @brief The owned DomainParticipant.

#include "speleo/qos/participant.hpp"

#include <stdexcept>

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
  participant_ = DomainParticipantFactory::get_instance()->create_participant(
      options_.domain_id, qos, server_watch_.get(), StatusMask::none());
  if (participant_ == nullptr) {
    throw std::runtime_error("dds: could not create a participant in domain " +
                             std::to_string(options_.domain_id) + " over " +
                             std::string(to_string(options_.transport.kind)));
  }
}

Participant::~Participant() {
  if (shaper_) shaper_->stop();  // what is still queued is dropped; later datagrams pass straight through
  participant_->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant_);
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
