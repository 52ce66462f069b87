/// @file participant_options.cpp
/// @brief Validation of the typed participant options and the Fast DDS QoS built from them.

#include "speleo/qos/participant_options.hpp"

#include <arpa/inet.h>

#include <cmath>
#include <stdexcept>

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/common/Locator.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

namespace speleo::qos {
namespace {

using eprosima::fastdds::dds::DomainParticipantQos;
using eprosima::fastrtps::Duration_t;

[[noreturn]] void refuse(const std::string& field, const std::string& why) {
  throw std::invalid_argument(field + ": " + why);
}

bool is_ipv4(const std::string& text) {
  in_addr addr{};
  return inet_pton(AF_INET, text.c_str(), &addr) == 1;
}

constexpr std::uint32_t kUdpIpHeaderBytes = 28;  // UDP 8 + IPv4 20
constexpr std::uint32_t kLastMessageHeaderBytes =
    116;  // RTPS 20 + INFO_DST 16 + INFO_TS 12 + DATA_FRAG 36 + HB 32
constexpr std::uint32_t kHeartbeatDatagramBytes = 96;  // RTPS 20 + INFO_DST 16 + HEARTBEAT 32 + UDP/IP 28

Duration_t to_duration(double seconds) {
  const auto sec = static_cast<std::int32_t>(std::floor(seconds));
  const auto nsec = static_cast<std::uint32_t>(std::llround((seconds - sec) * 1e9));
  return Duration_t(sec, nsec);
}

void add_udp_transport(const ParticipantOptions& options, DomainParticipantQos& qos) {
  const TransportOptions& t = options.transport;
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList = t.interface_whitelist;
  udp->receiveBufferSize = t.receive_buffer_bytes;
  udp->sendBufferSize = t.send_buffer_bytes;
  udp->maxInitialPeersRange = t.max_initial_peers_range;
  if (options.link_budget && options.link_budget->mtu_bytes > 0)
    udp->maxMessageSize = options.link_budget->mtu_bytes - kUdpIpHeaderBytes;
  if (options.link_budget && options.link_budget->pacing && options.link_budget->pacing->shape_datagrams)
    udp->maxMessageSize = options.link_budget->pacing->datagram_mtu_bytes - kUdpIpHeaderBytes;
  if (options.wrap_udp_transport) {
    qos.transport().user_transports.push_back(options.wrap_udp_transport(udp));
  } else {
    qos.transport().user_transports.push_back(udp);
  }
  if (options.discovery_server) return;  // a discovery client finds its peers through the server
  for (const std::string& peer : t.initial_peers) {
    eprosima::fastrtps::rtps::Locator_t locator;  // port 0: Fast DDS tries the domain's well-known ports
    eprosima::fastrtps::rtps::IPLocator::setIPv4(locator, peer);
    qos.wire_protocol().builtin.initialPeersList.push_back(locator);
  }
}

void make_discovery_client(const DiscoveryServerOptions& server, DomainParticipantQos& qos) {
  using eprosima::fastrtps::rtps::DiscoveryProtocol_t;
  eprosima::fastdds::rtps::RemoteServerAttributes remote;
  remote.guidPrefix = discovery_server_prefix(server);
  eprosima::fastrtps::rtps::Locator_t locator;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(locator, server.address);
  locator.port = server.port;
  remote.metatrafficUnicastLocatorList.push_back(locator);
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  discovery.discoveryProtocol = DiscoveryProtocol_t::CLIENT;
  discovery.m_DiscoveryServers.push_back(remote);
}

void add_shm_transport(const TransportOptions& t, DomainParticipantQos& qos) {
  auto shm = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>();
  shm->segment_size(t.shm_segment_bytes);
  qos.transport().user_transports.push_back(shm);
}

}  // namespace

eprosima::fastrtps::rtps::GuidPrefix_t discovery_server_prefix(const DiscoveryServerOptions& server) {
  eprosima::fastrtps::rtps::GuidPrefix_t prefix;
  if (!eprosima::fastdds::rtps::get_server_client_default_guidPrefix(static_cast<int>(server.server_id),
                                                                     prefix))
    refuse("dds.discovery.server_id", "no default GUID prefix for " + std::to_string(server.server_id));
  return prefix;
}

TransportKind parse_transport_kind(std::string_view text) {
  if (text == "udp") return TransportKind::kUdp;
  if (text == "shm") return TransportKind::kShm;
  std::string why(text);  // built in steps: GCC 12 warns (-Wrestrict, falsely) on "'" + std::string(...)
  why += " is not udp or shm";
  refuse("transport.kind", why);
}

std::string_view to_string(TransportKind kind) {
  return kind == TransportKind::kUdp ? "udp" : "shm";
}

void TransportOptions::validate() const {
  for (const std::string& a : interface_whitelist) {
    if (!is_ipv4(a)) refuse("transport.interface_whitelist", "'" + a + "' is not an IPv4 address");
  }
  for (const std::string& a : initial_peers) {
    if (!is_ipv4(a)) refuse("transport.initial_peers", "'" + a + "' is not an IPv4 address");
  }
  if (receive_buffer_bytes != 0 && receive_buffer_bytes < 65536)
    refuse("transport.receive_buffer_bytes", "must be 0 (system default) or at least 65536");
  if (send_buffer_bytes != 0 && send_buffer_bytes < 65536)
    refuse("transport.send_buffer_bytes", "must be 0 (system default) or at least 65536");
  if (max_initial_peers_range < 1 || max_initial_peers_range > 120)
    refuse("transport.max_initial_peers_range", "must be in 1..120");
  if (shm_segment_bytes < 512u * 1024u) refuse("transport.shm_segment_bytes", "must be at least 524288");
}

void DiscoveryServerOptions::validate() const {
  if (!is_ipv4(address)) refuse("dds.discovery.server", "'" + address + "' is not an IPv4 address");
  if (port == 0) refuse("dds.discovery.server", "port must be in 1..65535");
  if (server_id > 255) refuse("dds.discovery.server_id", "must be in 0..255");
}

DiscoveryServerOptions parse_discovery_server(std::string_view text, std::uint32_t server_id) {
  DiscoveryServerOptions server;
  server.server_id = server_id;
  const std::string s(text);
  const std::size_t colon = s.rfind(':');
  server.address = s.substr(0, colon);
  if (colon != std::string::npos) {
    const std::string port = s.substr(colon + 1);
    std::size_t used = 0;
    unsigned long value = 0;
    try {
      value = std::stoul(port, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (port.empty() || used != port.size() || value < 1 || value > 65535)
      refuse("dds.discovery.server", "'" + s + "': the port must be a number in 1..65535");
    server.port = static_cast<std::uint16_t>(value);
  }
  server.validate();
  return server;
}

std::string to_string(const DiscoveryServerOptions& server) {
  return server.address + ":" + std::to_string(server.port);
}

void LinkBudget::validate() const {
  if (bytes_per_period < 512) refuse("link_budget.bytes_per_period", "must be at least 512 bytes");
  if (bytes_per_period > static_cast<std::uint32_t>(INT32_MAX))
    refuse("link_budget.bytes_per_period", "must fit a signed 32-bit integer");
  if (period_ms < 1 || period_ms > 10000) refuse("link_budget.period_ms", "must be in 1..10000");
  if (mtu_bytes != 0 && (mtu_bytes < 576 || mtu_bytes > 65535))
    refuse("link_budget.mtu_bytes", "must be 0 (Fast DDS defaults) or in 576..65535");
  if (link_budget_reserve(*this) + 512 > bytes_per_period)
    refuse("link_budget.bytes_per_period", "leaves under 512 bytes once the headers are reserved");
  if (pacing) {
    if (pacing->window_ms < 10 || pacing->window_ms > 60000)
      refuse("link_budget.pacing.window_ms", "must be in 10..60000");
    if (pacing->jitter_margin_ms > pacing->window_ms)
      refuse("link_budget.pacing.jitter_margin_ms", "must be in 0..window_ms");
    if (!(pacing->controller_factor >= 1.0 && pacing->controller_factor <= 4.0))
      refuse("link_budget.pacing.controller_factor", "must be in [1, 4]");
    if (pacing->shape_datagrams && (pacing->datagram_mtu_bytes < 576 || pacing->datagram_mtu_bytes > 9000))
      refuse("link_budget.pacing.datagram_mtu_bytes", "must be in 576..9000");
    const double window_bytes = bytes_per_second() * static_cast<double>(pacing->window_ms) / 1000.0;
    if (pacing->bound_factor() * window_bytes > static_cast<double>(INT32_MAX))
      refuse("link_budget.pacing.window_ms", "the controller's bound must fit a signed 32-bit integer");
  }
}

LinkPacerOptions pacer_options(const LinkBudget& budget) {
  if (!budget.pacing) throw std::invalid_argument("link_budget.pacing: not set");
  LinkPacerOptions o;
  o.bytes_per_second = budget.bytes_per_second();
  o.window = std::chrono::milliseconds(budget.pacing->window_ms);
  o.jitter_margin = std::chrono::milliseconds(budget.pacing->jitter_margin_ms);
  return o;
}

WireCost wire_cost(const LinkBudget& budget) {
  WireCost c;
  if (budget.mtu_bytes > 0) c = WireCost::for_mtu(budget.mtu_bytes);
  return c;
}

std::uint32_t link_budget_reserve(const LinkBudget& budget) {
  if (budget.mtu_bytes == 0) return 0;
  const std::uint32_t datagram = budget.mtu_bytes - kUdpIpHeaderBytes;
  const std::uint32_t datagrams = (budget.bytes_per_period + datagram - 1) / datagram;
  return kUdpIpHeaderBytes * datagrams + kLastMessageHeaderBytes + kHeartbeatDatagramBytes;
}

void ParticipantOptions::validate() const {
  if (domain_id > 232) refuse("dds.domain_id", "must be in 0..232");
  if (name.empty()) refuse("dds.name", "must not be empty");
  transport.validate();
  if (link_budget) link_budget->validate();
  if (discovery_server) {
    discovery_server->validate();
    if (transport.kind != TransportKind::kUdp)
      refuse("dds.discovery", "a discovery server needs transport udp");
  }
  if (!(lease_duration_s >= 0.5 && lease_duration_s <= 3600.0))
    refuse("dds.lease_duration_s", "must be in 0.5..3600");
  if (!(lease_announcement_s > 0.0 && lease_announcement_s < lease_duration_s))
    refuse("dds.lease_announcement_s", "must be positive and below lease_duration_s");
  security.validate();
  if (security.enabled && discovery_server)
    refuse("dds.security",
           "not with a discovery server (dds.discovery): Fast DDS 2.9.1 cannot secure one (PKI-DH derives "
           "the server's GUID prefix from its certificate, so clients never find it at its well-known "
           "prefix, and server and clients abort on an assertion in SecurityManager::encode_rtps_message); "
           "use simple discovery with initial peers");
}

std::shared_ptr<eprosima::fastdds::rtps::FlowControllerDescriptor> make_flow_controller(
    const LinkBudget& budget) {
  budget.validate();
  auto fc = std::make_shared<eprosima::fastdds::rtps::FlowControllerDescriptor>();
  fc->name = kLinkBudgetFlowController;
  fc->scheduler = eprosima::fastdds::rtps::FlowControllerSchedulerPolicy::FIFO;
  if (budget.pacing) {
    const double window_s = static_cast<double>(budget.pacing->window_ms) / 1000.0;
    fc->max_bytes_per_period = static_cast<std::int32_t>(
        std::ceil(budget.pacing->bound_factor() * budget.bytes_per_second() * window_s));
    fc->period_ms = budget.pacing->window_ms;
    return fc;
  }
  fc->max_bytes_per_period = static_cast<std::int32_t>(budget.bytes_per_period - link_budget_reserve(budget));
  fc->period_ms = budget.period_ms;
  return fc;
}

DomainParticipantQos make_participant_qos(const ParticipantOptions& options) {
  options.validate();
  DomainParticipantQos qos;
  qos.name(options.name);
  qos.transport().use_builtin_transports = false;
  if (options.transport.kind == TransportKind::kUdp) {
    add_udp_transport(options, qos);
  } else {
    add_shm_transport(options.transport, qos);
  }
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  discovery.leaseDuration = to_duration(options.lease_duration_s);
  discovery.leaseDuration_announcementperiod = to_duration(options.lease_announcement_s);
  if (options.discovery_server) make_discovery_client(*options.discovery_server, qos);
  if (options.link_budget) qos.flow_controllers().push_back(make_flow_controller(*options.link_budget));
  apply_security(options.security, qos);
  return qos;
}

void use_link_budget(eprosima::fastdds::dds::DataWriterQos& qos) {
  qos.publish_mode().kind = eprosima::fastdds::dds::ASYNCHRONOUS_PUBLISH_MODE;
  qos.publish_mode().flow_controller_name = kLinkBudgetFlowController;
}

}  // namespace speleo::qos
