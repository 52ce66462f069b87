/// @file security_options.cpp
/// @brief DDS Security properties of a participant from a mission PKI folder.

#include "speleo/qos/security_options.hpp"

#include <fstream>
#include <stdexcept>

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
  const std::filesystem::path id = folder / identity;
  return {{"identity_ca", folder / "ca" / "identity_ca.pem"},
          {"permissions_ca", folder / "ca" / "permissions_ca.pem"},
          {"governance", folder / "governance.p7s"},
          {"identity_certificate", id / "cert.pem"},
          {"private_key", id / "key.pem"},
          {"permissions", id / "permissions.p7s"}};
}

void SecurityOptions::validate() const {
  if (!enabled) return;
  if (folder.empty())
    throw std::invalid_argument("dds.security.folder: must be set when security is enabled");
  if (identity.empty())
    throw std::invalid_argument("dds.security.identity: must be set when security is enabled");
  if (identity.find('/') != std::string::npos || identity == "." || identity == "..")
    throw std::invalid_argument("dds.security.identity: '" + identity + "' is not a plain name");
  for (const auto& [what, path] : files()) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
      throw std::invalid_argument("dds.security: " + what + " file " + path.string() + " is missing");
    if (!std::ifstream(path).good())
      throw std::invalid_argument("dds.security: " + what + " file " + path.string() + " cannot be read");
  }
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
