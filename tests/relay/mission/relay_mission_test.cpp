/// @file relay_mission_test.cpp
/// @brief The whole chain end to end: `speleo-mission run deploy/missions/two-robot-cave-relay.yaml` (two
/// robots, the mothership, speleo-relay run and its Earth station on a mission clock 10x real time, UDP
/// loopback, domain 105), then, from the files the processes left:
///
/// - the Earth map equals the mothership's for everything the link delivered: every keyframe product at
///   Earth decodes to the mothership's journaled keyframe (the same robot and sequence number) as its compact
///   form carries it, and every map summary at Earth decodes to the mothership's map after as many keyframes
///   as the summary says, rebuilt here by replaying the mothership's journal into a GlobalMap with the
///   mothership's own reduction options (the last one against the exported map.json when it is the final
///   map);
/// - every byte is accounted for: per hop offered = delivered + queued + dropped; in total offered = the last
///   hop's delivered + queued + in transit between hops + dropped; each dropped byte has a reason; what Earth
///   received plus what was still in flight to it = the last hop's delivered.

#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "speleo/gmm/compact_codec.hpp"
#include "speleo/io/gmm_json.hpp"
#include "speleo/mothership/global_map.hpp"
#include "speleo/mothership/journal.hpp"
#include "speleo/mothership/map_codec.hpp"
#include "speleo/mothership/mothership_options.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

using nlohmann::json;

std::filesystem::path mission_bin() {
  return binary_dir() / "deploy" / "mission" / "speleo-mission";
}

json read_json(const std::filesystem::path& p) {
  return json::parse(read_file(p));
}

std::uint64_t u64(const json& j, const char* key) {
  return j.at(key).get<std::uint64_t>();
}

/// Component by component, in order: weights, means and covariances equal to float precision.
void expect_same_mixture(const gmm::GaussianMixture& got, const gmm::GaussianMixture& want,
                         const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (std::size_t i = 0; i < want.size(); ++i) {
    const gmm::Gaussian& g = got.components()[i];
    const gmm::Gaussian& w = want.components()[i];
    ASSERT_NEAR(g.weight, w.weight, 1e-6f * std::max(1.0f, w.weight)) << what << " component " << i;
    ASSERT_LE((g.mean - w.mean).norm(), 1e-5f * std::max(1.0f, w.mean.norm())) << what << " component " << i;
    ASSERT_LE((g.cov - w.cov).norm(), 1e-6f * std::max(1.0f, w.cov.norm())) << what << " component " << i;
  }
}

/// The mothership's journal, read from a copy (opening a journal may truncate a torn tail).
std::vector<mothership::JournalRecord> journal_records(const std::filesystem::path& journal,
                                                       const std::filesystem::path& scratch) {
  const std::filesystem::path copy = scratch / "journal-copy.sgj";
  std::filesystem::copy_file(journal, copy, std::filesystem::copy_options::overwrite_existing);
  std::vector<mothership::JournalRecord> out;
  const mothership::Journal j(copy, false, [&](const mothership::JournalRecord& r) { out.push_back(r); });
  EXPECT_TRUE(j.replay_report().tail_problem.empty()) << j.replay_report().tail_problem;
  return out;
}

void check_accounting(const json& relay, const json& earth) {
  const json& hops = relay.at("hops");
  ASSERT_FALSE(hops.empty());
  std::uint64_t queued = 0, dropped = 0, between = 0;
  for (std::size_t h = 0; h < hops.size(); ++h) {
    const json& s = hops[h];
    const std::string name = s.at("name").get<std::string>();
    EXPECT_GT(u64(s, "bytes_offered"), 0u) << name;
    EXPECT_EQ(u64(s, "bytes_offered"),
              u64(s, "bytes_delivered") + u64(s, "bytes_queued") + u64(s, "bytes_dropped"))
        << name;
    std::uint64_t by_reason = 0;
    for (const auto& [reason, b] : s.at("dropped_by_reason").items()) by_reason += b.get<std::uint64_t>();
    EXPECT_EQ(by_reason, u64(s, "bytes_dropped")) << name;
    if (h + 1 < hops.size()) {
      // What hop h finished sending is at hop h+1 or still travelling to it.
      EXPECT_EQ(u64(s, "bytes_delivered"), u64(hops[h + 1], "bytes_offered") + u64(s, "bytes_in_transit"))
          << name;
      between += u64(s, "bytes_in_transit");
    }
    queued += u64(s, "bytes_queued");
    dropped += u64(s, "bytes_dropped");
  }
  const std::uint64_t last = u64(hops.back(), "bytes_delivered");
  EXPECT_EQ(u64(relay, "bytes_offered"), last + queued + between + dropped);
  EXPECT_EQ(u64(relay, "bytes_dropped"), dropped);
  std::uint64_t by_reason = 0;
  for (const auto& [reason, b] : relay.at("dropped_by_reason").items()) by_reason += b.get<std::uint64_t>();
  EXPECT_EQ(by_reason, dropped);
  // The Earth process counts what arrived by its end; the rest of the last hop's output was in flight.
  EXPECT_EQ(u64(earth, "bytes_received") + u64(earth, "bytes_in_transit"), last);
  EXPECT_GT(u64(earth, "bytes_received"), 0u);
  EXPECT_TRUE(earth.at("decode_errors").empty()) << earth.dump(2);
}

