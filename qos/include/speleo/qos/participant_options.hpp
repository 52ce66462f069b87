#pragma once
/// @file participant_options.hpp
/// @brief Typed options for a Speleo DDS participant (transport, discovery, link budget) and the Fast DDS
/// QoS built from them in C++ (participants and flow controllers are not in the XML profiles: see
/// profiles/speleo_qos.xml for why).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/rtps/common/GuidPrefix_t.hpp>
#include <fastdds/rtps/flowcontrol/FlowControllerDescriptor.hpp>

#include "speleo/qos/link_pacer.hpp"
#include "speleo/qos/security_options.hpp"

namespace speleo::qos {

/// How DDS traffic leaves the process.
enum class TransportKind {
  kUdp,  ///< UDPv4 only, restricted to the whitelisted interfaces, discovery through the initial peers
  kShm,  ///< shared memory only (processes on one host); cleans its /dev/shm segments on exit
};

/// @brief "udp" / "shm". @throws std::invalid_argument naming the value otherwise.
[[nodiscard]] TransportKind parse_transport_kind(std::string_view text);
[[nodiscard]] std::string_view to_string(TransportKind kind);

/// @brief Transport settings. Defaults keep a test or one-machine mission on loopback: without a whitelist
/// and initial peers Fast DDS multicasts discovery out of every interface.
struct TransportOptions {
  TransportKind kind = TransportKind::kUdp;
  /// UDP: interfaces (IPv4 addresses) the participant may use. Empty = all interfaces.
  std::vector<std::string> interface_whitelist = {"127.0.0.1"};
  /// UDP: unicast addresses where peers' discovery is sought (ports follow from the domain id).
  std::vector<std::string> initial_peers = {"127.0.0.1"};
  /// UDP: how many participants per initial peer simple discovery announces itself to (Fast DDS's
  /// maxInitialPeersRange: the well-known ports of participant ids 0..N-1). Fast DDS's default of 4 is too
  /// few for one host running a mission: two robots, the mothership, the relay (one participant per hop and
  /// one more) and the Earth station are 8, and two participants whose ids are both 4 or more never met.
  /// At most 120 (the ports of a domain: 250 apart, 2 per participant).
  std::uint32_t max_initial_peers_range = 32;
  /// UDP: socket receive buffer. The default 212 KB overflowed on a first burst of keyframes (see
  /// PLATFORM.md); 4 MiB is this host's system maximum.
  std::uint32_t receive_buffer_bytes = 4u * 1024u * 1024u;
  std::uint32_t send_buffer_bytes = 1024u * 1024u;
  /// Shared memory: size of this participant's segment (must hold a burst of samples).
  std::uint32_t shm_segment_bytes = 8u * 1024u * 1024u;

  /// @throws std::invalid_argument naming the first field out of range.
  void validate() const;
};

/// @brief A robot's map-traffic budget: at most @p bytes_per_period bytes every @p period_ms milliseconds,
/// enforced by a Fast DDS flow controller (the budget counts RTPS/UDP/IP headers too).
struct LinkBudget {
  std::uint32_t bytes_per_period = 3125;  ///< 3125 B per 100 ms = 0.25 Mbit/s
  std::uint64_t period_ms = 100;
  /// The link's MTU (IP datagram size), or 0 for Fast DDS's defaults (64 KB datagrams, the controller set
  /// to bytes_per_period as is). When set, the budget holds on the link itself (IP + UDP + RTPS bytes):
  /// - UDP datagrams are capped at mtu_bytes - 28, so samples are fragmented into MTU-sized pieces that
  ///   pack a period (Fast DDS 2.9 fragments a sample to the controller's whole per-period budget
  ///   otherwise, and a period that ends a sample's short last fragment idles: a 4 KB keyframe under
  ///   3125 B / 100 ms took two periods, 65 % of the budget);
  /// - the controller gets bytes_per_period minus what it does not count (link_budget_reserve()).
  std::uint32_t mtu_bytes = 0;
  /// When set, map samples are paced in front of the writer (qos::LinkPacer, issue 4) at the budget, and
  /// the flow controller becomes only a hard bound above the pacer: controller_factor x the budget per
  /// pacing window (so it never cuts a sample into a 100 ms budget's fragments nor loses its period
  /// stretch: docs/benchmarks.md, "Keyframe throughput, paced in front of the writer").
  struct Pacing {
    std::uint64_t window_ms = 1000;       ///< LinkPacerOptions::window
    std::uint64_t jitter_margin_ms = 10;  ///< LinkPacerOptions::jitter_margin
    double controller_factor = 1.1;       ///< the flow controller's bound, in budgets
    /// Shape the map writer's datagrams below the writer instead of pacing whole samples in front of it
    /// (qos::LinkShaper): the participant's UDP datagrams are capped at datagram_mtu_bytes (IP bytes) so a
    /// keyframe leaves as pieces of a few percent of a window's budget, and each of the writer's datagrams
    /// (data, repairs, heartbeats) is sent when its real IP bytes fit the window.
    bool shape_datagrams = false;
    std::uint32_t datagram_mtu_bytes = 1200;  ///< 576..9000, with shape_datagrams
    /// The flow controller's bound in budgets: controller_factor, but at least 4 when shaping (the shaper is
    /// the bound then; a controller holding samples back would only let the publisher run ahead of it).
    [[nodiscard]] double bound_factor() const {
      return shape_datagrams && controller_factor < 4.0 ? 4.0 : controller_factor;
    }
  };
  std::optional<Pacing> pacing;

