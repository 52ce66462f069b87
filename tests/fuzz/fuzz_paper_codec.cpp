/// @file fuzz_paper_codec.cpp
/// @brief speleo::gmm::decode_paper (the paper's 40 K + 28-byte form, also inside journal records) on
/// arbitrary bytes: never crashes; what it accepts encodes back to the same number of bytes and decodes.

#include "fuzz_support.hpp"
#include "speleo/gmm/wire_size.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace speleo::gmm;
  const DecodeResult r = decode_paper({data, size});
  if (!r.ok()) {
    if (r.error.empty()) speleo::fuzz::fail("refused without a reason");
    return 0;
  }
  const std::vector<std::uint8_t> again = encode_paper(*r.value);
  if (again.size() != size) speleo::fuzz::fail("re-encoding changed the length");
  if (!decode_paper(again).ok()) speleo::fuzz::fail("a re-encoded mixture does not decode");
  return 0;
}
