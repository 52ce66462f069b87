#pragma once
/// @file keyframe_publisher.hpp
/// @brief Publishes one robot's keyframes on speleo/keyframes (reliable, transient-local, keep-all).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>

#include "speleo/idl/keyframe_message.hpp"
#include "speleo/qos/event_counters.hpp"
#include "speleo/qos/link_pacer.hpp"
#include "speleo/qos/participant.hpp"
#include "speleo/robot_agent/keyframe_outbox.hpp"

namespace speleo::robot_agent {

struct KeyframePublisherOptions {
  std::uint32_t robot_id = 0;
  idl::KeyframeEncoding encoding;
  /// Publish through the participant's link-budget flow controller (asynchronously). Requires the
  /// participant's options to carry a link budget.
  bool use_link_budget = false;
  /// When set, samples are paced in front of the writer (qos::LinkPacer, issue 4): publish_message() queues
  /// the sample and a sender thread writes it once a reader is matched and its wire cost (wire_cost) fits
  /// the budget (a restart's replay and a renewal's history go the same way, in order). The Fast DDS
  /// flow controller, if used, is then only a hard bound above the pacer. When the participant has a link
  /// shaper (qos::Participant::shaper(), pacing.shape_datagrams), the writer's datagrams are shaped instead
  /// and the sender thread only writes the next sample once the shaper's backlog is down to a few datagrams.
  std::optional<qos::LinkPacerOptions> pacing;
  qos::WireCost wire_cost;
  /// When set, the durable outbox file (keyframe_outbox.hpp): every message is appended there before it is
  /// written to DDS; at construction the records already in it are written again (a restart) and the
  /// sequence numbers continue after the highest record or claim. A message whose append fails goes out
  /// once its number is claimed in the outbox; one whose number cannot be made durable either is held back
  /// (in order, with those after it) and retried at the next publish, so no number is ever used twice.
  /// Empty: no outbox.
  std::filesystem::path outbox;
};

/// @brief Counters of a publisher (a snapshot).
struct KeyframePublisherStats {
  std::uint64_t keyframes_published = 0;
  std::uint64_t bytes_published = 0;   ///< serialized payload bytes (CDR, with encapsulation) handed to DDS
  std::uint64_t write_failures = 0;    ///< write() calls that returned an error (history full, ...)
  std::uint64_t queued = 0;            ///< paced: samples waiting for their slot
  std::uint64_t paced_wire_bytes = 0;  ///< paced: wire cost (WireCost) of the samples released; shaped: the
                                       ///< IP bytes the shaper sent (data, repairs, heartbeats)
  bool shaped = false;                 ///< the writer's datagrams go through the participant's shaper
  std::uint64_t replayed = 0;          ///< outbox records written again at start (counted in published too)
  std::uint64_t outbox_records = 0;    ///< records in the outbox now
  std::uint64_t outbox_failures = 0;   ///< appends that failed, the number claimed instead (sample written)
  std::uint64_t outbox_holds = 0;      ///< times a sample was held back: neither appended nor claimed
  std::uint64_t held = 0;              ///< samples held back now (not yet handed to DDS)
  std::uint64_t writer_renewals = 0;   ///< renew_writer() calls that made a new writer
  std::uint64_t rewritten = 0;         ///< samples written again by those renewals (not in published)
  qos::WriterEvents events;
};

/// @brief Owns a Publisher and a DataWriter on the keyframe topic of @p participant, built in that order;
/// throws if any is refused; deletes them in its destructor. Must be destroyed before the participant.
/// publish() is meant for one thread; stats() may be called from any.
class KeyframePublisher {
 public:
  /// @throws std::runtime_error when an entity cannot be created or the outbox cannot be opened,
  /// std::invalid_argument on bad options.
  KeyframePublisher(qos::Participant& participant, const KeyframePublisherOptions& options);
  ~KeyframePublisher();
  KeyframePublisher(const KeyframePublisher&) = delete;
  KeyframePublisher& operator=(const KeyframePublisher&) = delete;

  /// @brief Converts @p kf (next sequence number, stamped now) and writes it. Returns false (and counts a
  /// failure) when DDS refuses the write; the sequence number is consumed either way, so receivers see
  /// the gap. @throws std::invalid_argument when @p kf cannot be converted.
  [[nodiscard]] bool publish(const gmm::KeyframeGmm& kf);
  /// @brief Writes a prepared message as is (robot id and sequence number are the caller's), appended to the
  /// outbox first when there is one. Paced: queues it and returns true; a failed write is then counted in
  /// stats().write_failures. false too when the outbox could make neither its record nor its number
  /// durable: it is held back (stats().held), and goes out first at a later call that can.
  [[nodiscard]] bool publish_message(const speleo::Keyframe& msg);

  /// The outbox records written again at construction, in order (empty without an outbox, or once
  /// release_replayed() was called): what a restarted robot had published before.
  [[nodiscard]] const std::vector<speleo::Keyframe>& replayed() const;
  void release_replayed();

