#pragma once
/// @file relay_config.hpp
/// @brief The relay's typed options (the mission file's `relay:` section): the hop chain (rate, contact
/// windows, one-way delay, framing, loss), the data classes (priority, deadline, supersede rule) and the
/// scripted load used by tests and sweeps. No DDS here.

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "speleo/io/security_fields.hpp"

namespace speleo::relay {

/// What a data product is (mirrors speleo::DataClass in speleo.idl, same order).
enum class DataClass : std::uint8_t { kKeyframe, kMapSummary, kOdometry, kOgChanges, kOctomapChanges };
inline constexpr std::size_t kDataClassCount = 5;

/// "keyframe", "map_summary", "odometry", "og_changes", "octomap_changes".
[[nodiscard]] std::string_view to_string(DataClass c);
/// @returns nullopt for an unknown name.
[[nodiscard]] std::optional<DataClass> parse_data_class(std::string_view name);

/// @brief Per-packet framing of one hop: every packet carries at most max_payload_bytes of product bytes
/// and costs header_bytes more on the wire (see framing.hpp for the presets and where the numbers come
/// from).
struct Framing {
  std::string name = "ccsds_prox1";
  std::uint32_t max_payload_bytes = 2033;
  std::uint32_t header_bytes = 18;
};

/// @brief When a hop's link is up. Empty windows: always up. Otherwise the windows [start_s, end_s) repeat
/// every period_s (0: they do not repeat), in mission seconds.
struct ContactPlan {
  double period_s = 0.0;
  struct Window {
    double start_s = 0.0;
    double end_s = 0.0;
  };
  std::vector<Window> windows;
};

/// @brief One store-and-forward hop.
struct HopConfig {
  std::string name;
  double rate_bps = 250e3;  ///< wire rate while the link is up, bits per second (framing included)
  double delay_s = 0.0;     ///< one-way propagation delay (light time), seconds
  ContactPlan contacts;
  Framing framing;
  double loss = 0.0;       ///< probability a packet is lost and sent again (ARQ), in [0, 1)
  std::uint64_t seed = 1;  ///< seed of the loss draws
};

/// @brief How the relay treats one data class.
struct DataClassConfig {
  std::uint32_t priority = 1;  ///< 0 is most urgent
  double deadline_s = 0.0;     ///< relative to the offer; 0 = none
  bool supersede = false;      ///< a newer product of the same (class, robot) replaces a queued older one
};

/// @brief A scripted offered load (tests, sweeps, the reference mission): count products of bytes each,
/// the first at start_s, then every every_s, for one robot.
struct LoadGenerator {
  DataClass data_class = DataClass::kKeyframe;
  std::uint32_t robot_id = 1;
  double start_s = 0.0;
  double every_s = 1.0;
  std::uint32_t count = 1;
  std::uint64_t bytes = 1768;
  /// Absolute mission time of the first product's deadline (later ones shift by every_s); unset = the
  /// class default.
  std::optional<double> deadline_s;
};

/// @brief The whole `relay:` section.
struct RelayConfig {
  std::vector<HopConfig> hops;
  std::array<DataClassConfig, kDataClassCount> classes{};
  std::vector<LoadGenerator> load;
  double time_scale = 1.0;            ///< real-time mode: mission seconds per wall second
  double csv_period_s = 10.0;         ///< sampling period of the per-hop CSV series, mission seconds
  double dds_deadline_s = 600.0;      ///< DDS deadline QoS period on the hop topics, mission seconds
  std::uint32_t chunk_bytes = 60000;  ///< products are cut into chunks of at most this many bytes
  double end_s = 0.0;                 ///< real-time mode: stop at this mission time (0: when told to stop)
  /// The mission's `baseline: {resolution}` (top level, not in `relay:`): the voxel edge of the OG change
  /// sets the Earth station decodes (they do not carry it).
  double baseline_resolution = 0.1;

  [[nodiscard]] const DataClassConfig& of(DataClass c) const { return classes[static_cast<std::size_t>(c)]; }
  /// @throws std::invalid_argument naming the first bad field ("relay.hops[1].rate_bps: ...").
  void validate() const;
};

/// The paper's chain (§3): surface -> orbiter at 0.521 Mbit/s for 8 minutes per sol, orbiter -> Earth at
/// 0.256 Mbit/s (Mars Odyssey) plus 3 minutes of light time; with @p with_cave, a cave -> surface
/// magneto-inductive hop at 0.25 Mbit/s first.
[[nodiscard]] RelayConfig default_relay_config(bool with_cave = false);

/// @brief Reads the `relay:` section of @p mission_file (the defaults when it has none).
/// @throws io::ReadError naming the file and the field.
[[nodiscard]] RelayConfig load_relay_config(const std::filesystem::path& mission_file);
/// @brief The `dds.security` mapping of @p mission_file (speleo/io/security_fields.hpp): DDS Security for
/// speleo-relay's participants, identity @p default_identity unless the mapping names one ("relay" for the
/// relay chain, "earth" for the Earth station). Disabled when absent.
/// @throws io::ReadError naming the file and the field.
[[nodiscard]] io::SecurityFields load_relay_security(const std::filesystem::path& mission_file,
                                                     const std::string& default_identity);
/// @brief Reads a `relay:` section from YAML text (for tests); @p file names it in errors.
[[nodiscard]] RelayConfig parse_relay_config(const std::string& yaml_text, const std::filesystem::path& file);

}  // namespace speleo::relay
