#pragma once
/// @file pacing_fields.hpp
/// @brief `link_budget.pacing` as a robot config (`dds.link_budget.pacing`) and a mission file
/// (`link_budget: {..., pacing}`) write it, read the same way by both loaders. Plain numbers here (common/
/// has no DDS); the robot turns them into qos::LinkBudget::Pacing, which validates them again.
///
/// ```yaml
/// link_budget:
///   bytes_per_period: 3125
///   period_ms: 100
///   pacing: true        # the defaults; false or absent: off; or the fields below
///   # pacing: {window_ms: 1000, jitter_margin_ms: 10, controller_factor: 1.1}
///   # pacing: {unit: datagram, datagram_mtu_bytes: 1200}   # shape datagrams below the writer instead
/// ```
///
/// `unit: sample` (the default) paces whole keyframes in front of the writer; `unit: datagram` caps the
/// robot's UDP datagrams at datagram_mtu_bytes (IP bytes) and shapes the keyframe writer's datagrams in the
/// transport (qos::LinkShaper), so every 1 s window is filled to within a datagram of the budget.

#include <cstdint>
#include <optional>

#include "speleo/io/yaml_fields.hpp"

namespace speleo::io::yaml {

/// @brief Keyframes paced in front of the writer (qos::LinkPacer) at the budget over a sliding window;
/// the flow controller becomes a bound controller_factor x the budget per window above the pacer.
struct PacingFields {
  std::uint64_t window_ms = 1000;           ///< 10..60000
  std::uint64_t jitter_margin_ms = 10;      ///< 0..window_ms
  double controller_factor = 1.1;           ///< [1, 4]
  bool shape_datagrams = false;             ///< unit: datagram
  std::uint32_t datagram_mtu_bytes = 1200;  ///< 576..9000
};

/// @brief The `pacing` key of the link-budget section @p b. @throws io::ReadError naming the file and field.
[[nodiscard]] inline std::optional<PacingFields> read_pacing(const Fields& b) {
  if (!b.has("pacing") || b.raw("pacing").IsNull()) return std::nullopt;
  PacingFields p;
  if (b.raw("pacing").IsScalar()) {
    if (!b.boolean("pacing", false)) return std::nullopt;
    return p;
  }
  const Fields f = b.child("pacing");
  f.only({"window_ms", "jitter_margin_ms", "controller_factor", "unit", "datagram_mtu_bytes"});
  p.window_ms = static_cast<std::uint64_t>(f.integer("window_ms", 1000, 10, 60000));
  p.jitter_margin_ms = static_cast<std::uint64_t>(
      f.integer("jitter_margin_ms", 10, 0, static_cast<std::int64_t>(p.window_ms)));
  p.controller_factor = f.number("controller_factor", p.controller_factor, 1.0, 4.0);
  const std::string unit = f.text("unit", "sample");
  if (unit != "sample" && unit != "datagram")
    f.fail("unit", "expected sample or datagram, got '" + unit + "'");
  p.shape_datagrams = unit == "datagram";
  p.datagram_mtu_bytes =
      static_cast<std::uint32_t>(f.integer("datagram_mtu_bytes", p.datagram_mtu_bytes, 576, 9000));
  return p;
}

/// @brief Writes @p p under @p node (the launcher passing a mission's pacing on to each robot).
inline void write_pacing(const PacingFields& p, YAML::Node node) {
  node["window_ms"] = p.window_ms;
  node["jitter_margin_ms"] = p.jitter_margin_ms;
  node["controller_factor"] = p.controller_factor;
  node["unit"] = p.shape_datagrams ? "datagram" : "sample";
  node["datagram_mtu_bytes"] = p.datagram_mtu_bytes;
}

}  // namespace speleo::io::yaml
