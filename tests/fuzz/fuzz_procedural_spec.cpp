/// @file fuzz_procedural_spec.cpp
/// @brief speleo::sim::parse_procedural_spec on arbitrary text: options that validate and whose to_spec()
/// parses back to the same spec, or io::ReadError.

#include <stdexcept>
#include <string>

#include "fuzz_support.hpp"
#include "speleo/io/read_error.hpp"
#include "speleo/sim/procedural_cave.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string spec(reinterpret_cast<const char*>(data), size);
  try {
    const speleo::sim::ProceduralCaveOptions o = speleo::sim::parse_procedural_spec(spec);
    try {
      o.validate();
    } catch (const std::invalid_argument& e) {
      speleo::fuzz::fail(std::string("parsed options do not validate: ") + e.what());
    }
    const std::string printed = o.to_spec();
    if (speleo::sim::parse_procedural_spec(printed).to_spec() != printed)
      speleo::fuzz::fail("to_spec does not round-trip");
  } catch (const speleo::io::ReadError&) {
  }
  return 0;
}
