/// @file make_corpus.cpp
/// @brief fuzz_make_corpus OUTPUT_DIR: writes the binary seed inputs of the fuzz targets (compact and paper
/// codec bytes, a depth PNG, a MAP.json, a journal, a robot's outbox) from small mixtures made here, one
/// folder per target. The text seeds (PCD, PLY, SDF, mission YAML, procedural specs) are written by hand in
/// corpus/. Run once when the encoders change; its output is what corpus/ holds.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "speleo/gmm/compact_codec.hpp"
#include "speleo/gmm/wire_size.hpp"
#include "speleo/idl/keyframe_message.hpp"
#include "speleo/io/gmm_json.hpp"
#include "speleo/io/png_depth.hpp"
#include "speleo/mothership/journal.hpp"
#include "speleo/robot_agent/keyframe_outbox.hpp"

namespace {

using speleo::gmm::Gaussian;
using speleo::gmm::GaussianMixture;
using speleo::gmm::KeyframeGmm;

KeyframeGmm mixture(int k, float spread) {
  std::vector<Gaussian> comps(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) {
    Gaussian& g = comps[static_cast<std::size_t>(i)];
    g.weight = 1.0f / static_cast<float>(k);
    g.mean = Eigen::Vector3f(spread * static_cast<float>(i), 0.5f * static_cast<float>(i % 3), 2.0f);
    Eigen::Matrix3f a = Eigen::Matrix3f::Identity() * (0.01f + 0.002f * static_cast<float>(i));
    a(0, 1) = a(1, 0) = 0.001f;
    g.cov = a;
  }
  KeyframeGmm kf{GaussianMixture(comps, static_cast<std::uint32_t>(100 * k)), {}};
  kf.sensor_pose = speleo::geometry::Pose::from_xyz_rpy(1.0, -2.0, 0.5, 0.1, -0.2, 0.3);
  return kf;
}

void write(const std::filesystem::path& p, const std::vector<std::uint8_t>& bytes) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_corpus OUTPUT_DIR\n");
    return 2;
  }
  const std::filesystem::path out = argv[1];
  const std::vector<KeyframeGmm> seeds = {mixture(1, 0.0f), mixture(3, 0.4f), mixture(8, 1.5f)};
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    const std::string n = "seed-k" + std::to_string(seeds[i].mixture.size());
    write(out / "compact_codec" / (n + ".sgmm"), speleo::gmm::encode_compact(seeds[i]));
    write(out / "paper_codec" / (n + ".bin"), speleo::gmm::encode_paper(seeds[i]));
    const std::string json = speleo::io::to_map_json(seeds[i]);
    write(out / "map_json" / (n + ".json"), std::vector<std::uint8_t>(json.begin(), json.end()));
  }
  speleo::sensors::DepthImage img;
  img.width = 6;
  img.height = 4;
  for (int i = 0; i < img.width * img.height; ++i)
    img.depth_m.push_back(i % 5 == 0 ? NAN : 0.5f + 0.25f * static_cast<float>(i));
  std::filesystem::create_directories(out / "png_depth");
  speleo::io::write_depth_png(out / "png_depth" / "seed-6x4.png", img, 1000.0);
  std::filesystem::create_directories(out / "journal");
  const std::filesystem::path journal = out / "journal" / "seed-3-records.sgj";
  std::filesystem::remove(journal);
  {
    speleo::mothership::Journal j(journal, false, [](const speleo::mothership::JournalRecord&) {});
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      speleo::mothership::JournalRecord r{static_cast<std::uint32_t>(i + 1), i, 1000 + i, 500, seeds[i]};
      std::string error;
      if (!j.append(r, error)) {
        std::fprintf(stderr, "journal: %s\n", error.c_str());
        return 1;
      }
    }
  }
  // Robot 1's outbox: three records, then a claimed number (the header's slot) past them.
  std::filesystem::create_directories(out / "outbox");
  const std::filesystem::path outbox = out / "outbox" / "seed-3-records-1-claim.sgo";
  std::filesystem::remove(outbox);
  {
    speleo::robot_agent::KeyframeOutbox box(outbox, 1, false);
    std::string error;
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      const speleo::Keyframe msg = speleo::idl::to_message(seeds[i], {1, i, 1000 + i}, {true, i == 2});
      if (!box.append(msg, error)) {
        std::fprintf(stderr, "outbox: %s\n", error.c_str());
        return 1;
      }
    }
    if (!box.claim(seeds.size(), error)) {
      std::fprintf(stderr, "outbox: %s\n", error.c_str());
      return 1;
    }
  }
  std::printf("%s\n", out.c_str());
  return 0;
}
