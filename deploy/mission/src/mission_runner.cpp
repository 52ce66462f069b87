/// @file mission_runner.cpp
/// @brief Robot processes: fork/exec with logs, polled status files, SIGTERM -> wait -> SIGKILL.

#include "speleo/mission/mission_runner.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

#include "speleo/mission/host_configs.hpp"

namespace speleo::mission {
namespace {

using Clock = std::chrono::steady_clock;

[[nodiscard]] std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const std::filesystem::path& p, const std::string& text) {
  const std::filesystem::path tmp = p.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out) throw std::runtime_error(tmp.string() + ": cannot write");
  }
  std::filesystem::rename(tmp, p);
}

/// One started process.
struct Child {
  pid_t pid = -1;
  std::optional<int> exit_code;

  void poll() {
    if (exit_code || pid <= 0) return;
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid)
      exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
};

/// @p on_launcher_death: the signal the child gets when the launcher dies without stopping it (killed: a
/// SIGKILL'd launcher would otherwise leave its robots and mothership running on their DDS domain).
[[nodiscard]] Child start(const std::vector<std::string>& argv, const std::filesystem::path& log,
                          int on_launcher_death = SIGTERM, bool append_log = false) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  Child c;
  const pid_t launcher = getpid();
  c.pid = fork();
  if (c.pid < 0) throw std::runtime_error("fork failed for " + argv[0]);
  if (c.pid == 0) {
    prctl(PR_SET_PDEATHSIG, on_launcher_death);  // kept across execv (and ip netns exec's own exec)
    if (getppid() != launcher) _exit(127);       // the launcher died before the line above
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | (append_log ? O_APPEND : O_TRUNC), 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);  // the launcher blocks its stop signals; the robot must not
    execv(args[0], args.data());
    _exit(127);
  }
  return c;
}

/// @p argv run in the network namespace of @p role's host when the mission names one (`ip netns exec`
/// execs the command itself, so the pid and its signals are the process's).
[[nodiscard]] std::vector<std::string> in_host(const MissionOptions& m, const std::string& role,
                                               std::vector<std::string> argv) {
  const auto it = m.hosts.find(role);
  if (it == m.hosts.end() || it->second.netns.empty()) return argv;
  std::string ip;
  for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"}) {
    if (access(p, X_OK) == 0) {
      ip = p;
      break;
    }
  }
  if (ip.empty()) throw std::runtime_error("hosts." + role + ".netns: no ip command (iproute2) found");
  argv.insert(argv.begin(), {ip, "netns", "exec", it->second.netns});
  return argv;
}

/// fast-discovery-server (Fast DDS's discovery server, run directly: killing the `fastdds discovery` wrapper
/// leaves its child running) on dds.discovery.server, in the `discovery` host's namespace, with @p xml (what
/// `speleo-mission configs` writes for the discovery host: the mission's lease; the CLI's address, port and
/// id take precedence over the file's).
[[nodiscard]] std::vector<std::string> discovery_server_argv(const MissionOptions& m,
                                                             const std::filesystem::path& xml) {
  const std::string& server = *m.network.discovery_server;
  const std::size_t colon = server.rfind(':');
  std::string exe = "/usr/bin/fast-discovery-server";
  if (access(exe.c_str(), X_OK) != 0)
    throw std::runtime_error("hosts.discovery: " + exe + " not found (Debian package fastdds-tools)");
  return in_host(m, "discovery",
                 {exe, "-i", std::to_string(m.network.discovery_server_id), "-l", server.substr(0, colon),
                  "-p", server.substr(colon + 1), "-x", xml.string()});
}

