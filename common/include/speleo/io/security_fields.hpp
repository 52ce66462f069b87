#pragma once
/// @file security_fields.hpp
/// @brief The `dds.security` mapping of a robot, mothership or relay file, read the same way by every
/// loader (header-only, users link yaml-cpp; common/ has no DDS: each service turns these fields into
/// qos::SecurityOptions, speleo/qos/security_options.hpp):
/// ```yaml
/// dds:
///   security: {enabled: true, folder: pki, identity: robot_1}   # folder: relative to the YAML file
/// ```
/// The folder is deploy/security/make-mission-pki.sh's output: ca/identity_ca.pem, ca/permissions_ca.pem,
/// governance.p7s, and per identity IDENTITY/cert.pem, IDENTITY/key.pem, IDENTITY/permissions.p7s.

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "speleo/io/yaml_fields.hpp"

namespace speleo::io {

/// @brief DDS Security settings of one participant (off by default).
struct SecurityFields {
  bool enabled = false;
  std::filesystem::path folder;  ///< make-mission-pki.sh's output folder
  std::string identity;          ///< the participant's identity (a subfolder of folder), e.g. robot_1
};

/// Every file the security plugins read for @p identity in @p folder, with the option that names it (for
/// errors), in a fixed order: identity_ca, permissions_ca, governance, identity_certificate, private_key,
/// permissions.
[[nodiscard]] inline std::vector<std::pair<std::string, std::filesystem::path>> security_files(
    const std::filesystem::path& folder, const std::string& identity) {
  const std::filesystem::path id = folder / identity;
  return {{"identity_ca", folder / "ca" / "identity_ca.pem"},
          {"permissions_ca", folder / "ca" / "permissions_ca.pem"},
          {"governance", folder / "governance.p7s"},
          {"identity_certificate", id / "cert.pem"},
          {"private_key", id / "key.pem"},
          {"permissions", id / "permissions.p7s"}};
}

/// @brief Disabled: nothing. Enabled: folder and identity set and every file present and readable.
/// @throws std::invalid_argument naming the field ("dds.security.identity: ...") or the missing file
/// ("dds.security: governance file /x/governance.p7s is missing").
inline void check_security(const SecurityFields& s) {
  if (!s.enabled) return;
  if (s.folder.empty())
    throw std::invalid_argument("dds.security.folder: must be set when security is enabled");
  if (s.identity.empty())
    throw std::invalid_argument("dds.security.identity: must be set when security is enabled");
  if (s.identity.find('/') != std::string::npos || s.identity == "." || s.identity == "..")
    throw std::invalid_argument("dds.security.identity: '" + s.identity + "' is not a plain name");
  for (const auto& [what, path] : security_files(s.folder, s.identity)) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
      throw std::invalid_argument("dds.security: " + what + " file " + path.string() + " is missing");
    if (!std::ifstream(path).good())
      throw std::invalid_argument("dds.security: " + what + " file " + path.string() + " cannot be read");
  }
}

namespace yaml {

/// @brief Reads @p security (a `dds.security` mapping, possibly absent: disabled). `identity` defaults to
/// @p default_identity (robots: robot_<id>); a relative folder is taken from the YAML file's folder; with
/// security enabled every file must exist.
/// @throws io::ReadError naming the file and the field (`dds.security.folder: ...governance.p7s is missing`).
[[nodiscard]] inline SecurityFields read_security_fields(const Fields& security,
                                                         const std::string& default_identity) {
  security.only({"enabled", "folder", "identity"});
  SecurityFields o;
  o.enabled = security.boolean("enabled", false);
  if (!o.enabled) return o;
  std::filesystem::path folder = security.text("folder", "", true);
  if (folder.is_relative()) folder = std::filesystem::absolute(security.file()).parent_path() / folder;
  o.folder = folder.lexically_normal();
  o.identity = security.text("identity", default_identity);
  if (o.identity.empty()) security.fail("identity", "missing");
  try {
    check_security(o);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    const std::string field = what.find("identity:") != std::string::npos ? "identity" : "folder";
    security.fail(field, what.substr(what.find(':') + 2));
  }
  return o;
}

}  // namespace yaml
}  // namespace speleo::io
