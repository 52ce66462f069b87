/// @file fuzz_mission_options.cpp
/// @brief speleo::mission::load_mission on arbitrary YAML text: options whose robot and mothership configs
/// can be written, or io::ReadError naming the file.

#include <string>

#include "fuzz_support.hpp"
#include "speleo/io/read_error.hpp"
#include "speleo/mission/mission_options.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = speleo::fuzz::write_scratch("mission.yaml", data, size);
  try {
    const speleo::mission::MissionOptions m = speleo::mission::load_mission(path);
    for (std::size_t i = 0; i < m.robots.size(); ++i) (void)speleo::mission::robot_config_yaml(m, i);
  } catch (const speleo::io::ReadError& e) {
    if (e.file() != path) speleo::fuzz::fail(std::string("error names another file: ") + e.what());
  }
  return 0;
}