/// Makes the mission's PKI in @p folder with @p script (every identity the mission needs); waits for it.
void make_pki(const MissionOptions& m, const std::filesystem::path& script,
              const std::filesystem::path& folder, const std::filesystem::path& log) {
  if (script.empty() || access(script.c_str(), X_OK) != 0)
    throw std::runtime_error("dds.security: no folder given and the PKI script " + script.string() +
                             " is not executable");
  std::vector<std::string> argv = {script.string(), folder.string()};
  const std::vector<std::string> ids = security_identities(m);
  argv.insert(argv.end(), ids.begin(), ids.end());
  Child c = start(argv, log);
  int status = 0;
  waitpid(c.pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("dds.security: " + script.string() + " failed (see " + log.string() + ")");
}

[[nodiscard]] bool robot_settled(const std::filesystem::path& dir) {
  const nlohmann::json j = nlohmann::json::parse(read_text(dir / "status.json"), nullptr, false);
  return j.is_object() && j.value("state", "") == "settled";
}

/// One robot's or the mothership's process over the mission: its current child, and the deaths it was
/// restarted after.
struct ManagedProcess {
  Child child;
  bool started = false;
  std::optional<Clock::time_point> restart_at;  ///< dead, to be started again then (RestartPolicy)
  std::vector<int> earlier_exit_codes;          ///< of the deaths it was restarted after
};

/// Sends @p signal to @p c when it was started and still runs.
void signal_child(Child& c, int signal) {
  c.poll();
  if (c.pid > 0 && !c.exit_code) kill(c.pid, signal);
}

/// Waits for @p c (when started) to exit until @p deadline, then SIGKILLs and reaps it (exit 128 + 9).
/// Returns whether it had to be killed.
[[nodiscard]] bool reap_child(Child& c, Clock::time_point deadline) {
  if (c.pid <= 0) return false;
  for (c.poll(); !c.exit_code && Clock::now() < deadline; c.poll())
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (c.exit_code) return false;
  kill(c.pid, SIGKILL);
  int status = 0;
  waitpid(c.pid, &status, 0);
  c.exit_code = 128 + SIGKILL;
  return true;
}

/// Before a restart of @p p: a line in its @p log saying which and after what.
void note_restart(const std::filesystem::path& log, const ManagedProcess& p) {
  std::ofstream(log, std::ios::app) << "--- speleo-mission: restart " << p.earlier_exit_codes.size()
                                    << " after exit " << p.earlier_exit_codes.back() << " ---" << std::endl;
}

/// Starts robot @p i of @p m (a restart: its log appended to, after a line saying so).
void start_robot(const MissionOptions& m, const RunOptions& run, std::size_t i,
                 const std::filesystem::path& dir, ManagedProcess& p) {
  const bool restart = p.started;
  if (restart) note_restart(dir / "robot.log", p);
  p.child = start(in_host(m, "robot" + std::to_string(m.robots[i].id),
                          {run.robot_executable.string(), "--config", (dir / "robot.yaml").string(),
                           "--output", dir.string()}),
                  dir / "robot.log", SIGTERM, restart);
  p.started = true;
  p.restart_at.reset();
}

/// Starts the mothership on @p dir (a restart: its log appended to; it replays its journal there).
void start_mothership(const MissionOptions& m, const RunOptions& run, const std::filesystem::path& dir,
                      ManagedProcess& p) {
  const bool restart = p.started;
  if (restart) note_restart(dir / "mothership.log", p);
  p.child =
      start(in_host(m, "mothership",
                    {run.mothership_executable.string(), "--config", (dir / "mothership.yaml").string()}),
            dir / "mothership.log", SIGTERM, restart);
  p.started = true;
  p.restart_at.reset();
}

/// @p who ("robot 2", "mothership") has exited before the stop: schedules its restart when @p policy allows
/// one more, telling @p out. false: the mission must stop.
[[nodiscard]] bool schedule_restart(const std::string& who, const RestartPolicy& policy, double now_s,
                                    ManagedProcess& p, std::ostream& out) {
  const int code = *p.child.exit_code;
  if (!policy.on_failure || p.earlier_exit_codes.size() >= policy.max_restarts) {
    out << "  " << who << " exited " << code << " at " << now_s << " s"
        << (policy.on_failure ? " after " + std::to_string(p.earlier_exit_codes.size()) + " restarts" : "")
        << std::endl;
    return false;
  }
  p.earlier_exit_codes.push_back(code);
  p.restart_at = Clock::now() +
                 std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(policy.delay_s));
  out << "  " << who << " exited " << code << " at " << now_s << " s; restart " << p.earlier_exit_codes.size()
      << " of " << policy.max_restarts << " in " << policy.delay_s << " s" << std::endl;
  return true;
}

