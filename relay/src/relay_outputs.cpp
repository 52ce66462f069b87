/// @file relay_outputs.cpp
/// @brief summary.json, CSV series, PNG plots.

#include "speleo/relay/relay_outputs.hpp"

#include <sstream>

#include "speleo/baselines/line_plot.hpp"
#include "speleo/io/atomic_file.hpp"

namespace speleo::relay {
namespace {

nlohmann::json by_reason(const std::array<std::uint64_t, kDropReasonCount>& b) {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t r = 0; r < kDropReasonCount; ++r)
    j[std::string(to_string(static_cast<DropReason>(r)))] = b[r];
  return j;
}

const std::array<std::array<std::uint8_t, 3>, 6> kColours = {
    {{31, 119, 180}, {214, 39, 40}, {44, 160, 44}, {148, 103, 189}, {255, 127, 14}, {0, 0, 0}}};

void plots(const RelayChain& chain, const std::filesystem::path& dir) {
  baselines::LinePlot queue{"relay queue depth", "mission time s", "queued kB", false, {}, 720, 480};
  baselines::LinePlot sent{"delivered vs capacity", "mission time s", "cumulative MB", false, {}, 720, 480};
  baselines::LinePlot miss{"deadline misses", "mission time s", "cumulative misses", false, {}, 720, 480};
  for (std::size_t h = 0; h < chain.series().size(); ++h) {
    const auto& rows = chain.series()[h];
    const std::string& name = chain.config().hops[h].name;
    baselines::PlotSeries q{name, kColours[h % kColours.size()], {}, {}};
    baselines::PlotSeries d{name + " delivered", kColours[h % kColours.size()], {}, {}};
    baselines::PlotSeries c{name + " capacity", kColours[(h + 3) % kColours.size()], {}, {}};
    baselines::PlotSeries m{name, kColours[h % kColours.size()], {}, {}};
    double cd = 0.0, cc = 0.0, cm = 0.0;
    for (const auto& r : rows) {
      cd += static_cast<double>(r.delivered_bytes);
      cc += r.capacity_bytes;
      cm += static_cast<double>(r.deadline_misses);
      q.x.push_back(r.t_s);
      q.y.push_back(static_cast<double>(r.queue_bytes) / 1e3);
      d.x.push_back(r.t_s);
      d.y.push_back(cd / 1e6);
      c.x.push_back(r.t_s);
      c.y.push_back(cc / 1e6);
      m.x.push_back(r.t_s);
      m.y.push_back(cm);
    }
    if (rows.empty()) continue;
    queue.series.push_back(std::move(q));
    sent.series.push_back(std::move(d));
    sent.series.push_back(std::move(c));
    miss.series.push_back(std::move(m));
  }
  if (queue.series.empty()) return;
  baselines::write_line_plot_png(queue, dir / "queue.png");
  baselines::write_line_plot_png(sent, dir / "delivered.png");
  baselines::write_line_plot_png(miss, dir / "misses.png");
}

}  // namespace

