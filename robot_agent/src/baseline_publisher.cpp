/// @file baseline_publisher.cpp
/// @brief BaselinePublisher: change sets -> chunked samples on the method's topic, from a worker thread.

#include "speleo/robot_agent/baseline_publisher.hpp"

#include <algorithm>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <stdexcept>

#include "speleo/baselines/og_codec.hpp"
#include "speleo/idl/change_set_message.hpp"
#include "speleo/idl/speleoPubSubTypes.h"
#include "speleo/idl/topics.hpp"
#include "speleo/qos/event_counters.hpp"

namespace speleo::robot_agent {

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;
using Clock = std::chrono::steady_clock;

class BaselinePublisher::Writer {
 public:
  Writer(qos::Participant& participant, const BaselinePublisherOptions& o) : participant_(participant) {
    const bool og = o.method == baselines::MapMethod::kOg;
    const idl::TopicInfo& info = og ? idl::kOgChangeSets : idl::kOctomapChangeSets;
    Topic& topic = participant_.topic(std::string(info.topic),
                                      og ? TypeSupport(new speleo::OgChangeSetPubSubType())
                                         : TypeSupport(new speleo::OctomapChangeSetPubSubType()));
    publisher_ = participant_.get().create_publisher(participant_.publisher_qos(info.topic));
    if (publisher_ == nullptr) throw std::runtime_error(std::string(info.topic) + ": no publisher");
    DataWriterQos wqos = qos::writer_qos(*publisher_, info.writer_profile);
    if (o.use_link_budget) qos::use_link_budget(wqos);
    writer_ = publisher_->create_datawriter(&topic, wqos, &listener_);
    if (writer_ == nullptr) {
      participant_.get().delete_publisher(publisher_);
      throw std::runtime_error(std::string(info.topic) + ": could not create the data writer (profile " +
                               std::string(info.writer_profile) + ")");
    }
  }
  ~Writer() {
    publisher_->delete_contained_entities();
    participant_.get().delete_publisher(publisher_);
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  template <typename Msg>
  [[nodiscard]] bool write(const Msg& m) {
    return writer_->write(const_cast<Msg*>(&m));
  }
  [[nodiscard]] bool acknowledged(std::chrono::milliseconds timeout) {
    const eprosima::fastrtps::Duration_t d{static_cast<std::int32_t>(timeout.count() / 1000),
                                           static_cast<std::uint32_t>((timeout.count() % 1000) * 1000000)};
    return writer_->wait_for_acknowledgments(d) == ReturnCode_t::RETCODE_OK;
  }

 private:
  qos::Participant& participant_;
  qos::CountingWriterListener listener_;  // outlives the writer
  Publisher* publisher_ = nullptr;
  DataWriter* writer_ = nullptr;
};

BaselinePublisher::BaselinePublisher(qos::Participant& participant, const BaselinePublisherOptions& options)
    : options_(options) {
  if (options_.method == baselines::MapMethod::kGmm)
    throw std::invalid_argument("baseline publisher: method must be og or om");
  if (options_.use_link_budget && !participant.options().link_budget)
    throw std::invalid_argument("baseline publisher: use_link_budget needs a participant with a link budget");
  if (options_.queue_limit_s > 0.0) {
    if (options_.method != baselines::MapMethod::kOg)
      throw std::invalid_argument("baseline.queue_limit_s: og only (an OM .ot stream cannot be cut)");
    if (!options_.use_link_budget)
      throw std::invalid_argument("baseline.queue_limit_s: needs a link budget (dds.link_budget)");
    const qos::LinkBudget& b = *participant.options().link_budget;
    // Drains at what the flow controller admits per period.
    const double rate = 1000.0 * static_cast<double>(b.bytes_per_period - qos::link_budget_reserve(b)) /
                        static_cast<double>(b.period_ms);
    drop_queue_.emplace(explore::tbf_drop_queue(rate, options_.queue_limit_s,
                                                baselines::og_bytes(baselines::kOgPacketCells)));
  }
  writer_ = std::make_unique<Writer>(participant, options_);
  thread_ = std::thread([this] { loop(); });
}

BaselinePublisher::~BaselinePublisher() {
  {
    const std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  writer_.reset();
}

void BaselinePublisher::publish(std::vector<occupancy::KeyedLogOdds> changes) {
  if (changes.empty()) return;
  {
    const std::lock_guard lock(mutex_);
    ++stats_.change_sets_made;
    if (drop_queue_) admit(changes);
    if (changes.empty()) return;
    queued_voxel_bytes_ += 8 * changes.size();
    queue_.push_back(std::move(changes));
    stats_.bytes_queued = queued_voxel_bytes_ + (stats_.wire_bytes - stats_.bytes_acknowledged);
    stats_.max_bytes_queued = std::max(stats_.max_bytes_queued, stats_.bytes_queued);
  }
  wake_.notify_all();
}

void BaselinePublisher::admit(std::vector<occupancy::KeyedLogOdds>& changes) {
  const double t = std::chrono::duration<double>(Clock::now() - started_).count();
  (void)drop_queue_->advance(std::max(t, drop_queue_->now()));
  std::vector<occupancy::KeyedLogOdds> kept;
  for (std::size_t first = 0; first < changes.size(); first += baselines::kOgPacketCells) {
    const std::size_t cells = std::min(baselines::kOgPacketCells, changes.size() - first);
    const std::size_t bytes = baselines::og_bytes(cells);
    ++stats_.packets_offered;
    stats_.bytes_offered += bytes;
    if (drop_queue_->offer(drop_queue_->now(), bytes, next_packet_++)) {
      const auto begin = changes.begin() + static_cast<std::ptrdiff_t>(first);
      kept.insert(kept.end(), begin, begin + static_cast<std::ptrdiff_t>(cells));
    } else {  // as a tbf: this packet does not fit the queue, so it is never sent
      ++stats_.packets_dropped;
      stats_.bytes_dropped += bytes;
    }
  }
  stats_.voxels_dropped += changes.size() - kept.size();
  changes = std::move(kept);
}

bool BaselinePublisher::idle() const {
  const std::lock_guard lock(mutex_);
  return queue_.empty() && !busy_ && stats_.bytes_acknowledged == stats_.wire_bytes;
}

BaselinePublisherStats BaselinePublisher::stats() const {
  const std::lock_guard lock(mutex_);
  return stats_;
}

void BaselinePublisher::loop() {
  std::unique_lock lock(mutex_);
  while (true) {
    if (queue_.empty()) {
      if (stop_) return;
      if (stats_.bytes_acknowledged != stats_.wire_bytes) {
        const std::uint64_t written = stats_.wire_bytes;
        lock.unlock();
        const bool acked = writer_->acknowledged(std::chrono::milliseconds(100));
        lock.lock();
        if (acked) stats_.bytes_acknowledged = written;
        stats_.bytes_queued = queued_voxel_bytes_ + (stats_.wire_bytes - stats_.bytes_acknowledged);
        continue;
      }
      wake_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      continue;
    }
    std::vector<occupancy::KeyedLogOdds> changes = std::move(queue_.front());
    queue_.pop_front();
    queued_voxel_bytes_ -= 8 * changes.size();
    busy_ = true;
    const std::uint64_t first = next_sequence_;
    lock.unlock();

    const auto t0 = Clock::now();
    std::uint64_t chunks = 0, payload = 0, wire = 0, retries = 0, failures = 0;
    const auto send = [&](const auto& messages, auto serialized_size) {
      for (const auto& m : messages) {
        while (!writer_->write(m)) {  // history full (KEEP_ALL under the budget): wait and retry
          if (stop_requested()) {
            ++failures;
            return;
          }
          ++retries;
        }
        ++chunks;
        payload += idl::payload_bytes(m);
        wire += serialized_size(m) + 4;  // + encapsulation header
      }
    };
    double encode_ms = 0.0;
    if (options_.method == baselines::MapMethod::kOg) {
      const auto messages =
          idl::og_change_set_messages(options_.robot_id, first, changes, options_.resolution);
      encode_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      send(messages,
           [](const speleo::OgChangeSet& m) { return speleo::OgChangeSet::getCdrSerializedSize(m); });
    } else {
      const auto messages =
          idl::octomap_change_set_messages(options_.robot_id, first, changes, options_.resolution);
      encode_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      send(messages, [](const speleo::OctomapChangeSet& m) {
        return speleo::OctomapChangeSet::getCdrSerializedSize(m);
      });
    }

    lock.lock();
    busy_ = false;
    next_sequence_ = first + chunks;
    stats_.encode_ms.push_back(encode_ms);
    stats_.chunks_published += chunks;
    stats_.bytes_published += payload;
    stats_.wire_bytes += wire;
    stats_.voxels_published += changes.size();
    stats_.write_retries += retries;
    stats_.write_failures += failures;
    if (failures == 0) ++stats_.change_sets_published;
    stats_.bytes_queued = queued_voxel_bytes_ + (stats_.wire_bytes - stats_.bytes_acknowledged);
    stats_.max_bytes_queued = std::max(stats_.max_bytes_queued, stats_.bytes_queued);
  }
}

}  // namespace speleo::robot_agent
