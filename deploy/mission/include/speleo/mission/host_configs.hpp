#pragma once
/// @file host_configs.hpp
/// @brief Per-host config files of a multi-host mission (`speleo-mission configs MISSION.yaml --output DIR`):
/// one folder per role, its files meant for /etc/speleo/ on that host, read by the systemd units in
/// deploy/systemd/ (README "Multi-host run"):
///
/// | folder | files |
/// |---|---|
/// | DIR/robot<ID>/ | robot<ID>.yaml (the robot config; its dds: names the host's interface and the server) |
/// | DIR/mothership/ | mothership.yaml (output_dir /var/lib/speleo/mothership) |
/// | DIR/relay/, DIR/earth/ | mission.yaml (a copy of the mission file), relay.env / earth.env (mission
/// clock, DDS args) | | DIR/discovery/ | discovery_server.xml (fast-discovery-server -x: the server's id,
/// address and port) |
///
/// relay/ and earth/ only when the mission has a relay: section, discovery/ only with dds.discovery.
/// Secured (dds.security with a folder): every role's files name /etc/speleo/pki, and DIR/<role>/pki/ holds
/// that host's part of the mission PKI only: ca/identity_ca.pem, ca/permissions_ca.pem, governance.p7s and
/// <identity>/{cert.pem, key.pem (mode 0600), permissions.p7s} (identities robot_<ID>, mothership, relay,
/// earth). Neither the CAs' private keys nor another host's key leave the folder the PKI was made in.

#include <cstdint>
#include <filesystem>
#include <vector>

#include "speleo/mission/mission_options.hpp"

namespace speleo::mission {

/// @brief Writes the per-host files of @p mission into @p dir (each atomically); @p epoch_ns is the mission
/// clock's second 0 that relay.env and earth.env share. Returns the files written.
/// @throws std::runtime_error when a file cannot be written.
[[nodiscard]] std::vector<std::filesystem::path> write_host_configs(const MissionOptions& mission,
                                                                    const std::filesystem::path& dir,
                                                                    std::uint64_t epoch_ns);

/// The discovery server's own lease when the mission sets no dds.lease_duration_s (Fast DDS's default).
inline constexpr double kDefaultServerLeaseS = 20.0;

/// @brief The discovery server's XML (deploy/discovery/discovery_server.xml's form) for @p mission's
/// dds.discovery, its lease the mission's dds.lease_duration_s (or kDefaultServerLeaseS).
/// @throws std::invalid_argument when the mission has no discovery server.
[[nodiscard]] std::string discovery_server_xml(const MissionOptions& mission);

}  // namespace speleo::mission