  /// @brief Replaces the DataWriter by a new one (a new GUID: every reader matches it from scratch, neither
  /// side keeps a proxy of the old one) and writes the whole history again through it, in order (receivers
  /// drop what they hold by robot id and sequence number). For the return of a discovery server after an
  /// outage longer than the leases (qos/server_watch.hpp). Call it from the publishing thread. Returns the
  /// number of samples written again (0 when no new writer could be made: the old one is kept).
  std::size_t renew_writer();

  /// The sequence number publish() will use next.
  [[nodiscard]] std::uint64_t next_sequence_number() const { return next_sequence_; }
  [[nodiscard]] KeyframePublisherStats stats() const;
  [[nodiscard]] const qos::CountingWriterListener& listener() const { return listener_; }

  /// Waits until at least @p readers readers are matched. Returns whether they are.
  [[nodiscard]] bool wait_for_readers(int readers, std::chrono::milliseconds timeout) const;
  /// Waits until every queued keyframe is written (paced) and every matched reader acknowledged every
  /// keyframe written. Returns whether they did.
  [[nodiscard]] bool wait_for_acknowledgments(std::chrono::milliseconds timeout) const;

 private:
  qos::Participant& participant_;
  KeyframePublisherOptions options_;
  qos::CountingWriterListener listener_;  // declared before the entities: it must outlive the writer
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Topic* topic_ = nullptr;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;  // replaced by renew_writer() under writer_mutex_
  std::mutex writer_mutex_;
  bool written_any_ = false;        // under writer_mutex_: a sample was written,
  std::uint64_t last_written_ = 0;  // and the highest sequence number written (rewrites are not published)
  std::vector<speleo::Keyframe> history_;  // every message written, in order (the publishing thread's)
  // Under writer_mutex_, for wait_for_matched_reader(): the writer whose first match has settled, and when
  // the current writer was first seen matched.
  const eprosima::fastdds::dds::DataWriter* settled_writer_ = nullptr;
  std::optional<std::chrono::steady_clock::time_point> first_match_;
  std::atomic<std::uint64_t> renewals_{0};
  std::atomic<std::uint64_t> rewritten_{0};
  // Atomic so stats() may be read from another thread than the one publishing.
  std::atomic<std::uint64_t> next_sequence_{0};
  std::atomic<std::uint64_t> published_{0};
  std::atomic<std::uint64_t> bytes_{0};
  std::atomic<std::uint64_t> failures_{0};

  std::unique_ptr<KeyframeOutbox> outbox_;  // touched only by the publishing thread (and the constructor)
  std::atomic<std::uint64_t> replayed_{0};
  std::atomic<std::uint64_t> outbox_records_{0};
  std::atomic<std::uint64_t> outbox_failures_{0};
  std::atomic<std::uint64_t> outbox_holds_{0};
  std::atomic<std::uint64_t> held_now_{0};
  std::deque<speleo::Keyframe> held_;  // numbered, not yet durable, so not handed out (publishing thread's)

  void open_outbox();  ///< opens options_.outbox and writes its records again
  /// Hands held_ to DDS in order while each one's number can be made durable; whether all went and were
  /// written.
  [[nodiscard]] bool release_held();
  [[nodiscard]] eprosima::fastdds::dds::DataWriter* create_writer();  ///< on topic_, with listener_
  void shape(const eprosima::fastdds::dds::DataWriter* writer);       ///< registers it with shaper_
  [[nodiscard]] bool enqueue_or_write(const speleo::Keyframe& msg);
  [[nodiscard]] bool write_now(const speleo::Keyframe& msg);
  void send_loop();
  /// Paced, whole samples: waits until the current writer has a matched reader, and 250 ms more after its
  /// first match (false: stopping). A sample written while none is would be sent later with every other
  /// such sample in one burst at the flow controller's rate (the transient-local history a reader gets when
  /// it matches): a restart's replay, a renewed writer's history. One written in the first milliseconds of
  /// a match may reach a reader that has not matched the writer yet, and go twice (dropped and repaired).
  [[nodiscard]] bool wait_for_matched_reader();
  /// Shaped: waits until the shaper holds at most a few datagrams, writes @p msg, and waits until its
  /// datagrams reached the shaper (at most 200 ms: none go out without a matched reader).
  void write_shaped(const speleo::Keyframe& msg);
  // Pacing (options_.pacing): FIFO of samples waiting for the pacer, drained by sender_.
  std::unique_ptr<qos::LinkPacer> pacer_;
  qos::LinkShaper* shaper_ = nullptr;  // the participant's, when it shapes
  mutable std::mutex queue_mutex_;
  mutable std::condition_variable queue_cv_;
  std::deque<speleo::Keyframe> queue_;
  bool sending_ = false;  // the sender holds a sample taken from queue_
  bool stop_ = false;
  std::thread sender_;  // last: started after everything it uses
};

}  // namespace speleo::robot_agent
