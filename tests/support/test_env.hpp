#pragma once
/// @file test_env.hpp
/// @brief What tests need from their surroundings: outside data, scratch folders, running programs.

#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace speleo::test {

/// Folder of outside data: $SPELEO_DATA_DIR if set, else the CMake setting (../shared/data by default).
[[nodiscard]] std::filesystem::path data_dir();
/// A file under data_dir(), or nullopt when it is absent (callers GTEST_SKIP with data_skip_message()).
[[nodiscard]] std::optional<std::filesystem::path> data_file(const std::string& relative);
[[nodiscard]] std::string data_skip_message(const std::string& relative);

/// Build tree root and source tree root, as configured.
[[nodiscard]] std::filesystem::path binary_dir();
[[nodiscard]] std::filesystem::path source_dir();

/// A fresh empty folder, removed by the destructor.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

struct CommandResult {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr together
};
/// Runs a program (no shell) with arguments, capturing its output; kills it after @p timeout_s.
[[nodiscard]] CommandResult run_command(const std::vector<std::string>& argv, int timeout_s = 120);

/// Writes @p bytes to @p path (tests use it to make corrupt inputs).
void write_file(const std::filesystem::path& path, const std::string& bytes);
[[nodiscard]] std::string read_file(const std::filesystem::path& path);

/// Checks @p done every @p period until it holds (true) or @p timeout passes (false): for waiting on an
/// event that other threads or processes bring about, never for a fixed pause.
[[nodiscard]] bool poll_until(const std::function<bool()>& done, std::chrono::milliseconds timeout,
                              std::chrono::milliseconds period = std::chrono::milliseconds(20));

}  // namespace speleo::test

/// Skips the current test when the outside data file is absent; binds its path to @p var.
#define SPELEO_REQUIRE_DATA(var, relative)                                     \
  const auto var##_opt = ::speleo::test::data_file(relative);                  \
  if (!var##_opt) GTEST_SKIP() << ::speleo::test::data_skip_message(relative); \
  const std::filesystem::path var = *var##_opt
