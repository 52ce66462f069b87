/// @file host_configs.cpp
/// @brief The per-host config files of a multi-host mission (host_configs.hpp).

#include "speleo/mission/host_configs.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "speleo/io/atomic_file.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::mission {
namespace {

[[nodiscard]] std::string read_all(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error(p.string() + ": cannot read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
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
    << "            <leaseDuration><sec>3</sec></leaseDuration>\n"
    << "            <leaseAnnouncement><nanosec>500000000</nanosec></leaseAnnouncement>\n"
    << "          </discovery_config>\n          <metatrafficUnicastLocatorList>\n            <locator>\n"
    << "              <udpv4>\n                <address>" << server.substr(0, colon) << "</address>\n"
    << "                <port>" << server.substr(colon + 1) << "</port>\n              </udpv4>\n"
    << "            </locator>\n          </metatrafficUnicastLocatorList>\n        </builtin>\n"
    << "      </rtps>\n    </participant>\n  </profiles>\n</dds>\n";
  return x.str();
}

std::vector<std::filesystem::path> write_host_configs(const MissionOptions& m,
                                                      const std::filesystem::path& dir,
                                                      std::uint64_t epoch_ns) {
  if (m.security.enabled && m.security.folder.empty())
    throw io::ReadError(
        m.file,
        "dds.security.folder: a multi-host mission's configs name the PKI every host has a copy of "
        "(make it with deploy/security/make-mission-pki.sh)");
  std::vector<std::filesystem::path> written;
  const auto put = [&](const std::filesystem::path& p, const std::string& text) {
    std::filesystem::create_directories(p.parent_path());
    io::write_file_atomic(p, text);
    written.push_back(p);
  };
  for (std::size_t i = 0; i < m.robots.size(); ++i) {
    const std::string role = "robot" + std::to_string(m.robots[i].id);
    put(dir / role / (role + ".yaml"), robot_config_yaml(m, i));
  }
  if (m.mothership.enabled)
    put(dir / "mothership" / "mothership.yaml", mothership_config_yaml(m, "/var/lib/speleo/mothership"));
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
    }
  }
  if (m.network.discovery_server) put(dir / "discovery" / "discovery_server.xml", discovery_server_xml(m));
  return written;
}

}  // namespace speleo::mission
