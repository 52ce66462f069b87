#pragma once
/// @file keyframe_subscriber.hpp
/// @brief Receives peers' keyframes on speleo/keyframes, validates them, counts rejections and sequence gaps
/// per robot, drops duplicates, and hands accepted keyframes to a callback.
///
/// Duplicates: a keyframe is identified by (robot_id, sequence_number). A sample whose pair was already
/// accepted is dropped and counted (stats().duplicates, per peer too) — the same keyframe comes again when
/// the reader is recreated (every writer serves its whole transient-local history to a new reader) or when
/// a peer restarts and republishes its outbox. Each keyframe reaches the handler once in this object's life.

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include "speleo/idl/keyframe_message.hpp"
#include "speleo/qos/event_counters.hpp"
#include "speleo/qos/participant.hpp"

namespace speleo::robot_agent {

struct KeyframeSubscriberOptions {
  idl::KeyframeLimits limits;
  /// Samples from this robot (normally the receiver's own id) are ignored.
  std::optional<std::uint32_t> ignore_robot_id;
  /// When set, called on the DDS thread after every peer sample taken (duplicates and rejected ones too)
  /// with the robot's id and the distinct keyframes accepted from it (a stall watch's samples).
  std::function<void(std::uint32_t robot_id, std::uint64_t distinct)> on_sample;
};

/// @brief Per-robot sequence accounting.
struct PeerSequence {
  std::uint64_t received = 0;       ///< samples from this robot (accepted, rejected or duplicate)
  std::uint64_t distinct = 0;       ///< keyframes accepted (each (robot_id, sequence_number) once)
  std::uint64_t duplicates = 0;     ///< samples dropped: their sequence number was already accepted
  std::uint64_t last_sequence = 0;  ///< highest sequence number seen
  std::uint64_t gaps = 0;           ///< sequence numbers skipped (counting from 0)
  std::uint64_t out_of_order = 0;   ///< new samples below the highest seen (duplicates not counted)
};

/// @brief Counters of a subscriber (a snapshot).
struct KeyframeSubscriberStats {
  std::uint64_t received = 0;  ///< valid samples taken from DDS (own robot excluded)
  std::uint64_t accepted = 0;
  std::uint64_t rejected = 0;
  std::uint64_t duplicates = 0;     ///< received = accepted + rejected + duplicates
  std::uint64_t sequence_gaps = 0;  ///< sum over robots
  std::uint64_t ignored_own = 0;
  /// With bound partitions: samples whose writer does not speak for their robot_id (robot_partitions.hpp),
  /// not counted in received.
  std::uint64_t refused_unbound = 0;
  std::uint64_t reader_recreations = 0;  ///< recreate_reader() calls
  std::array<std::uint64_t, idl::kKeyframeRejectionCount> rejected_by_reason{};
  std::map<std::uint32_t, PeerSequence> peers;
  qos::ReaderEvents events;
};

/// @brief Owns a Subscriber and a listener-driven DataReader on the keyframe topic of @p participant.
/// The callback runs on a DDS thread, once per accepted keyframe, with the raw message too.
class KeyframeSubscriber {
 public:
  using Handler = std::function<void(const idl::ReceivedKeyframe&, const speleo::Keyframe& raw)>;

  /// @throws std::runtime_error when an entity cannot be created.
  KeyframeSubscriber(qos::Participant& participant, const KeyframeSubscriberOptions& options,
                     Handler handler);
  ~KeyframeSubscriber();
  KeyframeSubscriber(const KeyframeSubscriber&) = delete;
  KeyframeSubscriber& operator=(const KeyframeSubscriber&) = delete;

  /// Deletes the DataReader and creates a new one (a new GUID) on the same subscriber and listener: every
  /// matched writer serves it its whole transient-local history again, and the duplicates are dropped
  /// (qos/stall_detector.hpp says when this is needed). Call it from one thread, never together with the
  /// destructor; the listener's callbacks on the old reader end before it is deleted (Fast DDS holds the
  /// reader's lock for them). @throws std::runtime_error when the new reader cannot be created.
  void recreate_reader();

  [[nodiscard]] KeyframeSubscriberStats stats() const;
  /// Waits until @p done(stats()) holds or @p timeout passes; returns whether it holds.
  [[nodiscard]] bool wait_for(const std::function<bool(const KeyframeSubscriberStats&)>& done,
                              std::chrono::milliseconds timeout) const;

 private:
  class Listener : public qos::CountingReaderListener {
   public:
    explicit Listener(KeyframeSubscriber& owner) : owner_(owner) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override;

   protected:
    void on_events_changed() override { owner_.wake_waiters(); }

   private:
    KeyframeSubscriber& owner_;
  };

  void create_reader();  ///< reader_ on subscriber_, topic_, listener_; throws when refused
  void take_all(eprosima::fastdds::dds::DataReader& reader);
  [[nodiscard]] std::uint64_t distinct(std::uint32_t robot_id) const;
  /// Distinct sequence numbers of @p robot_id accepted or refused (what the stall watch compares with the
  /// peer's own count: a peer that once sent a bad keyframe must not look forever behind).
  [[nodiscard]] std::uint64_t accounted(std::uint32_t robot_id) const;
  /// Counts one peer sample (validated as @p valid); returns whether it is new and valid (to be handed on).
  [[nodiscard]] bool account(const speleo::Keyframe& msg, const idl::KeyframeCheck& check);
  void wake_waiters();

  qos::Participant& participant_;
  KeyframeSubscriberOptions options_;
  Handler handler_;
  mutable std::mutex mutex_;
  KeyframeSubscriberStats stats_;
  std::map<std::uint32_t, std::set<std::uint64_t>> accepted_;  ///< per robot: sequence numbers accepted
  std::map<std::uint32_t, std::set<std::uint64_t>> refused_;   ///< per robot: refused by validation
  mutable std::mutex wait_mutex_;
  mutable std::condition_variable changed_;
  Listener listener_{*this};  // declared before the entities: it must outlive the reader
  eprosima::fastdds::dds::Topic* topic_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace speleo::robot_agent
