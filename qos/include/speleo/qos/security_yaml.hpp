#pragma once
/// @file security_yaml.hpp
/// @brief The `dds.security` mapping of a robot, mothership or mission file into qos::SecurityOptions
/// (header-only: users link yaml-cpp, as for speleo/io/yaml_fields.hpp):
/// ```yaml
/// dds:
///   security: {enabled: true, folder: pki, identity: robot_1}   # folder: relative to the YAML file
/// ```
/// `identity` defaults to @p default_identity (robots: robot_<id>). Every field is checked, and with
/// security enabled every file the plugins read must exist: errors name the YAML file and the field
/// (`dds.security.folder: ...governance.p7s is missing`).

#include <filesystem>
#include <stdexcept>
#include <string>

#include "speleo/io/yaml_fields.hpp"
#include "speleo/qos/security_options.hpp"

namespace speleo::qos {

/// @throws io::ReadError naming the file and the field.
[[nodiscard]] inline SecurityOptions read_security(const io::yaml::Fields& security,
                                                   const std::string& default_identity) {
  security.only({"enabled", "folder", "identity"});
  SecurityOptions o;
  o.enabled = security.boolean("enabled", false);
  if (!o.enabled) return o;
  std::filesystem::path folder = security.text("folder", "", true);
  if (folder.is_relative()) folder = std::filesystem::absolute(security.file()).parent_path() / folder;
  o.folder = folder.lexically_normal();
  o.identity = security.text("identity", default_identity);
  if (o.identity.empty()) security.fail("identity", "missing");
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    const std::string field = what.find("identity:") != std::string::npos ? "identity" : "folder";
    security.fail(field, what.substr(what.find(':') + 2));
  }
  return o;
}

}  // namespace speleo::qos
