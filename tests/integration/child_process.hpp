#pragma once
/// @file child_process.hpp
/// @brief A program started in the background with its output sent to a file, for tests that run several
/// processes at once (run_command() waits for one to finish).

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace speleo::test {

/// @brief A child process; killed (SIGKILL) and reaped by the destructor if still running.
class ChildProcess {
 public:
  /// Starts @p argv (no shell) with stdout and stderr appended to @p output.
  /// @throws std::runtime_error when fork fails.
  ChildProcess(const std::vector<std::string>& argv, const std::filesystem::path& output);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  [[nodiscard]] pid_t pid() const { return pid_; }
  /// Sends @p signal (no-op once the child was reaped).
  void send(int signal) const;
  /// Waits up to @p timeout for the child to exit; its exit code (128 + signal when killed), or nullopt.
  [[nodiscard]] std::optional<int> wait(std::chrono::milliseconds timeout);
  /// Everything the child wrote so far.
  [[nodiscard]] std::string output() const;
  /// The last non-empty line of the output (the probe's JSON report).
  [[nodiscard]] std::string last_line() const;

 private:
  pid_t pid_ = -1;
  std::optional<int> exit_code_;
  std::filesystem::path output_;
};

/// Waits until @p path exists or @p timeout passes (checked every 10 ms); returns whether it exists.
[[nodiscard]] bool wait_for_file(const std::filesystem::path& path, std::chrono::milliseconds timeout);

}  // namespace speleo::test
