#pragma once
/// @file machine_info.hpp
/// @brief What a benchmark result must say about where it was measured.

#include <string>

namespace speleo::bench {

/// CPU model (from /proc/cpuinfo), core count, compiler and build type, date (UTC, ISO 8601).
struct MachineInfo {
  std::string cpu;
  unsigned cores = 0;
  std::string compiler;
  std::string date_utc;
};

[[nodiscard]] MachineInfo machine_info();

}  // namespace speleo::bench
