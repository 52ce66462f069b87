/// @file fuzz_sdf_world.cpp
/// @brief speleo::sim::load_sdf_world on an arbitrary .world file (models that are missing skipped, no
/// model path searched): a world, or io::ReadError.

#include "fuzz_support.hpp"
#include "speleo/io/read_error.hpp"
#include "speleo/sim/sdf_world.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = speleo::fuzz::write_scratch("input.world", data, size);
  speleo::sim::WorldLoadOptions options;
  options.skip_missing = true;
  options.default_model_path = false;
  try {
    (void)speleo::sim::load_sdf_world(path, options);
  } catch (const speleo::io::ReadError&) {
  }
  return 0;
}
