#pragma once
/// @file relay_chain.hpp
/// @brief The relay's one scheduler: a chain of store-and-forward hops driven by events in mission time.
///
/// Both clocks run this class. The discrete-event runner feeds it offers and calls advance_to() on the
/// next event; the real-time runner calls advance_to() with the wall clock times the time scale, sends each
/// packet on DDS when its transmission starts (send hook) and schedules the arrival at the next hop when
/// the DDS sample comes in (external transport). With the internal transport, arrivals follow from the
/// model alone (finish + one-way delay).
///
/// Per hop, a packet is dispatched only while the link is up and the hop idle, most urgent first
/// (priority, then earliest deadline); one that could not make its deadline even alone on the rest of the
/// chain is dropped (a deadline miss, reason deadline_unreachable); a product delivered after its deadline
/// is a deadline miss too (late). Every byte offered is, at any time, delivered, queued at a hop (waiting
/// or being transmitted), in transit between hops, or dropped with a reason.

#include <array>
#include <cstdint>
#include <functional>
#include <queue>
#include <random>
#include <string>
#include <vector>

#include "speleo/relay/hop_queue.hpp"
#include "speleo/relay/link_timeline.hpp"
#include "speleo/relay/packet.hpp"

namespace speleo::relay {

/// @brief Cumulative counters of one hop (payload bytes unless named wire).
struct HopStats {
  std::uint64_t offered_bytes = 0;
  std::uint64_t delivered_bytes = 0;       ///< transmission to the next hop complete
  std::uint64_t wire_bytes = 0;            ///< framing and retransmissions included, counted at dispatch
  std::uint64_t delivered_wire_bytes = 0;  ///< wire bytes of the transmissions complete (delivered_bytes')
  std::array<std::uint64_t, kDropReasonCount> dropped_bytes{};
  std::uint64_t queued_bytes = 0;      ///< waiting or being transmitted now
  std::uint64_t in_transit_bytes = 0;  ///< sent, not yet at the next hop (propagation, DDS)
  std::uint64_t deadline_misses = 0;   ///< packets dropped as unreachable here, or (last hop) late
  std::uint64_t packets_offered = 0, packets_delivered = 0, packets_dropped = 0;
  double busy_capacity_bytes = 0.0;  ///< wire capacity while the hop had something to send
  [[nodiscard]] std::uint64_t dropped_total() const {
    std::uint64_t s = 0;
    for (auto b : dropped_bytes) s += b;
    return s;
  }
};

/// @brief One CSV row: increments over (t_s - period, t_s], queue at t_s.
struct HopSample {
  double t_s = 0.0;
  std::uint64_t queue_bytes = 0, offered_bytes = 0, delivered_bytes = 0;
  double capacity_bytes = 0.0;
  std::uint64_t dropped_bytes = 0, deadline_misses = 0;
  std::uint64_t delivered_wire_bytes = 0;  ///< delivered_bytes with framing and retransmissions
};

/// @brief A packet that reached Earth (internal transport) or one the relay dropped.
struct PacketEvent {
  std::uint64_t uid = 0, product_id = 0;
  std::uint32_t chunk_index = 0, hop = 0;
  DataClass data_class = DataClass::kKeyframe;
  std::uint64_t bytes = 0;
  double t_s = 0.0;
  bool late = false;                            ///< deliveries: after the deadline
  DropReason reason = DropReason::kSuperseded;  ///< drops
};

class RelayChain {
 public:
  using SendHook = std::function<void(std::size_t hop, const Packet&, double start_s, double finish_s)>;
  using DeliverHook = std::function<void(const Packet&, double t_s)>;
  using LogHook = std::function<void(const std::string&)>;

  /// @param internal_transport arrivals follow from the model (discrete-event mode) rather than from
  /// schedule_arrival() calls (real-time mode).
  /// @throws std::invalid_argument when @p config is invalid.
  RelayChain(RelayConfig config, bool internal_transport);
  RelayChain(const RelayChain&) = delete;  // the queues refer to config_
  RelayChain& operator=(const RelayChain&) = delete;

  void set_send_hook(SendHook h) { send_ = std::move(h); }
  void set_deliver_hook(DeliverHook h) { deliver_ = std::move(h); }
  void set_log_hook(LogHook h) { log_ = std::move(h); }

