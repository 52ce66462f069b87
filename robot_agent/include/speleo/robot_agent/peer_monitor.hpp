#pragma once
/// @file peer_monitor.hpp
/// @brief Which peers are alive, and which of them missed their odometry deadline, told apart per peer.
///
/// Owns the robot's readers on speleo/odometry and speleo/robot_status. Every sample names its robot, so
/// the monitor learns which DDS writer (and which odometry instance) belongs to which peer, and turns the
/// reader events that Fast DDS reports per writer or per instance into per-peer state:
/// - *lost*: no odometry from the peer for the liveliness lease (2 s, speleo_qos.xml) without its writer
///   leaving: the process died or its host fell silent (kill -9, crash, cut link). A watchdog thread
///   checks every 50 ms. Fast DDS 2.9 does not time AUTOMATIC-liveliness writers on the reader side (its
///   subscriber LivelinessManager is built with manage_automatic = false: such a writer lives as long as
///   its participant's lease, 3 s here, and then goes away as if unmatched), so the monitor applies the
///   2 s lease to the peer's 10 Hz odometry itself; a DDS liveliness loss is honoured too;
/// - *left*: the writer was unmatched (deleted on a clean exit) while still alive;
/// - alive again after a loss, when its liveliness returns.
/// Odometry deadline misses (on_requested_deadline_missed, per instance) are counted for the peer while it
/// is alive; those Fast DDS keeps reporting for an instance whose writer is gone are counted apart
/// (`deadline_misses_after_gone`), so that a peer that finished and left is not reported as stalled.

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>

#include "speleo/idl/speleo.h"
#include "speleo/qos/event_counters.hpp"
#include "speleo/qos/participant.hpp"

namespace speleo::robot_agent {

/// @brief One peer as the monitor sees it (a snapshot).
struct PeerLiveness {
  bool seen = false;   ///< an odometry or status sample arrived from it
  bool alive = false;  ///< its odometry writer is matched and its liveliness holds
  bool lost = false;   ///< last went away by liveliness expiry (not a clean exit)
  bool left = false;   ///< last went away by a clean unmatch
  std::uint64_t times_lost = 0;
  std::uint64_t odometry_received = 0;
  std::uint64_t deadline_misses = 0;             ///< odometry deadlines missed while it was alive
  std::uint64_t deadline_misses_after_gone = 0;  ///< reported by DDS after it was lost or had left
  std::int64_t lost_at_unix_ms = 0;              ///< when the last loss was noticed here (system clock)
};

/// What changed for a peer (passed to the change callback).
enum class PeerChange { kAlive, kLost, kLeft };
[[nodiscard]] const char* to_string(PeerChange change);

/// @brief The readers and their per-peer accounting. Callbacks run on DDS threads.
class PeerMonitor {
 public:
  using StatusHandler = std::function<void(const speleo::RobotStatus&)>;
  using ChangeHandler = std::function<void(std::uint32_t peer, PeerChange change)>;

  /// @p own_id: this robot (its own samples are ignored); @p peer_ids: the mission's other robots (others
  /// are tracked too, as unknown robots).
  /// @throws std::runtime_error when an entity cannot be created.
  PeerMonitor(qos::Participant& participant, std::uint32_t own_id, const std::vector<std::uint32_t>& peer_ids,
              StatusHandler on_status, ChangeHandler on_change);
  ~PeerMonitor();
  PeerMonitor(const PeerMonitor&) = delete;
  PeerMonitor& operator=(const PeerMonitor&) = delete;

  [[nodiscard]] std::map<std::uint32_t, PeerLiveness> peers() const;
  [[nodiscard]] PeerLiveness peer(std::uint32_t id) const;
  /// Losses noticed so far (a peer lost twice counts twice).
  [[nodiscard]] std::uint64_t peers_lost() const;
  /// Odometry deadlines missed by peers while alive (the honest count), and everything DDS reported.
  [[nodiscard]] std::uint64_t deadline_misses() const;
  [[nodiscard]] qos::ReaderEvents odometry_events() const { return odometry_listener_.events(); }
  [[nodiscard]] std::uint64_t odometry_received() const;

 private:
  using Handle = std::array<std::uint8_t, 16>;

  class OdometryListener : public qos::CountingReaderListener {
   public:
    explicit OdometryListener(PeerMonitor& owner) : owner_(owner) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override;
    void on_requested_deadline_missed(
        eprosima::fastdds::dds::DataReader* reader,
        const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& status) override;
    void on_liveliness_changed(eprosima::fastdds::dds::DataReader* reader,
                               const eprosima::fastdds::dds::LivelinessChangedStatus& status) override;
    void on_subscription_matched(eprosima::fastdds::dds::DataReader* reader,
                                 const eprosima::fastdds::dds::SubscriptionMatchedStatus& info) override;

   private:
    PeerMonitor& owner_;
  };

  class StatusListener : public qos::CountingReaderListener {
   public:
    explicit StatusListener(PeerMonitor& owner) : owner_(owner) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override;

   private:
    PeerMonitor& owner_;
  };

  void change(std::uint32_t id, PeerChange what);
  void watchdog();
  /// Marks @p p lost (under mutex_); true when it was alive.
  bool mark_lost(PeerLiveness& p);

  std::uint32_t own_id_;
  qos::Participant& participant_;
  StatusHandler on_status_;
  ChangeHandler on_change_;
  mutable std::mutex mutex_;
  std::map<std::uint32_t, PeerLiveness> peers_;
  std::map<Handle, std::uint32_t> writer_robot_;    ///< odometry writer -> robot id
  std::map<Handle, std::uint32_t> instance_robot_;  ///< odometry instance (key) -> robot id
  std::uint64_t peers_lost_ = 0;
  std::map<std::uint32_t, std::chrono::steady_clock::time_point> last_odometry_;
  std::chrono::milliseconds lease_{2000};
  bool stopping_ = false;
  std::condition_variable stop_cv_;
  std::thread watchdog_;
  OdometryListener odometry_listener_{*this};  // listeners before the entities: they must outlive them
  StatusListener status_listener_{*this};
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  eprosima::fastdds::dds::DataReader* odometry_reader_ = nullptr;
  eprosima::fastdds::dds::DataReader* status_reader_ = nullptr;
};

}  // namespace speleo::robot_agent
