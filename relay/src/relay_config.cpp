/// @file relay_config.cpp
/// @brief The relay's options: defaults from the paper (§3), the `relay:` YAML section, validation.

#include "speleo/relay/relay_config.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "speleo/io/security_fields.hpp"
#include "speleo/io/yaml_fields.hpp"
#include "speleo/relay/framing.hpp"

namespace speleo::relay {
namespace {

constexpr std::array<std::string_view, kDataClassCount> kClassNames = {"keyframe", "map_summary", "odometry",
                                                                       "og_changes", "octomap_changes"};
constexpr double kSol = 88775.244;  // one Martian day, seconds
constexpr double kBig = 1e12;

std::string known_classes() {
  std::string s;
  for (auto n : kClassNames) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}

[[noreturn]] void bad(const std::string& field, const std::string& problem) {
  throw std::invalid_argument(field + ": " + problem);
}

void validate_hop(const HopConfig& h, const std::string& f) {
  if (h.name.empty()) bad(f + ".name", "must not be empty");
  for (char c : h.name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-')
      bad(f + ".name", "only letters, digits, '_' and '-' (it names files and topics)");
  }
  if (!(h.rate_bps > 0.0) || !std::isfinite(h.rate_bps)) bad(f + ".rate_bps", "must be a positive rate");
  if (!(h.delay_s >= 0.0) || !std::isfinite(h.delay_s)) bad(f + ".delay_s", "must be >= 0");
  if (!(h.loss >= 0.0 && h.loss < 1.0)) bad(f + ".loss", "must be in [0, 1)");
  if (h.framing.max_payload_bytes == 0) bad(f + ".framing.max_payload_bytes", "must be positive");
  const ContactPlan& c = h.contacts;
  if (!(c.period_s >= 0.0) || !std::isfinite(c.period_s)) bad(f + ".contacts.period_s", "must be >= 0");
  double prev_end = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < c.windows.size(); ++i) {
    const auto& w = c.windows[i];
    const std::string wf = f + ".contacts.windows[" + std::to_string(i) + "]";
    if (!std::isfinite(w.start_s) || !std::isfinite(w.end_s)) bad(wf, "must be finite");
    if (w.start_s < 0.0) bad(wf, "starts before mission time 0");
    if (!(w.end_s > w.start_s)) bad(wf, "ends before it starts (or is empty)");
    if (w.start_s < prev_end) bad(wf, "overlaps or precedes the window before it (windows must be sorted)");
    if (c.period_s > 0.0 && w.end_s > c.period_s) bad(wf, "ends after contacts.period_s");
    prev_end = w.end_s;
  }
}

}  // namespace

std::string_view to_string(DataClass c) {
  return kClassNames[static_cast<std::size_t>(c)];
}

std::optional<DataClass> parse_data_class(std::string_view name) {
  for (std::size_t i = 0; i < kClassNames.size(); ++i) {
    if (kClassNames[i] == name) return static_cast<DataClass>(i);
  }
  return std::nullopt;
}

void RelayConfig::validate() const {
  if (hops.empty()) bad("relay.hops", "at least one hop is needed");
  for (std::size_t i = 0; i < hops.size(); ++i) {
    validate_hop(hops[i], "relay.hops[" + std::to_string(i) + "]");
    for (std::size_t j = 0; j < i; ++j) {
      if (hops[j].name == hops[i].name)
        bad("relay.hops[" + std::to_string(i) + "].name", "duplicate hop name '" + hops[i].name + "'");
    }
  }
  for (std::size_t i = 0; i < classes.size(); ++i) {
    const std::string f = "relay.classes." + std::string(kClassNames[i]);
    if (!(classes[i].deadline_s >= 0.0) || !std::isfinite(classes[i].deadline_s))
      bad(f + ".deadline_s", "a deadline in the past (must be > 0, or 0 for none)");
  }
  for (std::size_t i = 0; i < load.size(); ++i) {
    const LoadGenerator& g = load[i];
    const std::string f = "relay.load[" + std::to_string(i) + "]";
    if (!(g.start_s >= 0.0)) bad(f + ".start_s", "must be >= 0");
    if (!(g.every_s > 0.0)) bad(f + ".every_s", "must be positive");
    if (g.count == 0) bad(f + ".count", "must be positive");
    if (g.bytes == 0) bad(f + ".bytes", "must be positive");
    if ((g.data_class == DataClass::kKeyframe || g.data_class == DataClass::kMapSummary) &&
        (g.bytes < 68 + 17 || (g.bytes - 68) % 17 != 0))
      bad(f + ".bytes", "a GMM product is a compact encoding: 68 + 17 K bytes with K >= 1");
    if (g.deadline_s && !(*g.deadline_s > g.start_s))
      bad(f + ".deadline_s", "a deadline in the past (at or before start_s)");
  }
  if (!(time_scale > 0.0) || !std::isfinite(time_scale)) bad("relay.time_scale", "must be positive");
  if (!(csv_period_s > 0.0)) bad("relay.csv_period_s", "must be positive");
  if (!(dds_deadline_s > 0.0)) bad("relay.dds_deadline_s", "must be positive");
  if (chunk_bytes < 64 || chunk_bytes > 60000) bad("relay.chunk_bytes", "must be in [64, 60000]");
  if (!(end_s >= 0.0)) bad("relay.end_s", "must be >= 0");
}

