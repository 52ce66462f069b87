#include "speleo/baselines/occupied_outputs.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "speleo/io/ply_writer.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::baselines {
namespace {

using Key = std::tuple<int, int, int>;  // (z, y, x): the packed keys' order

[[nodiscard]] std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

[[nodiscard]] std::filesystem::path fresh_dir(const std::string& name) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() /
                                  ("speleo_occupied_outputs_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

void append_rows(std::string& csv, const std::string& map, const std::vector<Key>& keys) {
  for (const auto& [z, y, x] : keys)
    csv += map + "," + std::to_string(x) + "," + std::to_string(y) + "," + std::to_string(z) + "\n";
}

// Three sources' voxels in a small cube with log-odds that are multiples of 0.25 (sums exact in float);
// the oracle sums them naively per voxel: occupied when the sum is >= 0 (the clamp bounds straddle 0).
TEST(OccupiedOutputs, FilesHoldTheNaivelyFusedAndPerSourceOccupiedVoxels) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> coord(-4, 4);
  std::uniform_int_distribution<int> quarter(-8, 14);  // -2 .. 3.5 in steps of 0.25
  ChangeSetFusion fusion;
  std::map<std::uint32_t, std::map<Key, float>> truth;
  for (const std::uint32_t source : {7u, 2u, 11u}) {
    std::vector<occupancy::KeyedLogOdds> voxels;
    for (int i = 0; i < 200; ++i) {
      const occupancy::VoxelKey k(coord(rng), coord(rng), coord(rng));
      const float v = 0.25f * static_cast<float>(quarter(rng));
      voxels.push_back({k, v});
      truth[source][{k.z(), k.y(), k.x()}] = v;  // the latest value per voxel wins
    }
    ASSERT_EQ(fusion.apply(source, voxels), voxels.size());
  }
  std::map<Key, float> sum;
  for (const auto& [source, values] : truth) {
    for (const auto& [k, v] : values) sum[k] += v;
  }
  std::vector<Key> fused;
  for (const auto& [k, v] : sum) {
    if (v >= 0.0f) fused.push_back(k);
  }
  ASSERT_GT(fused.size(), 10u);
  ASSERT_LT(fused.size(), sum.size());
  std::string csv = "map,x,y,z\n";
  append_rows(csv, "fused", fused);
  for (const auto& [source, values] : truth) {  // ascending source id
    std::vector<Key> own;
    for (const auto& [k, v] : values) {
      if (v >= 0.0f) own.push_back(k);
    }
    append_rows(csv, std::to_string(source), own);
  }
  const double resolution = 0.25;  // centres (k + 0.5) / 4 are exact in float
  sensors::PointCloud centres;
  for (const auto& [z, y, x] : fused)
    centres.emplace_back((x + 0.5f) * 0.25f, (y + 0.5f) * 0.25f, (z + 0.5f) * 0.25f);

  const std::filesystem::path dir = fresh_dir("fused");
  EXPECT_EQ(write_occupied_outputs(fusion, resolution, dir), fused.size());
  EXPECT_EQ(read_file(dir / "baseline_occupied_keys.csv"), csv);
  EXPECT_EQ(read_file(dir / "baseline_occupied.ply"), io::encode_ply(centres));
  std::filesystem::remove_all(dir);
}

TEST(OccupiedOutputs, AnEmptyFusionWritesAHeaderAndNoPoints) {
  const std::filesystem::path dir = fresh_dir("empty");
  std::ofstream(dir / "baseline_occupied_keys.csv") << "stale\nrows\n";
  EXPECT_EQ(write_occupied_outputs(ChangeSetFusion(), 0.1, dir), 0u);
  EXPECT_EQ(read_file(dir / "baseline_occupied_keys.csv"), "map,x,y,z\n");
  EXPECT_EQ(read_file(dir / "baseline_occupied.ply"), io::encode_ply({}));
  std::filesystem::remove_all(dir);
}

TEST(OccupiedOutputs, AMissingFolderIsAnErrorNamingTheFile) {
  const std::filesystem::path dir = fresh_dir("missing") / "absent";
  try {
    (void)write_occupied_outputs(ChangeSetFusion(), 0.1, dir);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("baseline_occupied"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir));
  std::filesystem::remove_all(dir.parent_path());
}

/// read_occupied_keys gives back what write_occupied_outputs wrote (the fusion's own sets are the oracle),
/// and refuses a row that is not map,x,y,z naming the file and the row.
TEST(OccupiedOutputs, TheKeysFileReadsBackAsTheFusionsSets) {
  const std::filesystem::path dir = fresh_dir("read_back");
  ChangeSetFusion fusion;
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> coord(-40, 40);
  for (std::uint32_t source : {1u, 2u, 7u}) {
    std::vector<occupancy::KeyedLogOdds> voxels;
    for (int i = 0; i < 300; ++i)
      voxels.push_back({occupancy::VoxelKey(coord(rng), coord(rng), coord(rng)), i % 3 == 0 ? -0.4f : 0.85f});
    (void)fusion.apply(source, voxels);
  }
  (void)write_occupied_outputs(fusion, 0.1, dir);
  const OccupiedKeys back = read_occupied_keys(dir / "baseline_occupied_keys.csv");
  EXPECT_EQ(back.fused.keys, fusion.occupied().keys);
  ASSERT_EQ(back.by_source.size(), 3u);
  for (std::uint32_t source : {1u, 2u, 7u})
    EXPECT_EQ(back.by_source.at(source).keys, fusion.occupied_of(source).keys) << "source " << source;

  std::ofstream(dir / "bad.csv") << "map,x,y,z\nfused,1,2,3\nrobot,1,2,3\n";
  try {
    (void)read_occupied_keys(dir / "bad.csv");
    FAIL() << "no error";
  } catch (const io::ReadError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv: row 3"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace speleo::baselines
