/// @file map_codec.cpp
/// @brief map.sgmm blocks of compact keyframes (see map_codec.hpp).

#include "speleo/mothership/map_codec.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <numeric>
#include <stdexcept>

#include "speleo/gmm/compact_codec.hpp"
#include "speleo/wire/little_endian.hpp"

namespace speleo::mothership {
namespace {

constexpr std::array<std::uint8_t, 4> kMagic = {'S', 'G', 'M', 'P'};
constexpr std::size_t kHeaderBytes = 16;

using wire::load_u32;
using wire::put_u32;

[[nodiscard]] std::uint64_t coarse_key(const Eigen::Vector3f& m) {
  const auto c = [](float v) {
    return static_cast<std::uint64_t>(std::clamp<std::int64_t>(
        static_cast<std::int64_t>(std::floor(v / 4.0f)) + (1 << 20), 0, (1 << 21) - 1));
  };
  return (c(m.z()) << 42) | (c(m.y()) << 21) | c(m.x());
}

}  // namespace

std::vector<std::uint8_t> encode_map_sgmm(const gmm::GaussianMixture& map) {
  const std::vector<gmm::Gaussian>& all = map.components();
  std::vector<std::uint32_t> order(all.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return coarse_key(all[a].mean) < coarse_key(all[b].mean);
  });
  const std::size_t blocks = (all.size() + kMapBlockComponents - 1) / kMapBlockComponents;
  std::vector<std::uint8_t> out(kMagic.begin(), kMagic.end());
  out.push_back(1);
  out.push_back(0);
  out.push_back(0);
  out.push_back(0);
  put_u32(out, static_cast<std::uint32_t>(blocks));
  put_u32(out, static_cast<std::uint32_t>(all.size()));
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::size_t begin = b * kMapBlockComponents;
    const std::size_t end = std::min(all.size(), begin + kMapBlockComponents);
    std::vector<gmm::Gaussian> part;
    double weight = 0.0;
    for (std::size_t i = begin; i < end; ++i) {
      part.push_back(all[order[i]]);
      weight += all[order[i]].weight;
    }
    const std::uint32_t support = map.support_size();
    const gmm::KeyframeGmm block{gmm::GaussianMixture(std::move(part), support), geometry::Pose()};
    const std::vector<std::uint8_t> bytes = gmm::encode_compact(block);
    put_u32(out, std::bit_cast<std::uint32_t>(static_cast<float>(weight)));
    put_u32(out, static_cast<std::uint32_t>(bytes.size()));
    out.insert(out.end(), bytes.begin(), bytes.end());
  }
  return out;
}

MapDecodeResult decode_map_sgmm(std::span<const std::uint8_t> bytes) {
  MapDecodeResult r;
  if (bytes.size() < kHeaderBytes) {
    r.error = "shorter than the 16-byte header";
    return r;
  }
  if (std::memcmp(bytes.data(), kMagic.data(), 4) != 0 || bytes[4] != 1 || bytes[5] != 0) {
    r.error = "bad magic, version or flags";
    return r;
  }
  const std::uint32_t blocks = load_u32(bytes.data() + 8);
  const std::uint32_t total = load_u32(bytes.data() + 12);
  std::vector<gmm::Gaussian> all;
  std::uint32_t support = 0;
  std::size_t at = kHeaderBytes;
  for (std::uint32_t b = 0; b < blocks; ++b) {
    if (bytes.size() - at < 8) {
      r.error = "block " + std::to_string(b) + ": truncated";
      return r;
    }
    const float weight = std::bit_cast<float>(load_u32(bytes.data() + at));
    const std::uint32_t n = load_u32(bytes.data() + at + 4);
    at += 8;
    if (!std::isfinite(weight) || weight < 0.0f || n > bytes.size() - at) {
      r.error = "block " + std::to_string(b) + ": bad weight or length";
      return r;
    }
    gmm::DecodeResult d = gmm::decode_compact(bytes.subspan(at, n));
    if (!d) {
      r.error = "block " + std::to_string(b) + ": " + d.error;
      return r;
    }
    support = d.value->mixture.support_size();
    for (gmm::Gaussian g : d.value->mixture.components()) {
      g.weight *= weight;
      all.push_back(g);
    }
    at += n;
  }
  if (at != bytes.size() || all.size() != total) {
    r.error = "length or component count does not match the header";
    return r;
  }
  gmm::GaussianMixture mix(std::move(all), support);
  mix.normalise_weights();
  r.value = std::move(mix);
  return r;
}

}  // namespace speleo::mothership
