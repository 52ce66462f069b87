/// @file fuzz_compact_codec.cpp
/// @brief speleo::gmm::decode_compact on arbitrary bytes: never crashes; what it accepts is a valid mixture
/// that encodes again to exactly encoded_size_bytes(K) bytes and decodes again.

#include "fuzz_support.hpp"
#include "speleo/gmm/compact_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace speleo::gmm;
  const DecodeResult r = decode_compact({data, size});
  if (!r.ok()) {
    if (r.error.empty()) speleo::fuzz::fail("refused without a reason");
    return 0;
  }
  if (size != encoded_size_bytes(r.value->mixture.size())) speleo::fuzz::fail("accepted a wrong length");
  const std::vector<std::uint8_t> again = encode_compact(*r.value);  // must not throw on a decoded mixture
  if (again.size() != size) speleo::fuzz::fail("re-encoding changed the length");
  if (!decode_compact(again).ok()) speleo::fuzz::fail("a re-encoded mixture does not decode");
  return 0;
}