  /// @throws std::invalid_argument naming the first field out of range.
  void validate() const;
  [[nodiscard]] double bytes_per_second() const {
    return static_cast<double>(bytes_per_period) * 1000.0 / static_cast<double>(period_ms);
  }
  [[nodiscard]] double bits_per_second() const { return 8.0 * bytes_per_second(); }
};

/// @brief The pacer for @p budget (which must have pacing set): the budget's bytes per second over the
/// pacing window.
[[nodiscard]] LinkPacerOptions pacer_options(const LinkBudget& budget);
/// @brief The wire cost of a sample on @p budget's link (its MTU decides the fragmentation).
[[nodiscard]] WireCost wire_cost(const LinkBudget& budget);

/// @brief A Fast DDS discovery server (multi-host missions, deploy/discovery/README.md): with it set, the
/// participant is a discovery CLIENT of that server instead of using simple (multicast / initial-peer)
/// discovery. The server is `fast-discovery-server -i server_id -l address -p port`; its GUID prefix follows
/// from server_id (44.53.<id>.5f.45.50.52.4f.53.49.4d.41, Fast DDS's default schema).
struct DiscoveryServerOptions {
  std::string address;  ///< IPv4 address the server listens on
  std::uint16_t port = 11811;
  std::uint32_t server_id = 0;  ///< 0..255

  /// @throws std::invalid_argument naming the first field out of range.
  void validate() const;
};

/// @brief "ADDR:PORT" or "ADDR" (port 11811) into a server with @p server_id.
/// @throws std::invalid_argument naming dds.discovery.server when the text is not an IPv4 address and port.
[[nodiscard]] DiscoveryServerOptions parse_discovery_server(std::string_view text,
                                                            std::uint32_t server_id = 0);
/// "ADDR:PORT".
[[nodiscard]] std::string to_string(const DiscoveryServerOptions& server);

/// The GUID prefix of the server @p server names (Fast DDS's default schema for its server_id).
/// @throws std::invalid_argument naming dds.discovery.server_id when it has none.
[[nodiscard]] eprosima::fastrtps::rtps::GuidPrefix_t discovery_server_prefix(
    const DiscoveryServerOptions& server);

/// @brief Everything a participant needs.
struct ParticipantOptions {
  std::uint32_t domain_id = 0;  ///< 0..232 (UDP ports 7400 + 250 * domain must fit)
  std::string name = "speleo";
  TransportOptions transport;
  /// When set, the participant owns a flow controller (kLinkBudgetFlowController) that writers join with
  /// use_link_budget().
  std::optional<LinkBudget> link_budget;
  /// When set (UDP only), discovery goes through this server; transport.initial_peers is then not used.
  std::optional<DiscoveryServerOptions> discovery_server;
  /// A participant that stops announcing itself for this long is dropped by its peers (and its writers
  /// unmatched). Fast DDS's default is 20 s; a killed robot should be noticed in seconds.
  double lease_duration_s = 3.0;
  double lease_announcement_s = 0.5;
  /// DDS Security (off by default): authentication, access control and encryption (security_options.hpp).
  /// With it on, robot topics are bound to per-robot partitions (robot_partitions.hpp). Not with
  /// discovery_server: Fast DDS 2.9.1 cannot secure a discovery server (validate() refuses it).
  SecurityOptions security;
  /// A robot's participant: the robot it speaks for. With security on, its writers on robot topics publish
  /// in partition robot_partition(*robot_id) (Participant::publisher_qos); unset for other services.
  std::optional<std::uint32_t> robot_id;
  /// Benchmarks and tests: when set, the UDP transport descriptor built from `transport` is passed through
  /// this and the result is used instead (e.g. a ChainingTransport that counts the datagrams on the wire).
  std::function<std::shared_ptr<eprosima::fastdds::rtps::TransportDescriptorInterface>(
      std::shared_ptr<eprosima::fastdds::rtps::TransportDescriptorInterface>)>
      wrap_udp_transport;

  /// @throws std::invalid_argument naming the first field out of range.
  void validate() const;
};

/// The flow controller's name. A string literal: Fast DDS keeps the pointer, which must outlive every
/// participant and writer that uses it.
inline constexpr const char* kLinkBudgetFlowController = "speleo_link_budget";

/// @brief Bytes per period the Fast DDS 2.9 flow controller does not count but the link carries, with
/// @p budget's MTU set (0 without): 28 B of UDP/IPv4 header per datagram it admits in a period; the
/// headers of a period's last message (the controller admits a fragment when its *payload* fits what is
/// left, then adds 84 B of RTPS, INFO_DST, INFO_TS and DATA_FRAG headers and a 32 B piggybacked
/// heartbeat); and one separate 96 B heartbeat datagram, which the writer sends outside the controller.
[[nodiscard]] std::uint32_t link_budget_reserve(const LinkBudget& budget);

/// @brief The flow controller enforcing @p budget (FIFO, named kLinkBudgetFlowController):
/// max_bytes_per_period = bytes_per_period - link_budget_reserve(budget) every period_ms; with pacing, the
/// bound above the pacer: ceil(controller_factor x bytes_per_second x window) every pacing window.
/// @throws std::invalid_argument when the budget is invalid.
[[nodiscard]] std::shared_ptr<eprosima::fastdds::rtps::FlowControllerDescriptor> make_flow_controller(
    const LinkBudget& budget);

/// @brief Participant QoS for @p options: name, transport, initial peers, lease, flow controller.
/// @throws std::invalid_argument when the options are invalid (naming the field).
[[nodiscard]] eprosima::fastdds::dds::DomainParticipantQos make_participant_qos(
    const ParticipantOptions& options);

/// @brief Makes @p qos publish ASYNCHRONOUSLY through the link-budget flow controller (a flow controller only
/// acts on an asynchronous writer). The participant must have been built with a link budget.
void use_link_budget(eprosima::fastdds::dds::DataWriterQos& qos);

}  // namespace speleo::qos
