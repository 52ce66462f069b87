#pragma once
/// @file keyframe_publisher.hpp
/// @brief Publishes one robot's keyframes on speleo/keyframes (reliable, transient-local, keep-all).

#include <atomic>
#include <chrono>
#include <cstdint>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>

#include "speleo/idl/keyframe_message.hpp"
#include "speleo/qos/event_counters.hpp"
#include "speleo/qos/participant.hpp"

namespace speleo::robot_agent {

struct KeyframePublisherOptions {
  std::uint32_t robot_id = 0;
  idl::KeyframeEncoding encoding;
  /// Publish through the participant's link-budget flow controller (asynchronously). Requires the
  /// participant's options to carry a link budget.
  bool use_link_budget = false;
};

/// @brief Counters of a publisher (a snapshot).
struct KeyframePublisherStats {
  std::uint64_t keyframes_published = 0;
  std::uint64_t bytes_published = 0;  ///< serialized payload bytes (CDR, with encapsulation) handed to DDS
  std::uint64_t write_failures = 0;   ///< write() calls that returned an error (history full, ...)
  qos::WriterEvents events;
};

/// @brief Owns a Publisher and a DataWriter on the keyframe topic of @p participant, built in that order;
/// throws if any is refused; deletes them in its destructor. Must be destroyed before the participant.
/// publish() is meant for one thread; stats() may be called from any.
class KeyframePublisher {
 public:
  /// @throws std::runtime_error when an entity cannot be created, std::invalid_argument on bad options.
  KeyframePublisher(qos::Participant& participant, const KeyframePublisherOptions& options);
  ~KeyframePublisher();
  KeyframePublisher(const KeyframePublisher&) = delete;
  KeyframePublisher& operator=(const KeyframePublisher&) = delete;

  /// @brief Converts @p kf (next sequence number, stamped now) and writes it. Returns false (and counts a
  /// failure) when DDS refuses the write; the sequence number is consumed either way, so receivers see
  /// the gap. @throws std::invalid_argument when @p kf cannot be converted.
  [[nodiscard]] bool publish(const gmm::KeyframeGmm& kf);
  /// @brief Writes a prepared message as is (robot id and sequence number are the caller's).
  [[nodiscard]] bool publish_message(const speleo::Keyframe& msg);

  /// The sequence number publish() will use next.
  [[nodiscard]] std::uint64_t next_sequence_number() const { return next_sequence_; }
  [[nodiscard]] KeyframePublisherStats stats() const;
  [[nodiscard]] const qos::CountingWriterListener& listener() const { return listener_; }

  /// Waits until at least @p readers readers are matched. Returns whether they are.
  [[nodiscard]] bool wait_for_readers(int readers, std::chrono::milliseconds timeout) const;
  /// Waits until every matched reader acknowledged every keyframe written. Returns whether they did.
  [[nodiscard]] bool wait_for_acknowledgments(std::chrono::milliseconds timeout) const;

 private:
  qos::Participant& participant_;
  KeyframePublisherOptions options_;
  qos::CountingWriterListener listener_;  // declared before the entities: it must outlive the writer
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  // Atomic so stats() may be read from another thread than the one publishing.
  std::atomic<std::uint64_t> next_sequence_{0};
  std::atomic<std::uint64_t> published_{0};
  std::atomic<std::uint64_t> bytes_{0};
  std::atomic<std::uint64_t> failures_{0};
};

}  // namespace speleo::robot_agent
