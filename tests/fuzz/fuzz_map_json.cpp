/// @file fuzz_map_json.cpp
/// @brief speleo::io::parse_map_json (speleo-gmm's MAP.json) on arbitrary text: a keyframe that prints and
/// parses back, or io::ReadError.

#include <string_view>

#include "fuzz_support.hpp"
#include "speleo/io/gmm_json.hpp"
#include "speleo/io/read_error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const speleo::gmm::KeyframeGmm kf = speleo::io::parse_map_json(text, "fuzz.json");
    const std::string again = speleo::io::to_map_json(kf);
    (void)speleo::io::parse_map_json(again, "fuzz-again.json");  // what was accepted must round-trip
  } catch (const speleo::io::ReadError&) {
  }
  return 0;
}
