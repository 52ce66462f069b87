#include "test_env.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace speleo::test {

std::filesystem::path data_dir() {
  if (const char* env = std::getenv("SPELEO_DATA_DIR"); env != nullptr && *env != '\0') return env;
  return SPELEO_DEFAULT_DATA_DIR;
}

std::optional<std::filesystem::path> data_file(const std::string& relative) {
  const auto p = data_dir() / relative;
  if (std::filesystem::exists(p)) return p;
  return std::nullopt;
}

std::string data_skip_message(const std::string& relative) {
  return "outside data '" + relative + "' not found under " + data_dir().string() +
         " (set SPELEO_DATA_DIR or the CMake cache variable SPELEO_DATA_DIR)";
}

std::filesystem::path binary_dir() {
  return SPELEO_BINARY_DIR;
}
std::filesystem::path source_dir() {
  return SPELEO_SOURCE_DIR;
}

ScratchDir::ScratchDir() {
  std::random_device rd;
  const auto base = std::filesystem::temp_directory_path();
  for (int attempt = 0; attempt < 100; ++attempt) {
    auto candidate = base / ("speleo-test-" + std::to_string(rd()));
    if (std::filesystem::create_directory(candidate)) {
      path_ = candidate;
      return;
    }
  }
  throw std::runtime_error("ScratchDir: could not create a temporary folder");
}

ScratchDir::~ScratchDir() {
  if (std::getenv("SPELEO_KEEP_SCRATCH") != nullptr) {  // for a post-mortem
    std::cerr << "kept scratch folder " << path_ << std::endl;
    return;
  }
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

CommandResult run_command(const std::vector<std::string>& argv, int timeout_s) {
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) throw std::runtime_error("run_command: pipe failed");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("run_command: fork failed");
  if (pid == 0) {
    dup2(pipe_fds[1], STDOUT_FILENO);
    dup2(pipe_fds[1], STDERR_FILENO);
    close(pipe_fds[0]);
    close(pipe_fds[1]);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execvp(args[0], args.data());
    _exit(127);
  }
  close(pipe_fds[1]);
  fcntl(pipe_fds[0], F_SETFL, O_NONBLOCK);
  CommandResult result;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
  int status = 0;
  bool exited = false;
  char buf[4096];
  while (!exited) {
    const ssize_t n = read(pipe_fds[0], buf, sizeof buf);
    if (n > 0) {
      result.output.append(buf, static_cast<std::size_t>(n));
      continue;
    }
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      result.output += "\n[run_command: killed after timeout]";
      close(pipe_fds[0]);
      result.exit_code = -9;
      return result;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  // The child has exited: everything it wrote is in the pipe now. Drain it (a grandchild that still
  // holds the pipe open must not keep us here, hence non-blocking reads until empty).
  for (ssize_t n; (n = read(pipe_fds[0], buf, sizeof buf)) > 0;)
    result.output.append(buf, static_cast<std::size_t>(n));
  close(pipe_fds[0]);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

void write_file(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
  if (!out) throw std::runtime_error("write_file: cannot write " + path.string());
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("read_file: cannot read " + path.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool poll_until(const std::function<bool()>& done, std::chrono::milliseconds timeout,
                std::chrono::milliseconds period) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(period);
  }
  return true;
}

}  // namespace speleo::test
