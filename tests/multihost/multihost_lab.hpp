#pragma once
/// @file multihost_lab.hpp
/// @brief What the multi-host tests share: a network of namespaces made and always removed
/// (deploy/netns/speleo-netns.sh), a mission run by speleo-mission in them, the polled counts of what the
/// robots published and the mothership fused, and the mothership's journal read back as the oracle.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "speleo/gmm/keyframe.hpp"

namespace speleo::test {

/// The reason to skip, when this machine cannot make network namespaces (no root / CAP_NET_ADMIN, no
/// iproute2); nullopt when it can.
[[nodiscard]] std::optional<std::string> netns_unavailable();

/// @brief speleo-netns.sh up in the constructor, down in the destructor (and `up` removes what a crashed run
/// with the same prefix left).
class NetnsLab {
 public:
  /// @p hosts: "NAME:OCTET[:RATE[:fwd]]". @throws std::runtime_error with the script's output when it fails.
  NetnsLab(std::string prefix, std::string subnet, const std::vector<std::string>& hosts);
  ~NetnsLab();
  NetnsLab(const NetnsLab&) = delete;
  NetnsLab& operator=(const NetnsLab&) = delete;

  /// Takes host @p name's link up or down. @throws std::runtime_error when the script fails.
  void link(const std::string& name, bool up) const;
  /// argv run inside host @p name's namespace (`ip netns exec PREFIX-NAME ...`); "br" is the bridge's.
  [[nodiscard]] std::vector<std::string> in(const std::string& name, std::vector<std::string> argv) const;
  [[nodiscard]] const std::string& prefix() const { return prefix_; }

 private:
  std::string prefix_;
};

/// @brief What a running mission has done so far, read from the files its processes keep up to date.
struct MissionProgress {
  std::map<std::uint32_t, std::uint64_t> published;  ///< robot id -> keyframes_published (stats.json)
  std::map<std::uint32_t, std::uint64_t> fused;      ///< robot id -> keyframes_fused (mothership summary)
  std::map<std::uint32_t, bool> input_done;          ///< status.json says input_done or settled
  /// Every robot done with its input, and the mothership holding each robot's every keyframe.
  [[nodiscard]] bool complete(const std::vector<std::uint32_t>& robots) const;
  [[nodiscard]] std::string describe() const;
};

[[nodiscard]] MissionProgress read_progress(const std::filesystem::path& mission_dir,
                                            const std::vector<std::uint32_t>& robots);

/// The missions' progress files are polled every 200 ms (test_env.hpp's poll_until with this period).
inline constexpr std::chrono::milliseconds kPollPeriod{200};

[[nodiscard]] nlohmann::json read_json_file(const std::filesystem::path& path);

/// One journal record, as the mothership journalled it (mission frame).
struct JournalledKeyframe {
  std::uint32_t robot_id = 0;
  std::uint64_t sequence = 0;
  gmm::KeyframeGmm keyframe;
};
/// The mothership's journal (DIR/mothership/journal.sgj), in order. @throws std::runtime_error when
/// unreadable.
[[nodiscard]] std::vector<JournalledKeyframe> read_journal(const std::filesystem::path& mothership_dir);

/// Starts speleo-mission run @p mission --output @p out (log in @p out/../launcher.log).
[[nodiscard]] std::unique_ptr<ChildProcess> start_mission(const std::filesystem::path& mission,
                                                          const std::filesystem::path& out);

/// speleo-netns.sh, the built speleo-link-forwarder, a test mission under tests/multihost.
[[nodiscard]] std::filesystem::path netns_script();
[[nodiscard]] std::filesystem::path forwarder_bin();
[[nodiscard]] std::filesystem::path multihost_mission(const std::string& name);

}  // namespace speleo::test
