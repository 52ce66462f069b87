/// @file security_options.cpp
/// @brief DDS Security properties of a participant from a mission PKI folder.

#include "speleo/qos/security_options.hpp"

#include <stdexcept>

#include "speleo/io/security_fields.hpp"

namespace speleo::qos {
namespace {

void add(eprosima::fastdds::dds::DomainParticipantQos& qos, const std::string& name,
         const std::string& value) {
  qos.properties().properties().emplace_back(name, value);
}

std::string file_uri(const std::filesystem::path& path) {
  return "file://" + std::filesystem::absolute(path).lexically_normal().string();
}

}  // namespace

std::vector<std::pair<std::string, std::filesystem::path>> SecurityOptions::files() const {
  return io::security_files(folder, identity);
}

void SecurityOptions::validate() const {
  io::check_security({enabled, folder, identity});
}

std::string robot_partition(std::uint32_t robot_id) {
  return "robot_" + std::to_string(robot_id);
}

std::string robot_identity(std::uint32_t robot_id) {
  return "robot_" + std::to_string(robot_id);
}

void apply_security(const SecurityOptions& options, eprosima::fastdds::dds::DomainParticipantQos& qos) {
  options.validate();
  if (!options.enabled) return;
  const auto f = options.files();
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  add(qos, "dds.sec.auth.plugin", "builtin.PKI-DH");
  add(qos, auth + "identity_ca", file_uri(f[0].second));
  add(qos, auth + "identity_certificate", file_uri(f[3].second));
  add(qos, auth + "private_key", file_uri(f[4].second));
  add(qos, "dds.sec.access.plugin", "builtin.Access-Permissions");
  add(qos, access + "permissions_ca", file_uri(f[1].second));
  add(qos, access + "governance", file_uri(f[2].second));
  add(qos, access + "permissions", file_uri(f[5].second));
  add(qos, "dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace speleo::qos
