/// @file keyframe_publisher.cpp
/// @brief Publisher -> DataWriter on speleo/keyframes, profile speleo_keyframe_writer.

#include "speleo/robot_agent/keyframe_publisher.hpp"

#include <algorithm>
#include <iostream>
#include <stdexcept>

#include "speleo/idl/speleoPubSubTypes.h"
#include "speleo/idl/topics.hpp"

namespace speleo::robot_agent {

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {
[[nodiscard]] eprosima::fastrtps::Duration_t to_duration(std::chrono::milliseconds ms) {
  return {static_cast<std::int32_t>(ms.count() / 1000),
          static_cast<std::uint32_t>((ms.count() % 1000) * 1000000)};
}
}  // namespace

KeyframePublisher::KeyframePublisher(qos::Participant& participant, const KeyframePublisherOptions& options)
    : participant_(participant), options_(options) {
  if (options_.use_link_budget && !participant_.options().link_budget)
    throw std::invalid_argument("keyframe publisher: use_link_budget needs a participant with a link budget");
  Topic& topic =
      participant_.topic(std::string(idl::kKeyframes.topic), TypeSupport(new speleo::KeyframePubSubType()));
  topic_ = &topic;
  publisher_ = participant_.get().create_publisher(participant_.publisher_qos(idl::kKeyframes.topic));
  if (publisher_ == nullptr) throw std::runtime_error("keyframe publisher: could not create the publisher");
  writer_ = create_writer();
  if (writer_ == nullptr) {
    participant_.get().delete_publisher(publisher_);
    throw std::runtime_error("keyframe publisher: could not create the data writer (profile " +
                             std::string(idl::kKeyframes.writer_profile) + ")");
  }
  try {
    if (options_.pacing) {
      pacer_ = std::make_unique<qos::LinkPacer>(*options_.pacing);  // throws on bad options
      shaper_ = participant_.shaper();
      shape(writer_);
    }
    if (!options_.outbox.empty()) open_outbox();  // replayed samples wait in queue_ when paced
  } catch (...) {
    publisher_->delete_contained_entities();
    participant_.get().delete_publisher(publisher_);
    throw;
  }
  if (pacer_) sender_ = std::thread([this] { send_loop(); });
}

DataWriter* KeyframePublisher::create_writer() {
  DataWriterQos wqos = qos::writer_qos(*publisher_, idl::kKeyframes.writer_profile);
  if (options_.use_link_budget) qos::use_link_budget(wqos);
  return publisher_->create_datawriter(topic_, wqos, &listener_);
}

void KeyframePublisher::shape(const DataWriter* writer) {
  if (shaper_ == nullptr) return;
  const auto& id = writer->guid().entityId.value;
  shaper_->shape_writer({id[0], id[1], id[2], id[3]});
}

std::size_t KeyframePublisher::renew_writer() {
  {
    const std::lock_guard lock(writer_mutex_);
    DataWriter* fresh = create_writer();
    if (fresh == nullptr) {
      std::cerr << "keyframe publisher: could not create a new data writer; keeping the old one" << std::endl;
      return 0;
    }
    shape(fresh);
    if (publisher_->delete_datawriter(writer_) != ReturnCode_t::RETCODE_OK)
      std::cerr << "keyframe publisher: the old data writer could not be deleted" << std::endl;
    writer_ = fresh;
    first_match_.reset();  // the new writer's first match settles again (wait_for_matched_reader)
  }
  if (pacer_) {
    // Every sample still queued is in history_ too: the whole history goes out again, in order, once.
    const std::lock_guard lock(queue_mutex_);
    queue_.clear();
  }
  for (const speleo::Keyframe& msg : history_) (void)enqueue_or_write(msg);  // a failed write is counted
  ++renewals_;
  return history_.size();
}

void KeyframePublisher::open_outbox() {
  outbox_ = std::make_unique<KeyframeOutbox>(options_.outbox, options_.robot_id);
  const OutboxReadReport& r = outbox_->read_report();
  if (!r.tail_problem.empty())
    std::cerr << "keyframe outbox " << options_.outbox.string() << ": cut off a bad tail of "
              << r.dropped_bytes << " bytes (" << r.tail_problem << "), never published" << std::endl;
  // A restart: what the last run published goes out again (transient-local history, so late readers get it
  // too); receivers drop what they hold by (robot_id, sequence_number).
  for (const speleo::Keyframe& msg : outbox_->replayed()) {
    history_.push_back(msg);
    (void)enqueue_or_write(msg);  // a failed write is counted
    ++replayed_;
  }
  if (outbox_->last_sequence()) next_sequence_ = *outbox_->last_sequence() + 1;
  outbox_records_ = outbox_->records();
}

KeyframePublisher::~KeyframePublisher() {
  if (sender_.joinable()) {
    {
      const std::lock_guard lock(queue_mutex_);
      stop_ = true;
    }
    queue_cv_.notify_all();
    sender_.join();
  }
  publisher_->delete_contained_entities();
  participant_.get().delete_publisher(publisher_);
}

bool KeyframePublisher::publish(const gmm::KeyframeGmm& kf) {
  const speleo::Keyframe msg = idl::to_message(kf, {options_.robot_id, next_sequence_, 0}, options_.encoding);
  return publish_message(msg);
}

bool KeyframePublisher::publish_message(const speleo::Keyframe& msg) {
  next_sequence_ = msg.sequence_number() + 1;
  if (!outbox_) {
    history_.push_back(msg);
    return enqueue_or_write(msg);
  }
  held_.push_back(msg);
  return release_held();
}

bool KeyframePublisher::release_held() {
  bool written = true;
  while (!held_.empty()) {
    const speleo::Keyframe& msg = held_.front();
    std::string error;
    const KeyframeOutbox::Durability d = outbox_->make_durable(msg, error);
    if (d == KeyframeOutbox::Durability::kNone) {  // its number could be used again: it must not go out
      if (outbox_holds_++ == 0)
        std::cerr << "keyframe outbox: " << error << " (keyframe " << msg.sequence_number()
                  << " held back until its number can be made durable; further holds only counted)"
                  << std::endl;
      held_now_ = held_.size();
      return false;
    }
    if (d == KeyframeOutbox::Durability::kClaimed && outbox_failures_++ == 0)  // sent without its record
      std::cerr << "keyframe outbox: " << error << " (keyframe " << msg.sequence_number()
                << " published with its number claimed, not replayable; further failures only counted)"
                << std::endl;
    outbox_records_ = outbox_->records();
    history_.push_back(msg);
    written = enqueue_or_write(msg) && written;
    held_.pop_front();
  }
  held_now_ = 0;
  return written;
}

const std::vector<speleo::Keyframe>& KeyframePublisher::replayed() const {
  static const std::vector<speleo::Keyframe> none;
  return outbox_ ? outbox_->replayed() : none;
}

void KeyframePublisher::release_replayed() {
  if (outbox_) outbox_->release_replayed();
}

bool KeyframePublisher::enqueue_or_write(const speleo::Keyframe& msg) {
  if (!pacer_) return write_now(msg);
  {
    const std::lock_guard lock(queue_mutex_);
    queue_.push_back(msg);
  }
  queue_cv_.notify_all();
  return true;
}

void KeyframePublisher::send_loop() {
  std::unique_lock lock(queue_mutex_);
  for (;;) {
    queue_cv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
    if (stop_) return;  // what is still queued is dropped (stats().queued said so)
    speleo::Keyframe msg = std::move(queue_.front());
    queue_.pop_front();
    sending_ = true;
    lock.unlock();
    if (shaper_ != nullptr) {
      write_shaped(msg);
    } else if (wait_for_matched_reader()) {
      // The slot is on the pacer's clock; the wait is bounded by the queue ahead, not by luck.
      (void)pacer_->wait_for_slot(options_.wire_cost.of(speleo::Keyframe::getCdrSerializedSize(msg) + 4));
      (void)write_now(msg);  // counted either way
    }
    lock.lock();
    sending_ = false;
    queue_cv_.notify_all();
  }
}

bool KeyframePublisher::wait_for_matched_reader() {
  // The reader's side of a match may lag the writer's by a few milliseconds: a sample written in between is
  // dropped there and repaired (its bytes twice on the link). So a new writer's first match is given a
  // quarter of a second (2.5 heartbeat periods) before the first release.
  constexpr auto kSettle = std::chrono::milliseconds(250);
  for (;;) {
    std::optional<std::chrono::steady_clock::time_point> release_at;
    {
      const std::lock_guard lock(writer_mutex_);
      PublicationMatchedStatus status;
      if (writer_->get_publication_matched_status(status) == ReturnCode_t::RETCODE_OK &&
          status.current_count > 0) {
        if (settled_writer_ == writer_) return true;
        if (!first_match_) first_match_ = std::chrono::steady_clock::now();
        release_at = *first_match_ + kSettle;
        if (std::chrono::steady_clock::now() >= *release_at) {
          settled_writer_ = writer_;
          first_match_.reset();
          return true;
        }
      }
    }
    std::unique_lock lock(queue_mutex_);  // woken at once by the destructor
    const auto until = release_at.value_or(std::chrono::steady_clock::now() + std::chrono::milliseconds(20));
    if (queue_cv_.wait_until(lock, until, [this] { return stop_; })) return false;
  }
}

void KeyframePublisher::write_shaped(const speleo::Keyframe& msg) {
  // Datagrams queued keep the link busy while the next sample is fragmented and handed down, and let the
  // shaper catch up on its grid when its thread woke late (an empty queue restarts the grid: time lost).
  const std::uint64_t keep = 8ull * participant_.options().link_budget->pacing->datagram_mtu_bytes;
  for (;;) {
    if (shaper_->wait_backlog_at_most(keep,
                                      std::chrono::steady_clock::now() + std::chrono::milliseconds(100)))
      break;
    const std::lock_guard lock(queue_mutex_);
    if (stop_) return;
  }
  const std::uint64_t offered = shaper_->stats().offered_bytes;
  const std::uint64_t payload = speleo::Keyframe::getCdrSerializedSize(msg) + 4;
  (void)write_now(msg);  // counted either way
  // The sample reaches the shaper through the flow controller's thread: wait until it did (its datagrams
  // carry more IP bytes than its payload), so this thread does not run ahead of the link. Without a matched
  // reader nothing is sent: the wait ends after 200 ms and the sample stays in the writer's history.
  (void)shaper_->wait_caught_up(offered + payload, UINT64_MAX,
                                std::chrono::steady_clock::now() + std::chrono::milliseconds(200));
}

bool KeyframePublisher::write_now(const speleo::Keyframe& msg) {
  const std::lock_guard lock(writer_mutex_);
  // write() takes a non-const pointer but does not modify the sample.
  if (!writer_->write(const_cast<speleo::Keyframe*>(&msg))) {
    ++failures_;
    return false;
  }
  if (written_any_ && msg.sequence_number() <= last_written_) {
    ++rewritten_;  // renew_writer(): a keyframe already published
    return true;
  }
  written_any_ = true;
  last_written_ = msg.sequence_number();
  ++published_;
  bytes_ += speleo::Keyframe::getCdrSerializedSize(msg) + 4;  // + encapsulation header
  return true;
}

KeyframePublisherStats KeyframePublisher::stats() const {
  KeyframePublisherStats s;
  s.keyframes_published = published_;
  s.bytes_published = bytes_;
  s.write_failures = failures_;
  s.replayed = replayed_;
  s.outbox_records = outbox_records_;
  s.outbox_failures = outbox_failures_;
  s.outbox_holds = outbox_holds_;
  s.held = held_now_;
  s.writer_renewals = renewals_;
  s.rewritten = rewritten_;
  if (pacer_) {
    {
      const std::lock_guard lock(queue_mutex_);
      s.queued = queue_.size() + (sending_ ? 1 : 0);
    }
    s.paced_wire_bytes = shaper_ != nullptr ? shaper_->stats().ip_bytes : pacer_->bytes_released();
    s.shaped = shaper_ != nullptr;
  }
  s.events = listener_.events();
  return s;
}

bool KeyframePublisher::wait_for_readers(int readers, std::chrono::milliseconds timeout) const {
  return listener_.wait_for([readers](const qos::WriterEvents& e) { return e.matched_readers >= readers; },
                            timeout);
}

bool KeyframePublisher::wait_for_acknowledgments(std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  if (pacer_) {
    std::unique_lock lock(queue_mutex_);
    if (!queue_cv_.wait_until(lock, deadline, [this] { return queue_.empty() && !sending_; })) return false;
  }
  const auto left =
      std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
  return writer_->wait_for_acknowledgments(to_duration(std::max(left, std::chrono::milliseconds(0)))) ==
         ReturnCode_t::RETCODE_OK;
}

}  // namespace speleo::robot_agent
