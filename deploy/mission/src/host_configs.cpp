/// @file host_configs.cpp
/// @brief The per-host config files of a multi-host mission (host_configs.hpp).

#include "speleo/mission/host_configs.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "speleo/io/atomic_file.hpp"
#include "speleo/io/read_error.hpp"
#include "speleo/io/security_fields.hpp"

namespace speleo::mission {
namespace {

[[nodiscard]] std::string read_all(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error(p.string() + ": cannot read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Where each host's part of the mission PKI goes (DIR/<role>/pki/ copied to /etc/speleo/pki/).
constexpr const char* kHostPkiFolder = "/etc/speleo/pki";

/// Copies @p identity's part of the PKI in @p pki into @p out: the two CA certificates, the signed
/// governance and the identity's certificate, private key (owner-only) and signed permissions. Never the
/// CAs' private keys nor another identity's files.
void copy_pki_part(const std::filesystem::path& pki, const std::string& identity,
                   const std::filesystem::path& out, std::vector<std::filesystem::path>& written) {
  for (const auto& [what, from] : io::security_files(pki, identity)) {
    const std::filesystem::path to = out / std::filesystem::relative(from, pki);
    std::filesystem::create_directories(to.parent_path());
    io::write_file_atomic(to, read_all(from));
    if (what == "private_key")
      std::filesystem::permissions(to,
                                   std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
    written.push_back(to);
  }
}

[[nodiscard]] std::string join(const std::vector<std::string>& args) {
  std::string out;
  for (const std::string& a : args) out += (out.empty() ? "" : " ") + a;
  return out;
}

}  // namespace

std::string discovery_server_xml(const MissionOptions& m) {
  if (!m.network.discovery_server) throw std::invalid_argument("dds.discovery: the mission has no server");
  const std::string& server = *m.network.discovery_server;
  const std::size_t colon = server.rfind(':');
  char id[3];
  std::snprintf(id, sizeof id, "%02x", m.network.discovery_server_id);
  // The server's own lease (how long its clients wait for it; each client's own lease is how long the server
  // waits for that client): the mission's, or Fast DDS's default 20 s, what the server had before.
  const double lease = m.network.lease_duration_s.value_or(kDefaultServerLeaseS);
  const long long lease_total_ns = std::llround(lease * 1e9);
  const long long lease_s = lease_total_ns / 1'000'000'000, lease_ns = lease_total_ns % 1'000'000'000;
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- Written by speleo-mission configs from " << m.file.string()
    << ": fast-discovery-server -x this file -->\n"
    << "<dds xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\">\n  <profiles>\n"
    << "    <participant profile_name=\"speleo_discovery_server\" is_default_profile=\"true\">\n      "
       "<rtps>\n"
    << "        <name>speleo-discovery-server</name>\n"
    << "        <prefix>44.53." << id << ".5f.45.50.52.4f.53.49.4d.41</prefix>\n        <builtin>\n"
    << "          <discovery_config>\n            <discoveryProtocol>SERVER</discoveryProtocol>\n"
    << "            <leaseDuration><sec>" << lease_s << "</sec><nanosec>" << lease_ns
    << "</nanosec></leaseDuration>\n"
    << "            <leaseAnnouncement><nanosec>500000000</nanosec></leaseAnnouncement>\n"
    << "          </discovery_config>\n          <metatrafficUnicastLocatorList>\n            <locator>\n"
    << "              <udpv4>\n                <address>" << server.substr(0, colon) << "</address>\n"
    << "                <port>" << server.substr(colon + 1) << "</port>\n              </udpv4>\n"
    << "            </locator>\n          </metatrafficUnicastLocatorList>\n        </builtin>\n"
    << "      </rtps>\n    </participant>\n  </profiles>\n</dds>\n";
  return x.str();
}

std::vector<std::filesystem::path> write_host_configs(const MissionOptions& mission,
                                                      const std::filesystem::path& dir,
                                                      std::uint64_t epoch_ns) {
  if (mission.security.enabled && mission.security.folder.empty())
    throw io::ReadError(
        mission.file,
        "dds.security.folder: a multi-host mission's configs need its PKI, each host's part of which they "
        "carry (make it with deploy/security/make-mission-pki.sh)");
  // Secured: each host's files name /etc/speleo/pki, and DIR/<role>/pki holds that host's part only.
  MissionOptions m = mission;
  if (m.security.enabled) m.security.folder = kHostPkiFolder;
  std::vector<std::filesystem::path> written;
  const auto pki_part = [&](const std::string& role, const std::string& identity) {
    if (mission.security.enabled)
      copy_pki_part(mission.security.folder, identity, dir / role / "pki", written);
  };
  const auto put = [&](const std::filesystem::path& p, const std::string& text) {
    std::filesystem::create_directories(p.parent_path());
    io::write_file_atomic(p, text);
    written.push_back(p);
  };
  for (std::size_t i = 0; i < m.robots.size(); ++i) {
    const std::string role = "robot" + std::to_string(m.robots[i].id);
    put(dir / role / (role + ".yaml"), robot_config_yaml(m, i));
    pki_part(role, "robot_" + std::to_string(m.robots[i].id));
  }
  if (m.mothership.enabled) {
    put(dir / "mothership" / "mothership.yaml", mothership_config_yaml(m, "/var/lib/speleo/mothership"));
    pki_part("mothership", "mothership");
  }
  if (m.relay) {
    const std::string mission_text = m.security.enabled ? relay_mission_yaml(m) : read_all(m.file);
    for (const std::string role : {"relay", "earth"}) {
      std::vector<std::string> dds = {"--domain", std::to_string(m.domain_id), "--transport", m.transport};
      const std::vector<std::string> net = relay_network_args(m, role);
      dds.insert(dds.end(), net.begin(), net.end());
      const std::string var = role == "relay" ? "SPELEO_RELAY_DDS" : "SPELEO_EARTH_DDS";
      put(dir / role / "mission.yaml", mission_text);
      put(dir / role / (role + ".env"),
          "# Written by speleo-mission configs: the mission clock (shared by relay and Earth) and DDS args\n"
          "SPELEO_EPOCH_NS=" +
              std::to_string(epoch_ns) + "\n" + var + "=" + join(dds) + "\n");
      pki_part(role, role);  // the relay's identity is relay, the Earth station's earth
    }
  }
  if (m.network.discovery_server) put(dir / "discovery" / "discovery_server.xml", discovery_server_xml(m));
  return written;
}

}  // namespace speleo::mission
