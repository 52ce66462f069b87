/// @file event_counters.cpp
/// @brief Counting listeners: every status callback updates a counter under a mutex and wakes waiters.

#include "speleo/qos/event_counters.hpp"

namespace speleo::qos {

using namespace eprosima::fastdds::dds;

WriterEvents CountingWriterListener::events() const {
  const std::lock_guard lock(mutex_);
  return events_;
}

bool CountingWriterListener::wait_for(const std::function<bool(const WriterEvents&)>& done,
                                      std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return done(events_); });
}

void CountingWriterListener::on_publication_matched(DataWriter*, const PublicationMatchedStatus& info) {
  {
    const std::lock_guard lock(mutex_);
    events_.matched_readers = info.current_count;
    events_.matched_total = static_cast<std::uint64_t>(info.total_count);
  }
  changed_.notify_all();
}

void CountingWriterListener::on_offered_deadline_missed(DataWriter*,
                                                        const OfferedDeadlineMissedStatus& status) {
  {
    const std::lock_guard lock(mutex_);
    events_.offered_deadline_missed = static_cast<std::uint64_t>(status.total_count);
  }
  changed_.notify_all();
}

void CountingWriterListener::on_offered_incompatible_qos(DataWriter*,
                                                         const OfferedIncompatibleQosStatus& status) {
  {
    const std::lock_guard lock(mutex_);
    events_.offered_incompatible_qos = static_cast<std::uint64_t>(status.total_count);
  }
  changed_.notify_all();
}

void CountingWriterListener::on_liveliness_lost(DataWriter*, const LivelinessLostStatus& status) {
  {
    const std::lock_guard lock(mutex_);
    events_.liveliness_lost = static_cast<std::uint64_t>(status.total_count);
  }
  changed_.notify_all();
}

ReaderEvents CountingReaderListener::events() const {
  const std::lock_guard lock(mutex_);
  return events_;
}

bool CountingReaderListener::wait_for(const std::function<bool(const ReaderEvents&)>& done,
                                      std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return done(events_); });
}

void CountingReaderListener::on_subscription_matched(DataReader*, const SubscriptionMatchedStatus& info) {
  {
    const std::lock_guard lock(mutex_);
    events_.matched_writers = info.current_count;
    events_.matched_total = static_cast<std::uint64_t>(info.total_count);
    if (info.current_count_change < 0)
      events_.unmatched_total += static_cast<std::uint64_t>(-info.current_count_change);
  }
  changed_.notify_all();
  on_events_changed();
}

void CountingReaderListener::on_requested_deadline_missed(DataReader*,
                                                          const RequestedDeadlineMissedStatus& status) {
  {
    const std::lock_guard lock(mutex_);
    events_.requested_deadline_missed = static_cast<std::uint64_t>(status.total_count);
  }
  changed_.notify_all();
  on_events_changed();
}

void CountingReaderListener::on_requested_incompatible_qos(DataReader*,
                                                           const RequestedIncompatibleQosStatus& status) {
  {
    const std::lock_guard lock(mutex_);
    events_.requested_incompatible_qos = static_cast<std::uint64_t>(status.total_count);
  }
  changed_.notify_all();
  on_events_changed();
}

void CountingReaderListener::on_sample_lost(DataReader*, const SampleLostStatus& status) {
  {
    const std::lock_guard lock(mutex_);
    events_.samples_lost = static_cast<std::uint64_t>(status.total_count);
  }
  changed_.notify_all();
  on_events_changed();
}

void CountingReaderListener::on_sample_rejected(DataReader*, const SampleRejectedStatus& status) {
  {
    const std::lock_guard lock(mutex_);
    events_.samples_rejected = static_cast<std::uint64_t>(status.total_count);
  }
  changed_.notify_all();
  on_events_changed();
}

void CountingReaderListener::on_liveliness_changed(DataReader*, const LivelinessChangedStatus& status) {
  {
    const std::lock_guard lock(mutex_);
    events_.alive_writers = status.alive_count;
    if (status.not_alive_count_change > 0)
      events_.liveliness_lost_total += static_cast<std::uint64_t>(status.not_alive_count_change);
  }
  changed_.notify_all();
  on_events_changed();
}

}  // namespace speleo::qos