RelayConfig default_relay_config(bool with_cave) {
  RelayConfig c;
  if (with_cave) {
    HopConfig cave;
    cave.name = "cave_surface";  // magneto-inductive, 0.1-0.25 Mbit/s through 20-25 m of rock
    cave.rate_bps = 250e3;
    cave.framing = *framing_preset("rtps_udp_ipv4");
    c.hops.push_back(cave);
  }
  HopConfig up;
  up.name = "surface_orbiter";  // 0.208-0.521 Mbit/s for 8 minutes per sol
  up.rate_bps = 521e3;
  up.framing = *framing_preset("ccsds_prox1");
  up.contacts.period_s = kSol;
  up.contacts.windows = {{0.0, 480.0}};
  c.hops.push_back(up);
  HopConfig down;
  down.name = "orbiter_earth";  // Mars Odyssey 0.128-0.256 Mbit/s, light time 3-22 minutes
  down.rate_bps = 256e3;
  down.delay_s = 180.0;
  down.framing = *framing_preset("ccsds_tm_rs");
  c.hops.push_back(down);
  auto& k = c.classes;
  k[static_cast<std::size_t>(DataClass::kKeyframe)] = {0, 0.0, false};
  k[static_cast<std::size_t>(DataClass::kMapSummary)] = {1, kSol, true};
  k[static_cast<std::size_t>(DataClass::kOdometry)] = {2, 600.0, true};
  k[static_cast<std::size_t>(DataClass::kOgChanges)] = {3, 0.0, false};
  k[static_cast<std::size_t>(DataClass::kOctomapChanges)] = {3, 0.0, false};
  return c;
}

