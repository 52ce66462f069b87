#pragma once
/// @file server_watch.hpp
/// @brief What a discovery client knows of its discovery server: how often the server was lost (its lease
/// ran out, or it said goodbye) and how often it came back.
///
/// Why it matters: a Fast DDS 2.9 discovery client checks the liveliness of its server only, never of the
/// participants it learned through it (PDPClient: "other clients liveliness is provided through server's PDP
/// discovery data"). Through an outage longer than the leases, the server drops this client and tells
/// everybody, so the peers re-match this client's endpoints from scratch when it is back; this client,
/// which heard nothing, keeps its old proxies of the peers' endpoints. A reliable writer's old proxy of a
/// reader then ignores the re-matched reader's requests for samples below what it had acknowledged
/// (ReaderProxy::requested_changes_set), and that reader may never be served again. The server's return
/// after a loss is the moment to renew such a writer (KeyframePublisher::renew_writer).

#include <atomic>
#include <cstdint>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/rtps/common/GuidPrefix_t.hpp>

namespace speleo::qos {

/// @brief A DomainParticipantListener (installed with StatusMask::none(): entity statuses stay with the
/// entities' own listeners) that counts the losses and returns of one server.
class ServerWatch : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  explicit ServerWatch(const eprosima::fastrtps::rtps::GuidPrefix_t& server) : server_(server) {}

  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;

  /// Times the server was dropped (lease) or removed since the participant started.
  [[nodiscard]] std::uint64_t losses() const { return losses_.load(); }
  /// Times it was discovered again after a loss.
  [[nodiscard]] std::uint64_t returns() const { return returns_.load(); }
  /// The server is lost now (a loss not yet followed by its return).
  [[nodiscard]] bool lost() const { return lost_.load(); }

 private:
  eprosima::fastrtps::rtps::GuidPrefix_t server_;
  std::atomic<std::uint64_t> losses_{0}, returns_{0};
  std::atomic<bool> lost_{false};
};

}  // namespace speleo::qos
