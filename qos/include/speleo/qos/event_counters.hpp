#pragma once
/// @file event_counters.hpp
/// @brief Listeners that count what DDS reports about a writer or reader (deadline misses, matches,
/// liveliness, lost and rejected samples), so that nothing is silent, and let callers wait on the counts.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>

#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>

namespace speleo::qos {

/// @brief A writer's counters (a snapshot).
struct WriterEvents {
  std::uint64_t offered_deadline_missed = 0;  ///< periods in which the writer wrote nothing
  std::uint64_t offered_incompatible_qos = 0;
  std::uint64_t liveliness_lost = 0;
  std::int32_t matched_readers = 0;  ///< readers matched now
  std::uint64_t matched_total = 0;   ///< readers ever matched
};

/// @brief A reader's counters (a snapshot).
struct ReaderEvents {
  std::uint64_t requested_deadline_missed = 0;  ///< periods in which a matched writer's instance was silent
  std::uint64_t requested_incompatible_qos = 0;
  std::uint64_t samples_lost = 0;
  std::uint64_t samples_rejected = 0;       ///< refused by the reader's resource limits
  std::int32_t matched_writers = 0;         ///< writers matched now
  std::uint64_t matched_total = 0;          ///< writers ever matched
  std::int32_t alive_writers = 0;           ///< matched writers currently alive (liveliness)
  std::uint64_t liveliness_lost_total = 0;  ///< times a writer was declared not alive
  std::uint64_t unmatched_total = 0;  ///< times a writer went away (left or its participant's lease expired)
};

/// @brief Counting DataWriterListener. Subclasses may override more callbacks.
class CountingWriterListener : public eprosima::fastdds::dds::DataWriterListener {
 public:
  [[nodiscard]] WriterEvents events() const;
  /// Waits until @p done(events()) holds or @p timeout passes; returns whether it holds.
  [[nodiscard]] bool wait_for(const std::function<bool(const WriterEvents&)>& done,
                              std::chrono::milliseconds timeout) const;

  void on_publication_matched(eprosima::fastdds::dds::DataWriter* writer,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& info) override;
  void on_offered_deadline_missed(eprosima::fastdds::dds::DataWriter* writer,
                                  const eprosima::fastdds::dds::OfferedDeadlineMissedStatus& status) override;
  void on_offered_incompatible_qos(
      eprosima::fastdds::dds::DataWriter* writer,
      const eprosima::fastdds::dds::OfferedIncompatibleQosStatus& status) override;
  void on_liveliness_lost(eprosima::fastdds::dds::DataWriter* writer,
                          const eprosima::fastdds::dds::LivelinessLostStatus& status) override;

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  WriterEvents events_;
};

/// @brief Counting DataReaderListener. Subclasses override on_data_available, and on_events_changed to hear
/// of every counted status change.
class CountingReaderListener : public eprosima::fastdds::dds::DataReaderListener {
 public:
  [[nodiscard]] ReaderEvents events() const;
  /// Waits until @p done(events()) holds or @p timeout passes; returns whether it holds.
  [[nodiscard]] bool wait_for(const std::function<bool(const ReaderEvents&)>& done,
                              std::chrono::milliseconds timeout) const;

  void on_subscription_matched(eprosima::fastdds::dds::DataReader* reader,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& info) override;
  void on_requested_deadline_missed(
      eprosima::fastdds::dds::DataReader* reader,
      const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& status) override;
  void on_requested_incompatible_qos(
      eprosima::fastdds::dds::DataReader* reader,
      const eprosima::fastdds::dds::RequestedIncompatibleQosStatus& status) override;
  void on_sample_lost(eprosima::fastdds::dds::DataReader* reader,
                      const eprosima::fastdds::dds::SampleLostStatus& status) override;
  void on_sample_rejected(eprosima::fastdds::dds::DataReader* reader,
                          const eprosima::fastdds::dds::SampleRejectedStatus& status) override;
  void on_liveliness_changed(eprosima::fastdds::dds::DataReader* reader,
                             const eprosima::fastdds::dds::LivelinessChangedStatus& status) override;

 protected:
  /// Called (on the DDS thread, no lock held) after any counter here changed.
  virtual void on_events_changed() {}

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  ReaderEvents events_;
};

}  // namespace speleo::qos