/// Polls the mothership (when the mission has one): restarts it when due, schedules a restart when it died.
/// false: it died and its policy allows no restart (the mission must stop).
[[nodiscard]] bool watch_mothership(const MissionOptions& m, const RunOptions& run,
                                    const std::filesystem::path& dir, ManagedProcess& p, double now_s,
                                    std::ostream& out) {
  if (!p.started) return true;
  if (p.restart_at && Clock::now() >= *p.restart_at) {
    start_mothership(m, run, dir, p);
    out << "  mothership restarted (pid " << p.child.pid << ") at " << now_s << " s" << std::endl;
  }
  p.child.poll();
  if (!p.child.exit_code || p.restart_at) return true;
  return schedule_restart("mothership", m.mothership.restart, now_s, p, out);
}

}  // namespace

const std::vector<std::string>& required_stats_fields() {
  static const std::vector<std::string> fields = {"keyframes_published",     "bytes_published",
                                                  "peer_keyframes_received", "peer_keyframes_applied",
                                                  "sequence_gaps",           "deadline_misses"};
  return fields;
}

bool MissionOutcome::ok() const {
  for (const RobotOutcome& r : robots) {
    if (!r.problem.empty()) return false;
  }
  return !robots.empty() && services_ok && !mothership_down && stop_reason != "mothership_failed";
}

