/// @file explore_options.cpp
/// @brief The explore input's fields, one by one.

#include "speleo/robot_agent/explore_options.hpp"

#include <cmath>

#include "speleo/io/yaml_fields.hpp"
#include "speleo/sim/procedural_cave.hpp"

namespace speleo::robot_agent {

ExploreInputOptions read_explore_input(const io::yaml::Fields& input, const std::filesystem::path& base) {
  input.only({"kind", "world", "skip_missing", "start", "rate_hz", "camera_pitch", "duration_s", "time_scale",
              "coverage_log"});
  ExploreInputOptions o;
  o.world = input.text("world", o.world);
  if (!sim::is_procedural_spec(o.world)) {
    const std::filesystem::path p(o.world);
    o.world = (p.is_absolute() ? p : base / p).string();
  }
  o.skip_missing = input.boolean("skip_missing", o.skip_missing);
  const std::vector<double> s = input.numbers("start", 4, 4);
  if (std::abs(s[3]) > 2.0 * M_PI) input.fail("start", "yaw is radians within [-2 pi, 2 pi]");
  for (std::size_t i = 0; i < 4; ++i) o.start[i] = s[i];
  o.rate_hz = input.number("rate_hz", o.rate_hz, 0.1, 100.0);
  o.camera_pitch = input.number("camera_pitch", o.camera_pitch, -1.5707, 1.5707);
  o.duration_s = input.number("duration_s", o.duration_s, 0.1, 86400.0);
  o.time_scale = input.number("time_scale", o.time_scale, 0.01, 10.0);
  if (input.has("coverage_log")) o.coverage_log = explore::read_coverage_log(input.child("coverage_log"));
  return o;
}

}  // namespace speleo::robot_agent
