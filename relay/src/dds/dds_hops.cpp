/// @file dds_hops.cpp
/// @brief Clock, conversions, hop writer/reader pairs.

#include "speleo/relay/dds_hops.hpp"

#include <cmath>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>

#include "speleo/idl/speleoPubSubTypes.h"
#include "speleo/idl/topics.hpp"
#include "speleo/qos/profiles.hpp"

namespace speleo::relay {

using namespace eprosima::fastdds::dds;

double MissionClock::now_s() const {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                      std::chrono::system_clock::now().time_since_epoch())
                      .count();
  return (static_cast<double>(ns) - static_cast<double>(epoch_ns)) * 1e-9 * scale;
}

std::chrono::system_clock::time_point MissionClock::wall(double s) const {
  const double ns = static_cast<double>(epoch_ns) + s / scale * 1e9;
  return std::chrono::system_clock::time_point(
      std::chrono::duration_cast<std::chrono::system_clock::duration>(
          std::chrono::nanoseconds(static_cast<std::int64_t>(ns))));
}

std::string relay_hop_topic(const std::string& hop_name) {
  return std::string(idl::kRelayHops.topic) + "/" + hop_name;
}

speleo::RelayPacket to_message(const Packet& p, std::uint32_t hop, const MissionClock& clock, double start_s,
                               double finish_s) {
  speleo::RelayPacket m;
  m.hop_index(hop);
  m.epoch_ns(clock.epoch_ns);
  m.time_scale(clock.scale);
  m.start_s(start_s);
  m.finish_s(finish_s);
  m.source_id(p.source_id);
  m.product_id(p.product_id);
  m.data_class(static_cast<speleo::DataClass>(p.data_class));
  m.robot_id(p.robot_id);
  m.robot_sequence(p.robot_sequence);
  m.priority(p.priority);
  m.offered_s(p.offered_s);
  m.deadline_s(std::isfinite(p.deadline_s) ? p.deadline_s : -1.0);
  m.chunk_index(p.chunk_index);
  m.chunk_count(p.chunk_count);
  m.total_bytes(p.total_bytes);
  m.payload(p.payload);
  return m;
}

Packet from_message(const speleo::RelayPacket& m) {
  Packet p;
  p.source_id = m.source_id();
  p.product_id = m.product_id();
  p.chunk_index = m.chunk_index();
  p.uid = packet_uid(p.source_id, p.product_id, p.chunk_index);
  p.data_class = static_cast<DataClass>(m.data_class());
  p.robot_id = m.robot_id();
  p.robot_sequence = m.robot_sequence();
  p.priority = m.priority();
  p.offered_s = m.offered_s();
  p.deadline_s = m.deadline_s() < 0.0 ? kNoDeadline : m.deadline_s();
  p.chunk_count = m.chunk_count();
  p.total_bytes = m.total_bytes();
  p.payload = m.payload();
  p.payload_bytes = p.payload.size();
  return p;
}

ProductResult from_product(const speleo::MapProduct& m, double offered_s, const RelayConfig& config) {
  ProductResult r;
  const auto cls = static_cast<std::uint32_t>(m.data_class());
  if (cls >= kDataClassCount) return {std::nullopt, "unknown data class " + std::to_string(cls)};
  if (m.chunk_count() == 0 || m.chunk_index() >= m.chunk_count())
    return {std::nullopt, "chunk_index " + std::to_string(m.chunk_index()) + " not below chunk_count " +
                              std::to_string(m.chunk_count())};
  if (m.payload().empty()) return {std::nullopt, "empty payload"};
  if (m.payload().size() > m.total_bytes()) return {std::nullopt, "payload larger than total_bytes"};
  Packet p;
  p.source_id = m.source_id();
  p.product_id = m.product_id();
  p.chunk_index = m.chunk_index();
  p.uid = packet_uid(p.source_id, p.product_id, p.chunk_index);
  p.data_class = static_cast<DataClass>(cls);
  p.robot_id = m.robot_id();
  p.robot_sequence = m.robot_sequence();
  p.priority = m.priority();
  p.offered_s = offered_s;
  if (m.deadline_ns() == 0) {
    const double rel = config.of(p.data_class).deadline_s;
    p.deadline_s = rel > 0.0 ? offered_s + rel : kNoDeadline;
  } else {
    p.deadline_s =
        offered_s + (static_cast<double>(m.deadline_ns()) - static_cast<double>(m.stamp_ns())) * 1e-9;
  }
  p.chunk_count = m.chunk_count();
  p.total_bytes = m.total_bytes();
  p.payload = m.payload();
  p.payload_bytes = p.payload.size();
  r.packet = std::move(p);
  return r;
}

speleo::MapProduct to_product(const Packet& p, std::uint64_t stamp_ns) {
  speleo::MapProduct m;
  m.source_id(p.source_id);
  m.product_id(p.product_id);
  m.data_class(static_cast<speleo::DataClass>(p.data_class));
  m.robot_id(p.robot_id);
  m.robot_sequence(p.robot_sequence);
  m.stamp_ns(stamp_ns);
  m.priority(p.priority);
  m.deadline_ns(std::isfinite(p.deadline_s)
                    ? stamp_ns + static_cast<std::uint64_t>(std::max(0.0, p.deadline_s - p.offered_s) * 1e9)
                    : 0);
  m.chunk_index(p.chunk_index);
  m.chunk_count(p.chunk_count);
  m.total_bytes(p.total_bytes);
  m.payload(p.payload);
  return m;
}