/// The last `max_chars` characters of a file, or a line saying it is absent.
std::string tail_of(const std::filesystem::path& p, std::size_t max_chars = 3000) {
  if (!std::filesystem::exists(p)) return "(" + p.string() + " absent)\n";
  const std::string text = read_file(p);
  return text.size() <= max_chars ? text : "..." + text.substr(text.size() - max_chars);
}

/// On a failure, what each process of the mission said (the logs live in a scratch folder that goes away).
struct LogsOnFailure {
  std::filesystem::path out;
  ~LogsOnFailure() {
    if (!::testing::Test::HasFailure()) return;
    std::cout << "---- mission.json\n" << tail_of(out / "mission.json");
    for (const char* log : {"mothership/mothership.log", "relay.log", "earth.log", "robots/1/robot.log",
                            "robots/2/robot.log", "robots/1/stats.json", "robots/2/stats.json"}) {
      std::cout << "---- " << log << "\n" << tail_of(out / log) << "\n";
    }
  }
};

TEST(RelayMission, EarthMapEqualsTheMothershipsForWhatTheLinkDeliveredAndEveryByteIsAccounted) {
  ScratchDir dir;
  const std::filesystem::path out = dir / "mission";
  const LogsOnFailure logs{out};
  const std::filesystem::path file = source_dir() / "deploy" / "missions" / "two-robot-cave-relay.yaml";
  const CommandResult r = run_command({mission_bin().string(), "run", file.string(), "--output", out.string(),
                                       "--domain", "105", "--transport", "udp", "--duration", "40"},
                                      150);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json report = read_json(out / "mission.json");
  ASSERT_EQ(report.at("services").size(), 2u) << report.dump(2);
  for (const json& s : report.at("services")) EXPECT_EQ(s.at("exit_code"), 0) << s.dump();

  const json relay = read_json(out / "relay" / "summary.json");
  const json earth = read_json(out / "earth" / "summary.json");
  EXPECT_EQ(relay.at("mode"), "real_time");
  check_accounting(relay, earth);

  // The mothership's fused keyframes, in fusion order, and its map at the end.
  const auto records = journal_records(out / "mothership" / "journal.sgj", dir.path());
  ASSERT_GT(records.size(), 5u);
  const mothership::MothershipOptions options =
      mothership::load_mothership_options(out / "mothership" / "mothership.yaml");
  std::map<std::pair<std::uint32_t, std::uint64_t>, const mothership::JournalRecord*> by_key;
  for (const auto& rec : records) by_key[{rec.robot_id, rec.sequence_number}] = &rec;

  const json map = read_json(out / "earth" / "map.json");
  std::size_t keyframes = 0;
  std::vector<std::pair<std::uint64_t, gmm::KeyframeGmm>> summaries;  // (keyframes fused, decoded map)
  for (const json& p : map.at("keyframes")) {
    const gmm::KeyframeGmm got = io::parse_map_json(p.at("map").dump(), "earth/map.json");
    const std::string cls = p.at("class").get<std::string>();
    const auto robot = p.at("robot_id").get<std::uint32_t>();
    const auto seq = p.at("robot_sequence").get<std::uint64_t>();
    if (cls == "map_summary") {
      summaries.emplace_back(seq, got);
      continue;
    }
    ASSERT_EQ(cls, "keyframe");
    const auto it = by_key.find({robot, seq});
    ASSERT_NE(it, by_key.end()) << "Earth has keyframe " << robot << "/" << seq
                                << " the mothership never fused";
    // What the compact form of the mothership's keyframe carries (its sensor pose float32, as journaled).
    const gmm::DecodeResult want = gmm::decode_compact(gmm::encode_compact(it->second->keyframe));
    ASSERT_TRUE(want) << want.error;
    expect_same_mixture(got.mixture, want.value->mixture,
                        "keyframe " + std::to_string(robot) + "/" + std::to_string(seq));
    EXPECT_LE((got.sensor_pose.translation() - want.value->sensor_pose.translation()).norm(), 1e-5);
    ++keyframes;
  }
  EXPECT_GE(keyframes, records.size() / 2) << "the link delivered too few keyframes to say anything";
  ASSERT_FALSE(summaries.empty()) << "no map summary reached Earth (mothership summary_period_s)";

  // Each summary against the mothership's map after that many keyframes: the journal replayed in order.
  std::sort(summaries.begin(), summaries.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  mothership::GlobalMap rebuilt(options.reduction);
  std::size_t fused = 0;
  for (const auto& [n, got] : summaries) {
    ASSERT_LE(n, records.size());
    for (; fused < n; ++fused) {
      const auto& rec = records[fused];
      (void)rebuilt.add_keyframe(rec.robot_id, rec.sequence_number, rec.stamp_ns, rec.keyframe);
    }
    const std::vector<std::uint8_t> bytes = mothership::encode_map_sgmm(rebuilt.data().mixture().mixture);
    const mothership::MapDecodeResult want = mothership::decode_map_sgmm(bytes);
    ASSERT_TRUE(want.ok()) << want.error;
    expect_same_mixture(got.mixture, *want.value, "summary after " + std::to_string(n) + " keyframes");
  }
  // The replay is the mothership's map: the whole journal against the final export.
  for (; fused < records.size(); ++fused) {
    const auto& rec = records[fused];
    (void)rebuilt.add_keyframe(rec.robot_id, rec.sequence_number, rec.stamp_ns, rec.keyframe);
  }
  const gmm::KeyframeGmm exported = io::read_map_json(out / "mothership" / "map.json");
  expect_same_mixture(exported.mixture, rebuilt.data().mixture().mixture, "mothership map.json");
}

}  // namespace
}  // namespace speleo::test
