#pragma once
/// @file dds_network_fields.hpp
/// @brief The network part of a `dds:` section, read the same way by every service's loader (robot,
/// mothership, mission): which interfaces a participant uses, where simple discovery looks for peers, and the
/// discovery server of a multi-host mission. Plain strings here (common/ has no DDS); each service turns them
/// into speleo::qos options, which validate them again.
///
/// ```yaml
/// dds:
///   interfaces: [10.77.0.11]          # IPv4 addresses this process may use; [] = every interface
///   initial_peers: [127.0.0.1]        # simple discovery only
///   initial_peers_range: 4            # participant ids announced to on each initial peer (default 32)
///   lease_duration_s: 90              # participant lease (default 3): above the longest link outage
///   discovery: {server: "10.77.0.1:11811", server_id: 0}   # every participant a client of this server
/// ```

#include <arpa/inet.h>

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "speleo/io/yaml_fields.hpp"

namespace speleo::io::yaml {

/// @brief What a `dds:` section says about the network; unset fields keep the service's defaults.
struct DdsNetworkFields {
  std::optional<std::vector<std::string>> interfaces;
  std::optional<std::vector<std::string>> initial_peers;
  /// Participant ids per initial peer this participant announces itself to (Fast DDS's maxInitialPeersRange,
  /// 1..120): one datagram each per announcement, so on a slow link as few as the peers' hosts run
  /// participants (a secured DATA(p) is ~820 B: to 32 ids on 4 peers it filled a 250 kbit/s link).
  std::optional<std::uint32_t> initial_peers_range;
  /// The participant's discovery lease (s, 1..3600): peers and the discovery server drop a participant
  /// they have not heard from for this long. A link outage shorter than it costs no discovery at all (the
  /// reliable writers' queues simply hold and drain); a longer one makes everybody re-discover everybody.
  std::optional<double> lease_duration_s;
  std::optional<std::string> discovery_server;  ///< "ADDR:PORT" (validated: IPv4 address, port 1..65535)
  std::uint32_t discovery_server_id = 0;
};

/// The keys read_dds_network() reads (for Fields::only).
[[nodiscard]] inline std::set<std::string> dds_network_keys() {
  return {"interfaces", "initial_peers", "initial_peers_range", "lease_duration_s", "discovery"};
}

[[nodiscard]] inline bool is_ipv4_address(const std::string& text) {
  in_addr addr{};
  return inet_pton(AF_INET, text.c_str(), &addr) == 1;
}

/// @brief "ADDR:PORT" with an IPv4 address and a port in 1..65535.
[[nodiscard]] inline bool is_ipv4_endpoint(const std::string& text) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos || colon + 1 == text.size() || text.size() - colon > 6) return false;
  for (std::size_t i = colon + 1; i < text.size(); ++i) {
    if (text[i] < '0' || text[i] > '9') return false;
  }
  const unsigned long port = std::stoul(text.substr(colon + 1));
  return port >= 1 && port <= 65535 && is_ipv4_address(text.substr(0, colon));
}

/// @brief Reads the network fields of @p dds. @throws io::ReadError naming the file and the field.
[[nodiscard]] inline DdsNetworkFields read_dds_network(const Fields& dds) {
  DdsNetworkFields out;
  const auto addresses = [&](const std::string& key) {
    const YAML::Node n = dds.raw(key);
    if (!n.IsSequence()) dds.fail(key, "expected a list of IPv4 addresses");
    std::vector<std::string> list;
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string item = key + "[" + std::to_string(i) + "]";
      if (!n[i].IsScalar()) dds.fail(item, "expected an IPv4 address");
      list.push_back(n[i].as<std::string>());
      if (!is_ipv4_address(list.back())) dds.fail(item, "'" + list.back() + "' is not an IPv4 address");
    }
    return list;
  };
  if (dds.has("interfaces")) out.interfaces = addresses("interfaces");
  if (dds.has("initial_peers")) out.initial_peers = addresses("initial_peers");
  if (dds.has("initial_peers_range"))
    out.initial_peers_range = static_cast<std::uint32_t>(dds.integer("initial_peers_range", 32, 1, 120));
  if (dds.has("lease_duration_s")) out.lease_duration_s = dds.number("lease_duration_s", 3.0, 1.0, 3600.0);
  if (dds.has("discovery") && !dds.raw("discovery").IsNull()) {
    const Fields d = dds.child("discovery");
    d.only({"server", "server_id"});
    out.discovery_server = d.text("server", "", true);
    if (!is_ipv4_endpoint(*out.discovery_server))
      d.fail("server",
             "expected ADDR:PORT (IPv4 address, port 1..65535), got '" + *out.discovery_server + "'");
    out.discovery_server_id = static_cast<std::uint32_t>(d.integer("server_id", 0, 0, 255));
  }
  return out;
}

/// @brief Writes @p net back under @p dds (the launcher passing a mission's settings on to each service).
inline void write_dds_network(const DdsNetworkFields& net, YAML::Node dds) {
  const auto list = [](const std::vector<std::string>& items) {
    YAML::Node n(YAML::NodeType::Sequence);
    for (const std::string& s : items) n.push_back(s);
    n.SetStyle(YAML::EmitterStyle::Flow);
    return n;
  };
  if (net.interfaces) dds["interfaces"] = list(*net.interfaces);
  if (net.initial_peers) dds["initial_peers"] = list(*net.initial_peers);
  if (net.initial_peers_range) dds["initial_peers_range"] = *net.initial_peers_range;
  if (net.lease_duration_s) dds["lease_duration_s"] = *net.lease_duration_s;
  if (net.discovery_server) {
    dds["discovery"]["server"] = *net.discovery_server;
    dds["discovery"]["server_id"] = net.discovery_server_id;
  }
}

}  // namespace speleo::io::yaml
