/// @file mothership_fault_test.cpp
/// @brief Faults of a real speleo-mothership process (issue 9, labels `fault` and `mothership`), fed over DDS
/// by speleo-mothership-test-publisher processes:
///  - kill -9 mid-stream while the publishers keep writing, then a restart: an export replayed from the
///    journal prefix the last export saw equals that export byte for byte; the restarted service's first
///    export equals a replay of the journal as the kill left it; after catching up it holds every keyframe
///    the publishers wrote, each once.
///  - an export onto a full disk (a small tmpfs mounted as the export folder): a clear error naming the file,
///    the previous export left intact, no temporary files, a journal append refused without a torn record,
///    a non-zero exit when the final export fails.
/// Domains 100-101.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "child_process.hpp"
#include "test_env.hpp"

namespace speleo::test {
namespace {

using namespace std::chrono_literals;
using Json = nlohmann::json;

const std::vector<std::string> kMapFiles = {"map.json", "map.sgmm", "map.ply", "map.bt"};

std::filesystem::path mothership_bin() {
  return binary_dir() / "mothership" / "speleo-mothership";
}
std::filesystem::path publisher_bin() {
  return binary_dir() / "tests" / "mothership" / "speleo-mothership-test-publisher";
}

/// Exports only on demand (SIGUSR1), so the files read after a summary belong to that export.
void write_config(const std::filesystem::path& path, int domain, const std::filesystem::path& out) {
  write_file(path, "mission: fault-test\noutput_dir: " + out.string() +
                       "\nrobots:\n  - {id: 1, start_transform: [0, 0, 0, 0, 0, 0]}\n"
                       "  - {id: 2, start_transform: [5, 0, 0, 0, 0, 1.5]}\n"
                       "keyframes: {max_components: 128}\nexports: {period_s: 3600, ply_points: 2000}\n"
                       "products: {summary_period_s: 0}\n"
                       "dds: {domain_id: " +
                       std::to_string(domain) + ", transport: udp}\n");
}

Json read_json(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) return Json();
  Json j = Json::parse(read_file(file), nullptr, false);
  return j.is_discarded() ? Json() : j;
}

const Json* robot(const Json& s, int id) {
  for (const auto& r : s["robots"]) {
    if (r["robot_id"] == id) return &r;
  }
  return nullptr;
}
std::uint64_t count(const Json& s, int id, const char* key) {
  const Json* r = robot(s, id);
  return r ? (*r)[key].get<std::uint64_t>() : 0;
}

/// Asks @p ms for an export (SIGUSR1) until its summary.json satisfies @p done (each export waited for: its
/// `exports` count goes up); that summary, or null after @p timeout.
Json export_until(const ChildProcess& ms, const std::filesystem::path& out,
                  const std::function<bool(const Json&)>& done, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  Json last = read_json(out / "summary.json");
  while (std::chrono::steady_clock::now() < end) {
    const std::uint64_t before = last.is_null() ? 0 : last["exports"].get<std::uint64_t>();
    ms.send(SIGUSR1);
    while (std::chrono::steady_clock::now() < end) {
      const Json s = read_json(out / "summary.json");
      if (!s.is_null() && s["exports"].get<std::uint64_t>() > before) {
        last = s;
        break;
      }
      std::this_thread::sleep_for(20ms);
    }
    if (!last.is_null() && done(last)) return last;
    std::this_thread::sleep_for(100ms);
  }
  ADD_FAILURE() << "timed out; last summary: " << last.dump();
  return Json();
}

/// Polls @p child's output for @p text (every 50 ms, up to @p timeout).
bool wait_output(const ChildProcess& child, const std::string& text, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (child.output().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(50ms);
  }
  return child.output().find(text) != std::string::npos;
}

std::map<std::string, std::string> read_files(const std::filesystem::path& dir,
                                              const std::vector<std::string>& names) {
  std::map<std::string, std::string> out;
  for (const auto& n : names) out[n] = read_file(dir / n);
  return out;
}

/// `speleo-mothership --replay-export` of @p journal_bytes bytes of @p journal in the fresh folder @p dir.
Json replay_export(const std::filesystem::path& config, const std::filesystem::path& journal,
                   std::uint64_t journal_bytes, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  const std::string bytes = read_file(journal);
  EXPECT_LE(journal_bytes, bytes.size());
  write_file(dir / "journal.sgj", bytes.substr(0, journal_bytes));
  const CommandResult r = run_command(
      {mothership_bin().string(), "--config", config.string(), "--output", dir.string(), "--replay-export"},
      60);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return read_json(dir / "summary.json");
}

TEST(MothershipFaultTest, KillNineMidStreamReplaysTheSameMapAndCatchesUpWithoutDuplicates) {
  ScratchDir dir;
  const int domain = 100;
  constexpr int kPerRobot = 150;  // at 25 Hz: 6 s of writing, the mothership killed ~1-2 s in
  const std::filesystem::path out = dir / "out";
  write_config(dir / "m.yaml", domain, out);
  const std::vector<std::string> ms_args = {mothership_bin().string(), "--config", (dir / "m.yaml").string()};
  auto publisher = [&](int id) {
    return std::make_unique<ChildProcess>(
        std::vector<std::string>{publisher_bin().string(), "--domain", std::to_string(domain), "--robot",
                                 std::to_string(id), "--seed", std::to_string(id), "--plan",
                                 "good:" + std::to_string(kPerRobot), "--rate-hz", "25", "--wait-s", "30",
                                 "--hold-s", "120"},
        dir / ("p" + std::to_string(id) + ".log"));
  };
  Json before;
  std::map<std::string, std::string> before_files;
  std::unique_ptr<ChildProcess> p1, p2;
  {
    ChildProcess ms(ms_args, dir / "ms1.log");
    ASSERT_TRUE(wait_for_file(out / "summary.json", 30s)) << ms.output();
    p1 = publisher(1);
    p2 = publisher(2);
    before = export_until(
        ms, out,
        [](const Json& j) {
          return count(j, 1, "keyframes_fused") >= 20 && count(j, 2, "keyframes_fused") >= 20;
        },
        60s);
    ASSERT_FALSE(before.is_null()) << ms.output();
    before_files = read_files(out, kMapFiles);  // this export's: no other export is asked for
    ms.send(SIGKILL);
    ASSERT_EQ(ms.wait(10s), std::optional<int>(128 + SIGKILL));
  }
  ASSERT_LT(count(before, 1, "keyframes_fused"), static_cast<std::uint64_t>(kPerRobot))
      << "the publishers must still be writing when the mothership dies";
  // The journal as the kill left it (maybe with a torn batch at its end), before the restart replays it.
  const std::string at_kill = read_file(out / "journal.sgj");
  write_file(dir / "journal_at_kill.sgj", at_kill);
  std::filesystem::remove(out / "summary.json");
  ChildProcess ms(ms_args, dir / "ms2.log");
  ASSERT_TRUE(wait_for_file(out / "summary.json", 30s)) << ms.output();
  const Json first = read_json(out / "summary.json");  // written after the replay, before DDS starts
  ASSERT_EQ(first["exports"], 1);
  const std::map<std::string, std::string> first_files = read_files(out, kMapFiles);

  // 1. The map after replay of the journal prefix the pre-kill export saw is that export, byte for byte.
  const Json prefix = replay_export(dir / "m.yaml", dir / "journal_at_kill.sgj",
                                    before["journal"]["bytes"].get<std::uint64_t>(), dir / "prefix");
  EXPECT_EQ(prefix["map_digest"], before["map_digest"]);
  EXPECT_EQ(prefix["keyframes"], before["keyframes"]);
  for (const auto& f : kMapFiles) EXPECT_TRUE(read_file(dir / "prefix" / f) == before_files[f]) << f;
  // 2. The restarted service's first export is the whole journal at the kill, replayed.
  const Json whole =
      replay_export(dir / "m.yaml", dir / "journal_at_kill.sgj", at_kill.size(), dir / "whole");
  EXPECT_EQ(first["map_digest"], whole["map_digest"]);
  EXPECT_EQ(first["journal"]["replayed_records"], whole["keyframes"]);
  EXPECT_GE(first["keyframes"].get<std::uint64_t>(), before["keyframes"].get<std::uint64_t>());
  for (const auto& f : kMapFiles) EXPECT_TRUE(first_files.at(f) == read_file(dir / "whole" / f)) << f;

  // 3. Catching up: every keyframe the publishers wrote, meanwhile included, fused exactly once.
  const std::string wrote = "{\"written\": " + std::to_string(kPerRobot) + ", \"failures\": 0}";
  EXPECT_TRUE(wait_output(*p1, wrote, 60s)) << p1->output();
  EXPECT_TRUE(wait_output(*p2, wrote, 60s)) << p2->output();
  const Json s = export_until(
      ms, out,
      [](const Json& j) {
        return count(j, 1, "keyframes_fused") == kPerRobot && count(j, 2, "keyframes_fused") == kPerRobot;
      },
      60s);
  ASSERT_FALSE(s.is_null()) << ms.output();
  EXPECT_EQ(s["keyframes"], 2 * kPerRobot);
  for (const int id : {1, 2}) {
    const std::uint64_t replayed = count(whole, id, "keyframes_fused");
    EXPECT_EQ(count(s, id, "keyframes_rejected"), 0u) << id;
    EXPECT_EQ((*robot(s, id))["last_sequence"], kPerRobot - 1) << id;
    // The publishers' transient-local history re-delivers all they wrote: what the journal had is a
    // duplicate.
    EXPECT_EQ(count(s, id, "keyframes_duplicate"), replayed) << id;
    EXPECT_EQ(count(s, id, "keyframes_received"), replayed + kPerRobot) << id;
  }
  EXPECT_EQ(s["service"]["fused"].get<std::uint64_t>(),
            2u * kPerRobot - whole["keyframes"].get<std::uint64_t>());
  ms.send(SIGTERM);
  EXPECT_EQ(ms.wait(20s), std::optional<int>(0)) << ms.output();
}

/// A tmpfs of @p size mounted on @p path for the test's lifetime (lazily unmounted).
class TmpfsMount {
 public:
  TmpfsMount(const std::filesystem::path& path, const std::string& size) : path_(path) {
    std::filesystem::create_directories(path);
    mounted_ = ::mount("tmpfs", path.c_str(), "tmpfs", 0, ("size=" + size).c_str()) == 0;
    if (!mounted_) error_ = std::strerror(errno);
  }
  ~TmpfsMount() {
    if (mounted_) (void)::umount2(path_.c_str(), MNT_DETACH);
  }
  TmpfsMount(const TmpfsMount&) = delete;
  TmpfsMount& operator=(const TmpfsMount&) = delete;
  [[nodiscard]] bool mounted() const { return mounted_; }
  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  std::filesystem::path path_;
  bool mounted_ = false;
  std::string error_;
};

/// Writes @p file until the file system is full; true when the last write failed with ENOSPC.
bool fill_disk(const std::filesystem::path& file) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return false;
  const std::string block(64 * 1024, 'x');
  int err = 0;
  for (std::size_t chunk = block.size(); chunk > 0 && err == 0; chunk /= 2) {
    while (::write(fd, block.data(), chunk) == static_cast<ssize_t>(chunk)) {
    }
    if (chunk == 1) err = errno;
  }
  ::close(fd);
  return err == ENOSPC;
}