  /// Hands @p p to the first hop at @p t_s (clamped to now()).
  void offer(Packet p, double t_s);
  /// Counts @p p, offered at @p t_s, as dropped before any hop (malformed input).
  void reject(const Packet& p, double t_s, DropReason reason);
  /// External transport: @p p reaches hop @p hop (hops().size() = Earth) at @p t_s (clamped to now()).
  void schedule_arrival(std::size_t hop, Packet p, double t_s);
  /// Runs every event at or before @p t_s; now() becomes @p t_s.
  void advance_to(double t_s);
  /// Time of the next event (+inf when none).
  [[nodiscard]] double next_event_time() const;
  [[nodiscard]] double now() const { return now_; }
  /// Closes the CSV series and busy intervals at @p t_s (after advance_to(t_s)).
  void finish(double t_s);

  [[nodiscard]] const RelayConfig& config() const { return config_; }
  [[nodiscard]] const std::vector<HopStats>& stats() const { return stats_; }
  [[nodiscard]] const std::vector<std::vector<HopSample>>& series() const { return series_; }
  [[nodiscard]] const std::vector<PacketEvent>& deliveries() const { return deliveries_; }
  [[nodiscard]] const std::vector<PacketEvent>& drops() const { return drops_; }
  [[nodiscard]] const LinkTimeline& timeline(std::size_t hop) const { return timelines_[hop]; }
  [[nodiscard]] std::uint64_t bytes_offered() const { return offered_; }
  [[nodiscard]] std::uint64_t bytes_rejected() const { return rejected_; }
  /// Earth arrivals (internal transport); with the external one, what the last hop finished sending.
  [[nodiscard]] std::uint64_t bytes_delivered() const;
  [[nodiscard]] std::uint64_t late_deliveries() const { return late_; }

  /// Earliest time @p p could reach Earth from hop @p hop at @p t_s, alone on the chain.
  [[nodiscard]] double earliest_delivery(std::size_t hop, const Packet& p, double t_s) const;

 private:
  enum class Kind : std::uint8_t { kTxDone, kArrive, kWake };
  struct Event {
    double t;
    std::uint64_t seq;
    Kind kind;
    std::size_t hop;
    std::size_t slot;  // kArrive: index into parked_
    bool operator>(const Event& o) const { return t != o.t ? t > o.t : seq > o.seq; }
  };
  struct HopState {
    bool busy = false;
    bool wake_pending = false;
    Packet sending;
    std::uint64_t sending_wire = 0;
    double busy_since = -1.0;  // < 0: idle and empty
    std::mt19937_64 rng;
    std::uniform_real_distribution<double> uniform{0.0, 1.0};
  };

  void push_event(double t, Kind kind, std::size_t hop, std::size_t slot = 0);
  void handle(const Event& e);
  void arrive(std::size_t hop, Packet p, double t);
  void request_dispatch(std::size_t hop, double t);
  void try_dispatch(std::size_t hop, double t);
  void drop(std::size_t hop, Packet p, double t, DropReason reason);
  void mark_busy(std::size_t hop, double t);
  void sample_until(double t);
  [[nodiscard]] std::uint64_t draw_wire_bytes(std::size_t hop, std::uint64_t payload);
  void log(const std::string& line) const {
    if (log_) log_(line);
  }

  RelayConfig config_;
  bool internal_;
  std::vector<LinkTimeline> timelines_;
  std::vector<HopQueue> queues_;
  std::vector<HopState> state_;
  std::vector<HopStats> stats_;
  std::vector<HopStats> at_last_sample_;
  std::vector<std::vector<HopSample>> series_;
  std::vector<PacketEvent> deliveries_, drops_;
  std::priority_queue<Event, std::vector<Event>, std::greater<>> events_;
  std::vector<Packet> parked_;  // packets travelling to a kArrive event
  std::vector<std::size_t> free_slots_;
  std::uint64_t seq_ = 0;
  double now_ = 0.0;
  double next_sample_ = 0.0;
  double last_sample_ = 0.0;
  std::uint64_t offered_ = 0, rejected_ = 0, earth_bytes_ = 0, late_ = 0;
  SendHook send_;
  DeliverHook deliver_;
  LogHook log_;
};

}  // namespace speleo::relay
