#pragma once
/// @file security_options.hpp
/// @brief DDS Security for a participant: Fast DDS's built-in plugins (PKI-DH authentication,
/// Access-Permissions access control with signed governance and permissions, AES-GCM-GMAC encryption), fed
/// from a folder made by deploy/security/make-mission-pki.sh.
///
/// Folder layout (FOLDER/...): ca/identity_ca.pem, ca/permissions_ca.pem, governance.p7s, and per identity
/// IDENTITY/cert.pem, IDENTITY/key.pem, IDENTITY/permissions.p7s.
///
/// Robot ids are bound to identities through DDS partitions: the permissions let identity robot_<id>
/// publish robot topics only in partition robot_partition(id), and a reader that takes robot j's samples
/// from partition robot_partition(j) only, and refuses those whose robot_id is not j, never accepts a
/// sample under a robot id its writer's certificate does not carry (DDS access control works per topic
/// and partition, not per key). See deploy/security/README.md.

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

namespace speleo::qos {

struct SecurityOptions {
  bool enabled = false;
  std::filesystem::path folder;  ///< make-mission-pki.sh's output folder
  std::string identity;          ///< the participant's identity (a subfolder of folder), e.g. robot_1

  /// Every file the plugins read, with the option that names it (for errors), in a fixed order.
  [[nodiscard]] std::vector<std::pair<std::string, std::filesystem::path>> files() const;
  /// Disabled: nothing. Enabled: folder and identity set and every file present and readable.
  /// @throws std::invalid_argument naming the field or the missing file.
  void validate() const;
};

/// The partition identity robot_<id> may publish robot topics in: "robot_<id>".
[[nodiscard]] std::string robot_partition(std::uint32_t robot_id);
/// The identity (certificate name) of robot @p robot_id: "robot_<id>".
[[nodiscard]] std::string robot_identity(std::uint32_t robot_id);

/// @brief Sets the dds.sec.* properties of @p qos for @p options (nothing when disabled), with file: URIs
/// of absolute paths. @throws std::invalid_argument when the options are invalid.
void apply_security(const SecurityOptions& options, eprosima::fastdds::dds::DomainParticipantQos& qos);

}  // namespace speleo::qos
