/// @file change_set_message_test.cpp
/// @brief Baseline change sets as IDL messages (idl/change_set_message.hpp) and their fusion
/// (baselines/change_set_fusion.hpp), without DDS: chunking against the bounds, reassembly back to the
/// input voxels (the oracle), refusal of missing / reordered / foreign chunks, and the fused value against
/// a naive clamped sum.

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "speleo/baselines/change_set_fusion.hpp"
#include "speleo/idl/change_set_message.hpp"

namespace speleo::test {
namespace {

using occupancy::KeyedLogOdds;
using occupancy::VoxelKey;

/// @p n distinct voxels in a 60 x 50 x 40 box around @p base, in key_less order, log-odds in [-2, 3.5].
std::vector<KeyedLogOdds> random_changes(std::size_t n, const VoxelKey& base, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> x(0, 59), y(0, 49), z(0, 39);
  std::uniform_real_distribution<float> v(-2.0f, 3.5f);
  std::map<std::array<int, 3>, float> cells;  // (z, y, x): key_less order
  while (cells.size() < n) cells[{z(rng), y(rng), x(rng)}] = v(rng);
  std::vector<KeyedLogOdds> out;
  for (const auto& [k, value] : cells) out.push_back({base + VoxelKey(k[2], k[1], k[0]), value});
  return out;
}

void expect_same(const std::vector<KeyedLogOdds>& a, const std::vector<KeyedLogOdds>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].key, b[i].key) << i;
    EXPECT_EQ(a[i].log_odds, b[i].log_odds) << i;
  }
}