nlohmann::json relay_summary(const RelayChain& chain, std::string_view mode, double end_s) {
  nlohmann::json j;
  j["mode"] = mode;
  j["end_s"] = end_s;
  j["time_scale"] = chain.config().time_scale;
  std::uint64_t dropped = 0, queued = 0, transit = 0, misses = 0;
  std::array<std::uint64_t, kDropReasonCount> reasons{};
  nlohmann::json hops = nlohmann::json::array();
  for (std::size_t h = 0; h < chain.stats().size(); ++h) {
    const HopStats& s = chain.stats()[h];
    const HopConfig& c = chain.config().hops[h];
    dropped += s.dropped_total();
    queued += s.queued_bytes;
    transit += s.in_transit_bytes;
    misses += s.deadline_misses;
    for (std::size_t r = 0; r < kDropReasonCount; ++r) reasons[r] += s.dropped_bytes[r];
    hops.push_back(
        {{"name", c.name},
         {"rate_bps", c.rate_bps},
         {"delay_s", c.delay_s},
         {"framing", c.framing.name},
         {"bytes_offered", s.offered_bytes},
         {"bytes_delivered", s.delivered_bytes},
         {"bytes_dropped", s.dropped_total()},
         {"deadline_misses", s.deadline_misses},
         {"bytes_queued", s.queued_bytes},
         {"bytes_in_transit", s.in_transit_bytes},
         {"wire_bytes", s.wire_bytes},
         {"delivered_wire_bytes", s.delivered_wire_bytes},
         {"busy_capacity_bytes", s.busy_capacity_bytes},
         {"goodput_busy",
          s.busy_capacity_bytes > 0 ? static_cast<double>(s.wire_bytes) / s.busy_capacity_bytes : 0.0},
         {"packets_offered", s.packets_offered},
         {"packets_delivered", s.packets_delivered},
         {"packets_dropped", s.packets_dropped},
         {"dropped_by_reason", by_reason(s.dropped_bytes)}});
  }
  reasons[static_cast<std::size_t>(DropReason::kInvalid)] += chain.bytes_rejected();
  j["bytes_offered"] = chain.bytes_offered() + chain.bytes_rejected();
  j["bytes_delivered"] = chain.bytes_delivered();
  j["bytes_dropped"] = dropped + chain.bytes_rejected();
  j["bytes_queued"] = queued;
  j["bytes_in_transit"] = transit;
  j["dropped_by_reason"] = by_reason(reasons);
  j["deadline_misses"] = misses;
  j["late_deliveries"] = chain.late_deliveries();
  j["hops"] = std::move(hops);
  return j;
}

void write_relay_outputs(const RelayChain& chain, const std::filesystem::path& dir, std::string_view mode,
                         double end_s, const nlohmann::json& extra) {
  std::filesystem::create_directories(dir);
  nlohmann::json summary = relay_summary(chain, mode, end_s);
  for (const auto& [k, v] : extra.items()) summary[k] = v;
  io::write_file_atomic(dir / "summary.json", summary.dump(2) + "\n");
  for (std::size_t h = 0; h < chain.series().size(); ++h) {
    std::ostringstream csv;
    csv << "t_s,queue_bytes,offered_bytes,delivered_bytes,capacity_bytes,dropped_bytes,deadline_misses,"
           "delivered_wire_bytes\n";
    csv.precision(12);
    for (const auto& r : chain.series()[h]) {
      csv << r.t_s << ',' << r.queue_bytes << ',' << r.offered_bytes << ',' << r.delivered_bytes << ','
          << r.capacity_bytes << ',' << r.dropped_bytes << ',' << r.deadline_misses << ','
          << r.delivered_wire_bytes << '\n';
    }
    io::write_file_atomic(dir / ("hop-" + chain.config().hops[h].name + ".csv"), csv.str());
  }
  std::ostringstream del, drop;
  del.precision(12);
  drop.precision(12);
  del << "uid,product_id,chunk_index,class,bytes,t_s,late\n";
  for (const auto& e : chain.deliveries())
    del << e.uid << ',' << e.product_id << ',' << e.chunk_index << ',' << to_string(e.data_class) << ','
        << e.bytes << ',' << e.t_s << ',' << (e.late ? 1 : 0) << '\n';
  drop << "uid,product_id,chunk_index,class,bytes,t_s,hop,reason\n";
  for (const auto& e : chain.drops())
    drop << e.uid << ',' << e.product_id << ',' << e.chunk_index << ',' << to_string(e.data_class) << ','
         << e.bytes << ',' << e.t_s << ',' << e.hop << ',' << to_string(e.reason) << '\n';
  io::write_file_atomic(dir / "deliveries.csv", del.str());
  io::write_file_atomic(dir / "drops.csv", drop.str());
  plots(chain, dir);
}

}  // namespace speleo::relay
