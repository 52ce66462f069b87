#pragma once
/// @file mission_runner.hpp
/// @brief Runs a mission on this machine: writes each robot's config, starts every robot process (robots
/// now; mothership and relay once they exist), stops them cleanly (SIGTERM, wait, SIGKILL as the last
/// resort) and checks what each left in DIR/robots/<id>/.

#include <atomic>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "speleo/mission/mission_options.hpp"

namespace speleo::mission {

/// @brief How to run a mission (command-line settings on top of the mission file).
struct RunOptions {
  std::filesystem::path output_dir;
  std::optional<double> duration_s;        ///< overrides the mission's duration_s
  std::optional<std::uint32_t> domain_id;  ///< overrides dds.domain_id (tests: one domain per test)
  std::optional<std::string> transport;    ///< overrides dds.transport
  std::optional<bool> record_own_only;     ///< overrides grid.record_own_only
  std::filesystem::path robot_executable;  ///< speleo-robot
  std::filesystem::path
      mothership_executable;               ///< speleo-mothership (when the mission's mothership is enabled)
  std::filesystem::path relay_executable;  ///< speleo-relay (started when the mission has a relay: section)
  /// deploy/security/make-mission-pki.sh: makes DIR/pki for a secured mission without dds.security.folder.
  std::filesystem::path pki_script;
  std::ostream* log = nullptr;  ///< the launcher's progress lines; null: std::cout
};

/// @brief What happened to one robot.
struct RobotOutcome {
  std::uint32_t id = 0;
  int exit_code = -1;          ///< 128 + signal when killed
  bool settled = false;        ///< it reported settled before the stop
  bool killed = false;         ///< needed SIGKILL
  bool stats_ok = false;       ///< stats.json present with the required fields
  std::uint32_t restarts = 0;  ///< times it died and was started again (MissionRobot::restart)
  std::string problem;         ///< why it counts as failed (empty when fine)
};

/// @brief The outcome of a mission run.
struct MissionOutcome {
  std::vector<RobotOutcome> robots;
  double wall_s = 0.0;
  bool all_settled = false;
  std::string stop_reason;       ///< settled | duration | signal | robot_failed | mothership_failed
  bool services_ok = true;       ///< the relay and Earth station (when started) exited 0
  bool mothership_down = false;  ///< the mission stopped while the mothership waited for its restart
  [[nodiscard]] bool ok() const;
};

/// The stats.json fields every robot must leave.
[[nodiscard]] const std::vector<std::string>& required_stats_fields();

/// @brief Runs @p mission. @p stop is polled (SIGINT/SIGTERM to the launcher). Writes DIR/mission.json. A
/// secured mission without dds.security.folder first gets a PKI in DIR/pki (RunOptions::pki_script with
/// every identity of security_identities(), its output in DIR/pki.log).
/// @throws std::runtime_error when the output folder cannot be written or a process cannot be started.
[[nodiscard]] MissionOutcome run_mission(const MissionOptions& mission, const RunOptions& run,
                                         const std::atomic<bool>& stop);

}  // namespace speleo::mission