TEST(OgChangeSetMessages, ChunksUnderTheBoundAndReassembleToTheInputExactly) {
  const std::vector<KeyedLogOdds> in = random_changes(15'500, VoxelKey(-130, 40, -7), 1);
  const auto msgs = idl::og_change_set_messages(3, 100, in, 0.1);
  ASSERT_EQ(msgs.size(), 3u);  // ceil(15500 / MAX_OG_CELLS = 7000)
  idl::ChangeSetAssembler as(0.1);
  std::vector<KeyedLogOdds> out;
  for (std::size_t i = 0; i < msgs.size(); ++i) {
    EXPECT_LE(msgs[i].cells().size(), speleo::MAX_OG_CELLS);
    EXPECT_EQ(msgs[i].sequence_number(), 100 + i);
    EXPECT_LT(speleo::OgChangeSet::getCdrSerializedSize(msgs[i]), 64'000u);
    const idl::ChunkOutcome o = as.accept(msgs[i]);
    ASSERT_TRUE(o.accepted) << o.error;
    EXPECT_EQ(o.set_complete, i + 1 == msgs.size());
    out.insert(out.end(), o.voxels.begin(), o.voxels.end());
  }
  expect_same(out, in);
  EXPECT_EQ(as.stats().sets_completed, 1u);
  EXPECT_EQ(as.stats().bytes, 8 * in.size() + 24 * msgs.size());
}

TEST(OctomapChangeSetMessages, ReassembleToTheInputValues) {
  const std::vector<KeyedLogOdds> in = random_changes(30'000, VoxelKey(-20, -10, 3), 2);
  std::size_t stream = 0;
  const auto msgs = idl::octomap_change_set_messages(4, 0, in, 0.05, &stream);
  ASSERT_GE(msgs.size(), 2u);
  std::size_t total = 0;
  for (const auto& m : msgs) {
    EXPECT_LE(m.data().size(), speleo::MAX_OCTOMAP_CHUNK_BYTES);
    total += m.data().size();
  }
  EXPECT_EQ(total, stream);
  idl::ChangeSetAssembler as(0.05);
  for (std::size_t i = 0; i + 1 < msgs.size(); ++i) {
    const idl::ChunkOutcome o = as.accept(msgs[i]);
    ASSERT_TRUE(o.accepted) << o.error;
    EXPECT_FALSE(o.set_complete);
    EXPECT_TRUE(o.voxels.empty());
  }
  const idl::ChunkOutcome last = as.accept(msgs.back());
  ASSERT_TRUE(last.accepted) << last.error;
  ASSERT_TRUE(last.set_complete);
  expect_same(last.voxels, in);
}

TEST(ChangeSetAssembler, AMissingChunkDropsItsSetAndTheNextSetIsTakenAgain) {
  const auto first = idl::og_change_set_messages(1, 0, random_changes(15'000, VoxelKey(0, 0, 0), 3), 0.1);
  ASSERT_EQ(first.size(), 3u);
  const auto second = idl::og_change_set_messages(1, 3, random_changes(10, VoxelKey(5, 5, 5), 4), 0.1);
  idl::ChangeSetAssembler as(0.1);
  EXPECT_TRUE(as.accept(first[0]).accepted);
  const idl::ChunkOutcome skipped = as.accept(first[2]);  // chunk 1 lost
  EXPECT_FALSE(skipped.accepted);
  EXPECT_NE(skipped.error.find("order"), std::string::npos) << skipped.error;
  const idl::ChunkOutcome next = as.accept(second[0]);
  EXPECT_TRUE(next.accepted && next.set_complete) << next.error;
  EXPECT_EQ(as.stats().sets_dropped, 1u);
  EXPECT_EQ(as.stats().sets_completed, 1u);
}

TEST(ChangeSetAssembler, RefusesAnotherResolutionAndIndicesOutsideTheWindow) {
  auto msgs = idl::og_change_set_messages(1, 0, random_changes(20, VoxelKey(0, 0, 0), 5), 0.1);
  idl::ChangeSetAssembler as(0.2);
  EXPECT_FALSE(as.accept(msgs[0]).accepted);
  idl::ChangeSetAssembler as2(0.1);
  msgs[0].cells()[3].index(msgs[0].size()[0] * msgs[0].size()[1] * msgs[0].size()[2]);
  const idl::ChunkOutcome o = as2.accept(msgs[0]);
  EXPECT_FALSE(o.accepted);
  EXPECT_FALSE(o.error.empty());
  speleo::OctomapChangeSet junk;
  junk.resolution(0.1f);
  junk.chunk_count(1);
  junk.data({'#', ' ', 'n', 'o'});
  EXPECT_FALSE(as2.accept(junk).accepted);
}

TEST(ChangeSetFusion, FusedValueIsTheClampedSumOfEachSourcesLatestValue) {
  const std::vector<KeyedLogOdds> a1 = random_changes(2000, VoxelKey(0, 0, 0), 6);
  const std::vector<KeyedLogOdds> a2 = random_changes(500, VoxelKey(0, 0, 0), 7);  // source 1, later
  const std::vector<KeyedLogOdds> b = random_changes(2000, VoxelKey(10, 0, 0), 8);
  baselines::ChangeSetFusion f;
  f.apply(1, a1);
  f.apply(1, a2);
  f.apply(2, b);
  std::map<std::array<int, 3>, std::map<int, float>> naive;  // voxel -> source -> latest
  for (const auto* set : {&a1, &a2}) {
    for (const auto& v : *set) naive[{v.key.x(), v.key.y(), v.key.z()}][1] = v.log_odds;
  }
  for (const auto& v : b) naive[{v.key.x(), v.key.y(), v.key.z()}][2] = v.log_odds;
  const baselines::FusionModel m = baselines::default_fusion_model();
  std::size_t occupied = 0;
  for (const auto& [k, by_source] : naive) {
    float sum = 0.0f;
    for (const auto& [s, v] : by_source) sum += v;
    const float expected = std::clamp(sum, m.clamp_min, m.clamp_max);
    EXPECT_FLOAT_EQ(f.fused(VoxelKey(k[0], k[1], k[2])), expected);
    occupied += expected >= m.occupied ? 1 : 0;
  }
  EXPECT_EQ(f.occupied().size(), occupied);
  EXPECT_EQ(f.fused_voxels().size(), naive.size());
  EXPECT_EQ(f.voxels_per_source().at(2), b.size());
}

}  // namespace
}  // namespace speleo::test
