#pragma once
/// @file security_yaml.hpp
/// @brief The `dds.security` mapping of a robot, mothership or relay file into qos::SecurityOptions
/// (header-only: users link yaml-cpp, as for speleo/io/yaml_fields.hpp; the reading itself is
/// io::yaml::read_security_fields, speleo/io/security_fields.hpp):
/// ```yaml
/// dds:
///   security: {enabled: true, folder: pki, identity: robot_1}   # folder: relative to the YAML file
/// ```
/// `identity` defaults to @p default_identity (robots: robot_<id>). Every field is checked, and with
/// security enabled every file the plugins read must exist: errors name the YAML file and the field
/// (`dds.security.folder: ...governance.p7s is missing`).

#include <string>

#include "speleo/io/security_fields.hpp"
#include "speleo/io/yaml_fields.hpp"
#include "speleo/qos/security_options.hpp"

namespace speleo::qos {

/// The plain fields as SecurityOptions.
[[nodiscard]] inline SecurityOptions to_security_options(const io::SecurityFields& f) {
  return {f.enabled, f.folder, f.identity};
}

/// @throws io::ReadError naming the file and the field.
[[nodiscard]] inline SecurityOptions read_security(const io::yaml::Fields& security,
                                                   const std::string& default_identity) {
  return to_security_options(io::yaml::read_security_fields(security, default_identity));
}

}  // namespace speleo::qos