std::vector<std::string> temporary_files(const std::filesystem::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().filename().string().find(".tmp-") != std::string::npos) out.push_back(e.path().string());
  }
  return out;
}

TEST(MothershipFaultTest, ExportOntoAFullDiskFailsClearlyAndLeavesThePreviousExportIntact) {
  ScratchDir dir;
  const int domain = 101;
  const std::filesystem::path out = dir / "out";
  const TmpfsMount disk(out, "4m");
  if (!disk.mounted())
    GTEST_SKIP() << "cannot mount a tmpfs on " << out << " (" << disk.error()
                 << "): this test needs root (CAP_SYS_ADMIN)";
  write_config(dir / "m.yaml", domain, out);
  ChildProcess ms({mothership_bin().string(), "--config", (dir / "m.yaml").string()}, dir / "ms.log");
  ASSERT_TRUE(wait_for_file(out / "summary.json", 30s)) << ms.output();
  ChildProcess p1({publisher_bin().string(), "--domain", std::to_string(domain), "--robot", "1", "--plan",
                   "good:5", "--hold-s", "120"},
                  dir / "p1.log");
  const Json good = export_until(
      ms, out, [](const Json& j) { return count(j, 1, "keyframes_fused") == 5; }, 60s);
  ASSERT_FALSE(good.is_null()) << ms.output();
  const std::vector<std::string> names = {"map.json",   "map.sgmm",         "map.ply",     "map.bt",
                                          "robots.csv", "trajectories.csv", "summary.json"};
  const std::map<std::string, std::string> previous = read_files(out, names);
  const std::uint64_t journal_bytes = std::filesystem::file_size(out / "journal.sgj");

  ASSERT_TRUE(fill_disk(out / "filler")) << "could not fill " << out;
  ms.send(SIGUSR1);
  const std::string export_error =
      "export failed: " + (out / "map.json").string() + ": writing failed: No space left on device";
  EXPECT_TRUE(wait_output(ms, export_error, 20s)) << ms.output();
  // A keyframe arriving now cannot be journaled: refused, nothing torn left in the journal. (K = 100: its
  // record, 4,108 bytes, needs a new page whatever room the journal's last page has.)
  ChildProcess p2({publisher_bin().string(), "--domain", std::to_string(domain), "--robot", "2", "--plan",
                   "good:1", "--components", "100", "--hold-s", "120"},
                  dir / "p2.log");
  EXPECT_TRUE(
      wait_output(ms, "journal failed: " + (out / "journal.sgj").string() + ": append: No space left", 30s))
      << ms.output();
  EXPECT_EQ(std::filesystem::file_size(out / "journal.sgj"), journal_bytes);
  EXPECT_EQ(read_files(out, names), previous) << "the previous export must be left intact";
  EXPECT_TRUE(temporary_files(out).empty());
  EXPECT_FALSE(ms.wait(0ms).has_value()) << "the service must keep running";

  // Space again: the next export goes through and counts the failure and the refused keyframe.
  std::filesystem::remove(out / "filler");
  const Json after = export_until(
      ms, out, [](const Json&) { return true; }, 20s);
  ASSERT_FALSE(after.is_null()) << ms.output();
  EXPECT_EQ(after["service"]["export_failures"], 1);
  EXPECT_EQ(after["service"]["journal_failures"], 1);
  EXPECT_EQ(robot(after, 2) ? (*robot(after, 2))["rejected_by_reason"]["journal_failed"] : Json(), 1);
  EXPECT_EQ(after["keyframes"], 5);
  const std::map<std::string, std::string> last = read_files(out, names);

  // Full again at shutdown: the final export fails, so the exit code is non-zero; the files stay.
  ASSERT_TRUE(fill_disk(out / "filler"));
  ms.send(SIGTERM);
  EXPECT_EQ(ms.wait(20s), std::optional<int>(1)) << ms.output();
  EXPECT_EQ(read_files(out, names), last);
  EXPECT_TRUE(temporary_files(out).empty());
}

}  // namespace
}  // namespace speleo::test
