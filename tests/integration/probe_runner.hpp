#pragma once
/// @file probe_runner.hpp
/// @brief Helpers the integration tests share: the probe's path and arguments, reading its reports and dumps.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "test_env.hpp"

namespace speleo::test {

/// One transport and the DDS domain a test runs it in (each test its own domain, so tests can run in
/// parallel without hearing each other).
struct DdsCase {
  std::string transport;  ///< "udp" or "shm"
  std::uint32_t domain_id = 0;
};

/// How gtest prints a case (otherwise it dumps the object's bytes into every test's listing).
inline void PrintTo(const DdsCase& c, std::ostream* out) {
  *out << c.transport << " in domain " << c.domain_id;
}

/// gtest parameter name: "udp" / "shm".
[[nodiscard]] inline std::string case_name(const DdsCase& c) {
  return c.transport;
}

[[nodiscard]] inline std::filesystem::path probe_path() {
  return binary_dir() / "tests" / "integration" / "speleo-dds-probe";
}

/// probe SUBCOMMAND --domain D --transport T, then @p extra.
[[nodiscard]] inline std::vector<std::string> probe_args(const std::string& subcommand, const DdsCase& c,
                                                         const std::vector<std::string>& extra) {
  std::vector<std::string> argv = {probe_path().string(),       subcommand,    "--domain",
                                   std::to_string(c.domain_id), "--transport", c.transport};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

/// The probe's JSON report (its last output line); a JSON null when it is not JSON.
[[nodiscard]] inline nlohmann::json parse_report(const std::string& line) {
  return nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
}

/// The lines of a keyframe dump (one JSON object per keyframe).
[[nodiscard]] inline std::vector<std::string> dump_lines(const std::filesystem::path& path) {
  std::vector<std::string> lines;
  std::string text = read_file(path);
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    const std::string line = text.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (!line.empty()) lines.push_back(line);
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return lines;
}

[[nodiscard]] inline std::int64_t unix_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace speleo::test
