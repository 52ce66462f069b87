/// @file product_decoder.cpp
/// @brief Compact keyframes and map.sgmm summaries at the Earth station.

#include "speleo/relay/product_decoder.hpp"

#include <algorithm>
#include <cmath>

#include "speleo/gmm/compact_codec.hpp"
#include "speleo/wire/little_endian.hpp"

namespace speleo::relay {
namespace {

constexpr std::size_t kSgmpHeaderBytes = 16;

bool starts_with(std::span<const std::uint8_t> b, const char (&magic)[5]) {
  return b.size() >= 4 && std::equal(b.begin(), b.begin() + 4, magic);
}

ProductDecodeResult fail(std::string why) {
  return {std::nullopt, std::move(why)};
}

}  // namespace

ProductDecodeResult decode_map_summary(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < kSgmpHeaderBytes) return fail("map summary: shorter than the 16-byte header");
  if (!starts_with(bytes, "SGMP") || bytes[4] != 1 || bytes[5] != 0)
    return fail("map summary: bad magic, version or flags");
  const std::uint32_t blocks = wire::get_u32(bytes, 8);
  const std::uint32_t total = wire::get_u32(bytes, 12);
  std::vector<gmm::Gaussian> all;
  std::uint32_t support = 0;
  std::size_t at = kSgmpHeaderBytes;
  for (std::uint32_t b = 0; b < blocks; ++b) {
    const std::string where = "map summary: block " + std::to_string(b) + ": ";
    if (bytes.size() - at < 8) return fail(where + "truncated");
    const float weight = wire::get_f32(bytes, at);
    const std::uint32_t n = wire::get_u32(bytes, at + 4);
    at += 8;
    if (!std::isfinite(weight) || weight < 0.0f) return fail(where + "bad weight");
    if (n > bytes.size() - at) return fail(where + "length beyond the end");
    gmm::DecodeResult d = gmm::decode_compact(bytes.subspan(at, n));
    if (!d) return fail(where + d.error);
    support = d.value->mixture.support_size();
    for (gmm::Gaussian g : d.value->mixture.components()) {
      g.weight *= weight;
      all.push_back(g);
    }
    at += n;
  }
  if (at != bytes.size()) return fail("map summary: trailing bytes after the last block");
  if (all.size() != total) return fail("map summary: component count does not match the header");
  gmm::KeyframeGmm kf;
  kf.mixture = gmm::GaussianMixture(std::move(all), support);
  kf.mixture.normalise_weights();
  return {std::move(kf), {}};
}

ProductDecodeResult decode_gmm_product(DataClass c, std::span<const std::uint8_t> bytes) {
  if (c == DataClass::kMapSummary && starts_with(bytes, "SGMP")) return decode_map_summary(bytes);
  if (c != DataClass::kKeyframe && c != DataClass::kMapSummary)
    return fail(std::string(to_string(c)) + " is not a GMM product");
  gmm::DecodeResult d = gmm::decode_compact(bytes);
  if (!d) return fail(d.error);
  return {std::move(*d.value), {}};
}

}  // namespace speleo::relay