MissionOutcome run_mission(const MissionOptions& mission_in, const RunOptions& run,
                           const std::atomic<bool>& stop) {
  std::ostream& out = run.log != nullptr ? *run.log : std::cout;
  MissionOptions mission = mission_in;
  if (run.domain_id) mission.domain_id = *run.domain_id;
  if (run.transport) mission.transport = *run.transport;
  if (run.record_own_only) mission.record_own_only = *run.record_own_only;
  const double duration_s = run.duration_s.value_or(mission.duration_s);

  const std::filesystem::path robots_dir = run.output_dir / "robots";
  std::filesystem::create_directories(robots_dir);
  if (mission.security.enabled && mission.security.folder.empty()) {
    mission.security.folder = std::filesystem::absolute(run.output_dir / "pki").lexically_normal();
    make_pki(mission, run.pki_script, mission.security.folder, run.output_dir / "pki.log");
    std::cout << "  DDS Security: PKI made in " << mission.security.folder.string() << std::endl;
  }
  std::vector<std::filesystem::path> dirs;
  for (std::size_t i = 0; i < mission.robots.size(); ++i) {
    const std::filesystem::path dir = robots_dir / std::to_string(mission.robots[i].id);
    std::filesystem::create_directories(dir);
    std::filesystem::remove(dir / "status.json");
    std::filesystem::remove(dir / "stats.json");
    write_text(dir / "robot.yaml", robot_config_yaml(mission, i));
    dirs.push_back(dir);
  }

  MissionOutcome outcome;
  // The discovery server of a multi-host mission: started first, stopped last.
  Child discovery;
  if (mission.hosts.count("discovery")) {
    const std::filesystem::path xml = std::filesystem::absolute(run.output_dir / "discovery_server.xml");
    write_text(xml, discovery_server_xml(mission));
    discovery = start(discovery_server_argv(mission, xml), run.output_dir / "discovery.log", SIGINT);
    out << "  discovery server started (pid " << discovery.pid << ") on " << *mission.network.discovery_server
        << std::endl;
  }
  // The mothership (issue 5): started before the robots, stopped after them (SIGTERM: a final export).
  ManagedProcess mothership_proc;
  const std::filesystem::path mothership_dir = run.output_dir / "mothership";
  if (mission.mothership.enabled) {
    std::filesystem::create_directories(mothership_dir);
    write_text(mothership_dir / "mothership.yaml",
               mothership_config_yaml(mission, std::filesystem::absolute(mothership_dir)));
    start_mothership(mission, run, mothership_dir, mothership_proc);
    out << "  mothership started (pid " << mothership_proc.child.pid << "), exports in "
        << mothership_dir.string() << std::endl;
  }
  // The relay chain and the Earth station (issue 6): started first, on one mission clock, stopped last.
  std::vector<std::pair<std::string, Child>> services;
  if (mission.relay) {
    const auto epoch = std::chrono::duration_cast<std::chrono::nanoseconds>(
                           std::chrono::system_clock::now().time_since_epoch())
                           .count();
    // Secured: the relay reads dds.security from its copy of the mission file, with the PKI's absolute path.
    std::filesystem::path relay_file = mission.file;
    if (mission.security.enabled) {
      relay_file = run.output_dir / "relay-mission.yaml";
      write_text(relay_file, relay_mission_yaml(mission));
    }
    for (const std::string role : {"earth", "run"}) {
      const std::string name = role == "run" ? "relay" : "earth";
      std::vector<std::string> argv = {
          run.relay_executable.string(),     role,          relay_file.string(),   "--output",
          run.output_dir.string(),           "--epoch-ns",  std::to_string(epoch), "--domain",
          std::to_string(mission.domain_id), "--transport", mission.transport};
      const std::vector<std::string> net = relay_network_args(mission, name);
      argv.insert(argv.end(), net.begin(), net.end());
      services.emplace_back(name, start(in_host(mission, name, argv), run.output_dir / (name + ".log")));
      out << "  " << name << " started (pid " << services.back().second.pid << ")" << std::endl;
    }
  }
  std::vector<ManagedProcess> procs(mission.robots.size());
  const auto t0 = Clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  out << "mission " << mission.name << ": " << mission.robots.size() << " robots, domain "
      << mission.domain_id << ", " << mission.transport << ", at most " << duration_s << " s" << std::endl;
  while (true) {
    for (std::size_t i = 0; i < procs.size(); ++i) {
      ManagedProcess& p = procs[i];
      const bool due = p.started ? p.restart_at && Clock::now() >= *p.restart_at
                                 : elapsed() >= mission.robots[i].start_delay_s;
      if (due) {
        start_robot(mission, run, i, dirs[i], p);
        out << "  robot " << mission.robots[i].id
            << (p.earlier_exit_codes.empty() ? " started" : " restarted") << " (pid " << p.child.pid
            << ") at " << elapsed() << " s" << std::endl;
      }
      p.child.poll();
    }
    bool failed = false, settled = true;
    for (std::size_t i = 0; i < procs.size(); ++i) {
      ManagedProcess& p = procs[i];
      // A robot only exits when told to: a death is a failure, unless its restart policy starts it again.
      if (p.child.exit_code && !p.restart_at) {
        const MissionRobot& r = mission.robots[i];
        if (schedule_restart("robot " + std::to_string(r.id), r.restart, elapsed(), p, out)) {
          std::filesystem::remove(dirs[i] / "status.json");  // the dead run's state is not the new one's
        } else {
          failed = true;
        }
      }
      if (!p.started || p.restart_at || !robot_settled(dirs[i])) settled = false;
    }
    if (failed) {
      outcome.stop_reason = "robot_failed";
      break;
    }
    if (!watch_mothership(mission, run, mothership_dir, mothership_proc, elapsed(), out)) {
      outcome.stop_reason = "mothership_failed";
      break;
    }
    if (mothership_proc.restart_at) settled = false;  // down, to be started again: nothing is settled
    if (settled && mission.stop_when_settled) {
      outcome.stop_reason = "settled";
      break;
    }
    if (elapsed() >= duration_s) {
      outcome.stop_reason = "duration";
      break;
    }
    if (stop) {
      outcome.stop_reason = "signal";
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the polling period
  }
  outcome.all_settled = true;
  std::vector<Child> children;
  std::vector<bool> started;
  for (std::size_t i = 0; i < procs.size(); ++i) {
    if (!procs[i].started || procs[i].restart_at || !robot_settled(dirs[i])) outcome.all_settled = false;
    children.push_back(procs[i].child);
    started.push_back(procs[i].started);
  }

  // Stop: SIGTERM to all robots, then wait for each up to stop_timeout_s, then SIGKILL; then the relay chain,
  // the mothership (a final export) and the discovery server.
  for (Child& c : children) signal_child(c, SIGTERM);
  const auto stop_deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(mission.stop_timeout_s));
  std::vector<bool> killed(children.size(), false);
  for (std::size_t i = 0; i < children.size(); ++i) killed[i] = reap_child(children[i], stop_deadline);
  for (auto& [name, c] : services) signal_child(c, SIGTERM);
  for (auto& [name, c] : services) (void)reap_child(c, stop_deadline + std::chrono::seconds(5));
  // Stopped while the mothership waited for its restart: it made no final export.
  outcome.mothership_down = mothership_proc.restart_at.has_value();
  if (outcome.mothership_down) out << "  mothership down at the stop (its restart was pending)" << std::endl;
  Child& mothership = mothership_proc.child;
  if (mothership.pid > 0) {
    signal_child(mothership, SIGTERM);
    (void)reap_child(mothership,
                     Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(mission.stop_timeout_s + 20.0)));
    if (*mothership.exit_code != 0)
      out << "  mothership exited " << *mothership.exit_code << " (see mothership/mothership.log)"
          << std::endl;
  }
  signal_child(discovery, SIGINT);  // it shuts down on SIGINT, ignores SIGTERM
  (void)reap_child(discovery, Clock::now() + std::chrono::seconds(5));
  outcome.wall_s = elapsed();

  nlohmann::json report = {{"mission", mission.name},
                           {"file", mission.file.string()},
                           {"domain_id", mission.domain_id},
                           {"transport", mission.transport},
                           {"security", mission.security.enabled},
                           {"stop_reason", outcome.stop_reason},
                           {"all_settled", outcome.all_settled},
                           {"wall_s", outcome.wall_s},
                           {"robots", nlohmann::json::array()}};
  for (std::size_t i = 0; i < children.size(); ++i) {
    RobotOutcome r;
    r.id = mission.robots[i].id;
    r.exit_code = children[i].exit_code.value_or(-1);
    r.killed = killed[i];
    r.restarts = static_cast<std::uint32_t>(procs[i].earlier_exit_codes.size());
    r.settled = started[i] && robot_settled(dirs[i]);
    const nlohmann::json stats = nlohmann::json::parse(read_text(dirs[i] / "stats.json"), nullptr, false);
    r.stats_ok = stats.is_object();
    std::string missing;
    for (const std::string& f : required_stats_fields()) {
      if (!r.stats_ok || !stats.contains(f)) missing += (missing.empty() ? "" : ", ") + f;
    }
    if (!started[i]) {
      r.problem = "never started";
    } else if (!r.stats_ok) {
      r.problem = "no readable stats.json";
    } else if (!missing.empty()) {
      r.problem = "stats.json lacks " + missing;
      r.stats_ok = false;
    } else if (r.killed) {
      r.problem = "did not stop within " + std::to_string(mission.stop_timeout_s) + " s of SIGTERM (killed)";
    } else if (r.exit_code != 0) {
      r.problem =
          "exit code " + std::to_string(r.exit_code) + " (see " + (dirs[i] / "robot.log").string() + ")";
    }
    nlohmann::json jr = {{"id", r.id},
                         {"exit_code", r.exit_code},
                         {"settled", r.settled},
                         {"killed", r.killed},
                         {"problem", r.problem},
                         {"dir", dirs[i].string()},
                         {"restarts", r.restarts},
                         {"earlier_exit_codes", procs[i].earlier_exit_codes}};
    if (r.stats_ok) {
      for (const std::string& f : required_stats_fields()) jr[f] = stats[f];
      if (stats.contains("cpu")) jr["cpu_share"] = stats["cpu"].value("input_share", 0.0);
    }
    report["robots"].push_back(jr);
    outcome.robots.push_back(r);
  }
  if (mothership_proc.started) {
    report["mothership"] = {{"exit_code", mothership.exit_code.value_or(-1)},
                            {"restarts", mothership_proc.earlier_exit_codes.size()},
                            {"earlier_exit_codes", mothership_proc.earlier_exit_codes},
                            {"down_at_stop", outcome.mothership_down},
                            {"log", (mothership_dir / "mothership.log").string()}};
  }
  for (const auto& [name, c] : services) {
    report["services"].push_back({{"name", name},
                                  {"exit_code", c.exit_code.value_or(-1)},
                                  {"log", (run.output_dir / (name + ".log")).string()}});
    if (c.exit_code.value_or(-1) != 0) outcome.services_ok = false;
  }
  write_text(run.output_dir / "mission.json", report.dump(2) + "\n");
  return outcome;
}

}  // namespace speleo::mission