namespace {

Duration_t wall_period(const RelayConfig& config) {
  const double s = config.dds_deadline_s / config.time_scale;
  const auto sec = static_cast<std::int32_t>(std::floor(s));
  return Duration_t(sec, static_cast<std::uint32_t>((s - sec) * 1e9));
}

qos::ParticipantOptions hop_options(const HopConfig& hop, const RelayConfig& config,
                                    qos::ParticipantOptions base, double& bytes_per_s) {
  bytes_per_s = hop.rate_bps / 8.0 * config.time_scale * kFlowHeadroom;
  // A period whose budget holds at least one 1500-byte datagram, 10 ms at the least.
  const double per_ms = bytes_per_s / 1000.0;
  const auto period = static_cast<std::uint64_t>(std::clamp(std::ceil(1500.0 / per_ms), 10.0, 1000.0));
  qos::LinkBudget b;
  b.period_ms = period;
  b.bytes_per_period =
      static_cast<std::uint32_t>(std::max(512.0, std::floor(per_ms * static_cast<double>(period))));
  bytes_per_s = b.bytes_per_period * 1000.0 / static_cast<double>(period);
  base.name = "speleo-relay-" + hop.name;
  base.link_budget = b;
  return base;
}

}  // namespace

struct HopLink::Impl {
  std::unique_ptr<qos::Participant> participant;
  qos::CountingWriterListener listener;
  Publisher* publisher = nullptr;
  DataWriter* writer = nullptr;
};

HopLink::HopLink(const HopConfig& hop, const RelayConfig& config, const qos::ParticipantOptions& base)
    : impl_(std::make_unique<Impl>()) {
  impl_->participant = std::make_unique<qos::Participant>(hop_options(hop, config, base, flow_bytes_per_s_));
  auto& dp = impl_->participant->get();
  Topic& topic =
      impl_->participant->topic(relay_hop_topic(hop.name), TypeSupport(new speleo::RelayPacketPubSubType()));
  impl_->publisher = dp.create_publisher(PUBLISHER_QOS_DEFAULT);
  if (!impl_->publisher) throw std::runtime_error(hop.name + ": could not create the publisher");
  DataWriterQos q = qos::writer_qos(*impl_->publisher, idl::kRelayHops.writer_profile);
  qos::use_link_budget(q);
  q.deadline().period = wall_period(config);
  impl_->writer = impl_->publisher->create_datawriter(&topic, q, &impl_->listener);
  if (!impl_->writer) throw std::runtime_error(hop.name + ": could not create the hop writer");
}

HopLink::~HopLink() {
  impl_->publisher->delete_contained_entities();
  impl_->participant->get().delete_publisher(impl_->publisher);
}

bool HopLink::write(const speleo::RelayPacket& m) {
  return impl_->writer->write(const_cast<speleo::RelayPacket*>(&m));
}

qos::WriterEvents HopLink::writer_events() const {
  return impl_->listener.events();
}

struct HopReader::Impl {
  class Listener : public qos::CountingReaderListener {
   public:
    explicit Listener(HopLink::Receive r) : receive_(std::move(r)) {}
    void on_data_available(DataReader* reader) override {
      speleo::RelayPacket m;
      SampleInfo info;
      while (reader->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (info.valid_data) receive_(m);
      }
    }

   private:
    HopLink::Receive receive_;
  };
  explicit Impl(HopLink::Receive r) : listener(std::move(r)) {}
  qos::Participant* participant = nullptr;
  Listener listener;
  Subscriber* subscriber = nullptr;
  DataReader* reader = nullptr;
};

HopReader::HopReader(qos::Participant& participant, const HopConfig& hop, const RelayConfig& config,
                     HopLink::Receive on_packet)
    : impl_(std::make_unique<Impl>(std::move(on_packet))) {
  impl_->participant = &participant;
  Topic& topic =
      participant.topic(relay_hop_topic(hop.name), TypeSupport(new speleo::RelayPacketPubSubType()));
  impl_->subscriber = participant.get().create_subscriber(SUBSCRIBER_QOS_DEFAULT);
  if (!impl_->subscriber) throw std::runtime_error(hop.name + ": could not create the subscriber");
  DataReaderQos q = qos::reader_qos(*impl_->subscriber, idl::kRelayHops.reader_profile);
  q.deadline().period = wall_period(config);
  impl_->reader = impl_->subscriber->create_datareader(&topic, q, &impl_->listener);
  if (!impl_->reader) throw std::runtime_error(hop.name + ": could not create the hop reader");
}

HopReader::~HopReader() {
  impl_->subscriber->delete_contained_entities();
  impl_->participant->get().delete_subscriber(impl_->subscriber);
}

qos::ReaderEvents HopReader::events() const {
  return impl_->listener.events();
}

bool HopReader::wait_matched(std::chrono::milliseconds timeout) const {
  return impl_->listener.wait_for([](const qos::ReaderEvents& e) { return e.matched_writers > 0; }, timeout);
}

}  // namespace speleo::relay
