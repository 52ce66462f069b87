/// @file fuzz_cloud_pcd.cpp
/// @brief speleo::io::read_cloud on an arbitrary .pcd file (through PCL): an organised cloud whose size
/// matches width x height, or io::ReadError.

#include "fuzz_support.hpp"
#include "speleo/io/cloud_reader.hpp"
#include "speleo/io/read_error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = speleo::fuzz::write_scratch("input.pcd", data, size);
  try {
    const speleo::sensors::OrganisedCloud c = speleo::io::read_cloud(path);
    if (c.width <= 0 || c.height <= 0 ||
        c.points.size() != static_cast<std::size_t>(c.width) * static_cast<std::size_t>(c.height))
      speleo::fuzz::fail("cloud size does not match width x height");
  } catch (const speleo::io::ReadError&) {
  }
  return 0;
}
