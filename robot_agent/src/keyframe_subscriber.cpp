/// @file keyframe_subscriber.cpp
/// @brief Subscriber -> DataReader on speleo/keyframes, profile speleo_keyframe_reader; validation and
/// sequence accounting and duplicate dropping per robot.

#include "speleo/robot_agent/keyframe_subscriber.hpp"

#include <stdexcept>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "speleo/idl/speleoPubSubTypes.h"
#include "speleo/idl/topics.hpp"

namespace speleo::robot_agent {

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

/// Gaps and reordering of a new (not duplicate) sequence number @p seq; @p first: the robot's first sample.
void note_sequence(PeerSequence& peer, std::uint64_t seq, bool first) {
  if (first) {
    peer.gaps += seq;  // keyframes 0 .. seq-1 never arrived
    peer.last_sequence = seq;
  } else if (seq > peer.last_sequence) {
    peer.gaps += seq - peer.last_sequence - 1;
    peer.last_sequence = seq;
  } else {
    ++peer.out_of_order;
  }
}

}  // namespace

KeyframeSubscriber::KeyframeSubscriber(qos::Participant& participant,
                                       const KeyframeSubscriberOptions& options, Handler handler)
    : participant_(participant), options_(options), handler_(std::move(handler)) {
  topic_ =
      &participant_.topic(std::string(idl::kKeyframes.topic), TypeSupport(new speleo::KeyframePubSubType()));
  subscriber_ = participant_.get().create_subscriber(participant_.subscriber_qos(idl::kKeyframes.topic));
  if (subscriber_ == nullptr)
    throw std::runtime_error("keyframe subscriber: could not create the subscriber");
  try {
    create_reader();
  } catch (...) {
    participant_.get().delete_subscriber(subscriber_);
    throw;
  }
}

void KeyframeSubscriber::create_reader() {
  const DataReaderQos rqos = qos::reader_qos(*subscriber_, idl::kKeyframes.reader_profile);
  reader_ = subscriber_->create_datareader(topic_, rqos, &listener_);
  if (reader_ == nullptr)
    throw std::runtime_error("keyframe subscriber: could not create the data reader (profile " +
                             std::string(idl::kKeyframes.reader_profile) + ")");
}

void KeyframeSubscriber::recreate_reader() {
  if (reader_ != nullptr && subscriber_->delete_datareader(reader_) != ReturnCode_t::RETCODE_OK)
    throw std::runtime_error("keyframe subscriber: could not delete the data reader");
  reader_ = nullptr;
  create_reader();
  const std::lock_guard lock(mutex_);
  ++stats_.reader_recreations;
}

KeyframeSubscriber::~KeyframeSubscriber() {
  subscriber_->delete_contained_entities();
  participant_.get().delete_subscriber(subscriber_);
}

KeyframeSubscriberStats KeyframeSubscriber::stats() const {
  KeyframeSubscriberStats s;
  {
    const std::lock_guard lock(mutex_);
    s = stats_;
  }
  s.events = listener_.events();
  return s;
}

bool KeyframeSubscriber::wait_for(const std::function<bool(const KeyframeSubscriberStats&)>& done,
                                  std::chrono::milliseconds timeout) const {
  std::unique_lock lock(wait_mutex_);
  return changed_.wait_for(lock, timeout, [&] { return done(stats()); });
}

std::uint64_t KeyframeSubscriber::distinct(std::uint32_t robot_id) const {
  const std::lock_guard lock(mutex_);
  const auto it = accepted_.find(robot_id);
  return it == accepted_.end() ? 0 : it->second.size();
}

std::uint64_t KeyframeSubscriber::accounted(std::uint32_t robot_id) const {
  const std::lock_guard lock(mutex_);
  const auto a = accepted_.find(robot_id);
  const auto r = refused_.find(robot_id);
  std::uint64_t n = a == accepted_.end() ? 0 : a->second.size();
  if (r != refused_.end()) {
    for (const std::uint64_t seq : r->second) n += a == accepted_.end() || a->second.count(seq) == 0 ? 1 : 0;
  }
  return n;
}

void KeyframeSubscriber::wake_waiters() {
  { const std::lock_guard lock(wait_mutex_); }  // a waiter is either before its check or asleep
  changed_.notify_all();
}

void KeyframeSubscriber::Listener::on_data_available(DataReader* reader) {
  owner_.take_all(*reader);
}

void KeyframeSubscriber::take_all(DataReader& reader) {
  speleo::Keyframe msg;
  SampleInfo info;
  while (reader.take_next_sample(&msg, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data) continue;  // instance state change (writer gone), not a sample
    if (!participant_.accepts(idl::kKeyframes.topic, info, msg.robot_id())) {
      const std::lock_guard lock(mutex_);
      ++stats_.refused_unbound;  // its writer does not speak for that robot id (robot_partitions.hpp)
      continue;
    }
    if (options_.ignore_robot_id && msg.robot_id() == *options_.ignore_robot_id) {
      const std::lock_guard lock(mutex_);
      ++stats_.ignored_own;
      continue;
    }
    const idl::KeyframeCheck check = idl::from_message(msg, options_.limits);
    if (account(msg, check) && handler_) handler_(*check.value, msg);
    if (options_.on_sample) options_.on_sample(msg.robot_id(), accounted(msg.robot_id()));
    wake_waiters();
  }
}

bool KeyframeSubscriber::account(const speleo::Keyframe& msg, const idl::KeyframeCheck& check) {
  const std::lock_guard lock(mutex_);  // one lock for the test and the insertion: readers may overlap
  ++stats_.received;
  const auto [it, first] = stats_.peers.try_emplace(msg.robot_id());
  PeerSequence& peer = it->second;
  const std::uint64_t seq = msg.sequence_number();
  ++peer.received;
  std::set<std::uint64_t>& accepted = accepted_[msg.robot_id()];
  if (accepted.count(seq) != 0) {
    ++peer.duplicates;
    ++stats_.duplicates;
    return false;
  }
  note_sequence(peer, seq, first);
  stats_.sequence_gaps = 0;
  for (const auto& [id, p] : stats_.peers) stats_.sequence_gaps += p.gaps;
  if (!check) {
    refused_[msg.robot_id()].insert(seq);  // accounted for (the stall watch), never applied
    ++stats_.rejected;
    ++stats_.rejected_by_reason[static_cast<std::size_t>(check.reason)];
    return false;
  }
  accepted.insert(seq);
  peer.distinct = accepted.size();
  ++stats_.accepted;
  return true;
}

}  // namespace speleo::robot_agent