namespace {

using io::yaml::Fields;

Framing read_framing(const Fields& hop) {
  const YAML::Node n = hop.raw("framing");
  if (n.IsScalar()) {
    const std::string name = n.as<std::string>();
    auto f = framing_preset(name);
    if (!f)
      hop.fail("framing", "unknown preset '" + name + "' (rtps_udp_ipv4, ccsds_prox1, ccsds_tm_rs, none)");
    return *f;
  }
  const Fields f = hop.child("framing");
  f.only({"name", "max_payload_bytes", "header_bytes"});
  Framing out;
  out.name = f.text("name", "custom");
  out.max_payload_bytes = static_cast<std::uint32_t>(f.integer("max_payload_bytes", 0, 1, 1 << 30, true));
  out.header_bytes = static_cast<std::uint32_t>(f.integer("header_bytes", 0, 0, 1 << 20, true));
  return out;
}

ContactPlan read_contacts(const Fields& hop) {
  ContactPlan plan;
  if (!hop.has("contacts")) return plan;
  const Fields c = hop.child("contacts");
  c.only({"period_s", "windows"});
  plan.period_s = c.number("period_s", 0.0, -kBig, kBig);
  const YAML::Node w = c.raw("windows");
  if (!w) c.fail("windows", "missing");
  if (!w.IsSequence()) c.fail("windows", "expected a list of [start_s, end_s]");
  for (std::size_t i = 0; i < w.size(); ++i) {
    const auto v = c.numbers_of(w[i], "windows[" + std::to_string(i) + "]", 2, 2);
    plan.windows.push_back({v[0], v[1]});
  }
  return plan;
}

HopConfig read_hop(const Fields& f) {
  f.only({"name", "rate_bps", "delay_s", "framing", "contacts", "loss", "seed"});
  HopConfig h;
  h.name = f.text("name", "", true);
  h.rate_bps = f.number("rate_bps", 0.0, -kBig, kBig, true);
  h.delay_s = f.number("delay_s", 0.0, -kBig, kBig);
  if (f.has("framing")) h.framing = read_framing(f);
  h.contacts = read_contacts(f);
  h.loss = f.number("loss", 0.0, -kBig, kBig);
  h.seed = static_cast<std::uint64_t>(f.integer("seed", 1, 0, std::numeric_limits<std::int64_t>::max()));
  return h;
}

DataClass read_class_name(const Fields& f, const std::string& key, const std::string& name) {
  auto c = parse_data_class(name);
  if (!c) f.fail(key, "unknown data class '" + name + "' (known: " + known_classes() + ")");
  return *c;
}

RelayConfig read_relay(const Fields& r) {
  r.only({"hops", "classes", "load", "time_scale", "csv_period_s", "dds_deadline_s", "chunk_bytes", "end_s",
          "with_cave"});
  RelayConfig c = default_relay_config(r.boolean("with_cave", false));
  if (r.has("hops")) {
    const YAML::Node hops = r.raw("hops");
    if (!hops.IsSequence()) r.fail("hops", "expected a list of hops");
    c.hops.clear();
    for (std::size_t i = 0; i < hops.size(); ++i)
      c.hops.push_back(read_hop(Fields(r.file(), hops[i], r.name("hops[" + std::to_string(i) + "]"))));
  }
  if (r.has("classes")) {
    const Fields cl = r.child("classes");
    for (const auto& kv : r.raw("classes")) {
      const std::string name = kv.first.as<std::string>();
      const DataClass dc = read_class_name(cl, name, name);
      const Fields f = cl.child(name);
      f.only({"priority", "deadline_s", "supersede"});
      DataClassConfig& d = c.classes[static_cast<std::size_t>(dc)];
      d.priority = static_cast<std::uint32_t>(f.integer("priority", d.priority, 0, 1000));
      d.deadline_s = f.number("deadline_s", d.deadline_s, -kBig, kBig);
      d.supersede = f.boolean("supersede", d.supersede);
    }
  }
  if (r.has("load")) {
    const YAML::Node load = r.raw("load");
    if (!load.IsSequence()) r.fail("load", "expected a list of generators");
    for (std::size_t i = 0; i < load.size(); ++i) {
      const Fields f(r.file(), load[i], r.name("load[" + std::to_string(i) + "]"));
      f.only({"class", "robot_id", "start_s", "every_s", "count", "bytes", "deadline_s"});
      LoadGenerator g;
      g.data_class = read_class_name(f, "class", f.text("class", "", true));
      g.robot_id = static_cast<std::uint32_t>(f.integer("robot_id", 1, 0, 1 << 30));
      g.start_s = f.number("start_s", 0.0, -kBig, kBig);
      g.every_s = f.number("every_s", 1.0, -kBig, kBig);
      g.count = static_cast<std::uint32_t>(f.integer("count", 1, 0, 1 << 24));
      g.bytes = static_cast<std::uint64_t>(f.integer("bytes", 1768, 0, std::int64_t{1} << 40));
      if (f.has("deadline_s")) g.deadline_s = f.number("deadline_s", 0.0, -kBig, kBig);
      c.load.push_back(g);
    }
  }
  c.time_scale = r.number("time_scale", c.time_scale, -kBig, kBig);
  c.csv_period_s = r.number("csv_period_s", c.csv_period_s, -kBig, kBig);
  c.dds_deadline_s = r.number("dds_deadline_s", c.dds_deadline_s, -kBig, kBig);
  c.chunk_bytes = static_cast<std::uint32_t>(r.integer("chunk_bytes", c.chunk_bytes, 0, 1 << 30));
  c.end_s = r.number("end_s", c.end_s, -kBig, kBig);
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    throw io::ReadError(r.file(), e.what());
  }
  return c;
}

RelayConfig from_root(const YAML::Node& root, const std::filesystem::path& file) {
  RelayConfig c;
  if (!root || !root["relay"]) {
    c = default_relay_config();
    c.validate();
  } else {
    c = read_relay(Fields(file, root["relay"], "relay"));
  }
  if (root && root["baseline"])
    c.baseline_resolution =
        Fields(file, root["baseline"], "baseline").number("resolution", c.baseline_resolution, 0.01, 10.0);
  return c;
}

}  // namespace

RelayConfig load_relay_config(const std::filesystem::path& mission_file) {
  return from_root(io::yaml::load_yaml_file(mission_file), mission_file);
}

io::SecurityFields load_relay_security(const std::filesystem::path& mission_file,
                                       const std::string& default_identity) {
  const YAML::Node root = io::yaml::load_yaml_file(mission_file);
  const Fields top(mission_file, root, "");
  return io::yaml::read_security_fields(top.child("dds").child("security"), default_identity);
}

RelayConfig parse_relay_config(const std::string& yaml_text, const std::filesystem::path& file) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw io::ReadError(file, "line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  return from_root(root, file);
}

}  // namespace speleo::relay
