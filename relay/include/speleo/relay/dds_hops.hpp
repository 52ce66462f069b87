#pragma once
/// @file dds_hops.hpp
/// @brief The relay's DDS side: the mission clock, Packet <-> speleo::RelayPacket / speleo::MapProduct, and
/// one hop's writer/reader pair. Each hop's writer lives on its own participant whose flow controller is set
/// to the hop's rate times the time scale (times a headroom, so DDS's own RTPS framing and late controller
/// wake-ups never make the transport slower than the modelled link, which paces the writes); writer and
/// reader carry a DEADLINE period of dds_deadline_s mission seconds, and the listeners count its misses.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "speleo/idl/speleo.h"
#include "speleo/qos/event_counters.hpp"
#include "speleo/qos/participant.hpp"
#include "speleo/relay/packet.hpp"

namespace speleo::relay {

/// @brief Mission seconds from the system clock: (now - epoch) * scale.
struct MissionClock {
  std::uint64_t epoch_ns = 0;
  double scale = 1.0;
  [[nodiscard]] double now_s() const;
  /// The system-clock time of mission second @p s.
  [[nodiscard]] std::chrono::system_clock::time_point wall(double s) const;
};

/// The hop topic's name: "speleo/relay_hop/<name>".
[[nodiscard]] std::string relay_hop_topic(const std::string& hop_name);

[[nodiscard]] speleo::RelayPacket to_message(const Packet& p, std::uint32_t hop, const MissionClock& clock,
                                             double start_s, double finish_s);
[[nodiscard]] Packet from_message(const speleo::RelayPacket& m);

/// @brief A MapProduct sample as a Packet offered at @p offered_s, or why it is refused (chunk index out of
/// range, payload empty or larger than total_bytes, unknown data class). deadline_ns = 0: the class default;
/// otherwise the deadline is deadline_ns - stamp_ns mission seconds after the offer.
struct ProductResult {
  std::optional<Packet> packet;
  std::string error;
};
[[nodiscard]] ProductResult from_product(const speleo::MapProduct& m, double offered_s,
                                         const RelayConfig& config);
[[nodiscard]] speleo::MapProduct to_product(const Packet& p, std::uint64_t stamp_ns);

/// @brief One hop's DDS link: the writer (own participant + flow controller) and, when @p with_reader, the
/// reader (on @p reader_participant). Throws when an entity is refused.
class HopLink {
 public:
  using Receive = std::function<void(const speleo::RelayPacket&)>;
  HopLink(const HopConfig& hop, const RelayConfig& config, const qos::ParticipantOptions& base);
  ~HopLink();
  HopLink(const HopLink&) = delete;
  HopLink& operator=(const HopLink&) = delete;

  [[nodiscard]] bool write(const speleo::RelayPacket& m);
  [[nodiscard]] qos::WriterEvents writer_events() const;
  [[nodiscard]] double flow_bytes_per_second() const { return flow_bytes_per_s_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double flow_bytes_per_s_ = 0.0;
};

/// @brief A reader of one hop's topic on @p participant; @p on_packet runs on a DDS thread.
class HopReader {
 public:
  HopReader(qos::Participant& participant, const HopConfig& hop, const RelayConfig& config,
            HopLink::Receive on_packet);
  ~HopReader();
  HopReader(const HopReader&) = delete;
  HopReader& operator=(const HopReader&) = delete;
  [[nodiscard]] qos::ReaderEvents events() const;
  /// Waits up to @p timeout for a matched writer.
  [[nodiscard]] bool wait_matched(std::chrono::milliseconds timeout) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Flow-controller headroom over the hop rate. The model paces the writes (a packet is written when its
/// modelled transmission starts), so the controller only has to keep up; 1.10 did not on a loaded 2-core
/// machine (its thread misses periods, whose budget is lost: the goodput test measured 71 % of the hop's
/// capacity at Earth at load 20), so it gets twice the rate.
inline constexpr double kFlowHeadroom = 2.0;

}  // namespace speleo::relay
