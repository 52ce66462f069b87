/// @file realtime.cpp
/// @brief Relay, Earth station and scripted offerer in real time over DDS.

#include "speleo/relay/realtime.hpp"

#include <condition_variable>
#include <iostream>
#include <mutex>
#include <thread>

#include "speleo/idl/speleoPubSubTypes.h"
#include "speleo/idl/topics.hpp"
#include "speleo/io/atomic_file.hpp"
#include "speleo/qos/topic_endpoints.hpp"
#include "speleo/relay/earth_archive.hpp"
#include "speleo/relay/offered_load.hpp"
#include "speleo/relay/relay_chain.hpp"
#include "speleo/relay/relay_outputs.hpp"

namespace speleo::relay {
namespace {

bool stopping(const RealtimeOptions& o) {
  if (o.stop && o.stop->load()) return true;
  return o.end_s > 0.0 && o.clock.now_s() >= o.end_s;
}

/// What DDS threads hand the main loop.
struct Inbox {
  struct Item {
    bool offer = false;
    bool rejected = false;
    std::size_t hop = 0;
    Packet packet;
    double t_s = 0.0;
    std::string error;
  };
  std::mutex mutex;
  std::condition_variable ready;
  std::vector<Item> items;
  void push(Item it) {
    {
      const std::lock_guard lock(mutex);
      items.push_back(std::move(it));
    }
    ready.notify_one();
  }
};

nlohmann::json writer_json(const qos::WriterEvents& e) {
  return {{"offered_deadline_missed", e.offered_deadline_missed}, {"matched_readers", e.matched_readers}};
}
nlohmann::json reader_json(const qos::ReaderEvents& e) {
  return {{"requested_deadline_missed", e.requested_deadline_missed},
          {"matched_writers", e.matched_writers},
          {"samples_lost", e.samples_lost},
          {"samples_rejected", e.samples_rejected}};
}

}  // namespace

int run_relay_realtime(const RelayConfig& config, const RealtimeOptions& o) {
  const std::size_t n = config.hops.size();
  RelayChain chain(config, false);
  chain.set_log_hook([](const std::string& line) { std::cerr << "speleo-relay: " << line << "\n"; });
  qos::Participant participant(o.dds);
  std::vector<std::unique_ptr<HopLink>> links;
  for (const auto& h : config.hops) links.push_back(std::make_unique<HopLink>(h, config, o.dds));
  Inbox inbox;
  std::uint64_t write_failures = 0;
  chain.set_send_hook([&](std::size_t hop, const Packet& p, double start, double finish) {
    if (!links[hop]->write(to_message(p, static_cast<std::uint32_t>(hop), o.clock, start, finish))) {
      ++write_failures;
      std::cerr << "speleo-relay: hop " << config.hops[hop].name << ": DDS write failed for product "
                << p.product_id << " chunk " << p.chunk_index << "\n";
    }
  });
  std::vector<std::unique_ptr<HopReader>> readers;
  for (std::size_t h = 0; h + 1 < n; ++h) {
    const double delay = config.hops[h].delay_s;
    readers.push_back(std::make_unique<HopReader>(participant, config.hops[h], config,
                                                  [&, h, delay](const speleo::RelayPacket& m) {
                                                    Inbox::Item it;
                                                    it.hop = h + 1;
                                                    it.t_s = std::max(m.finish_s(), o.clock.now_s()) + delay;
                                                    it.packet = from_message(m);
                                                    inbox.push(std::move(it));
                                                  }));
  }
  qos::TopicReader<speleo::MapProduct, speleo::MapProductPubSubType> products(
      participant, idl::kMapProducts, [&](const speleo::MapProduct& m) {
        Inbox::Item it;
        it.offer = true;
        it.t_s = o.clock.now_s();
        ProductResult r = from_product(m, it.t_s, config);
        if (r.packet) {
          it.packet = std::move(*r.packet);
        } else {
          it.rejected = true;
          it.error = std::move(r.error);
          it.packet.product_id = m.product_id();
          it.packet.payload_bytes = m.payload().size();
        }
        inbox.push(std::move(it));
      });
  std::cerr << "speleo-relay: " << n << " hops, time scale " << config.time_scale << ", epoch "
            << o.clock.epoch_ns << " ns\n";
  std::uint64_t logged_misses = 0;
  while (!stopping(o)) {
    std::vector<Inbox::Item> items;
    {
      std::unique_lock lock(inbox.mutex);
      const double next = chain.next_event_time();
      auto until = std::chrono::system_clock::now() + std::chrono::milliseconds(20);
      if (std::isfinite(next)) until = std::min(until, o.clock.wall(next));
      inbox.ready.wait_until(lock, until, [&] { return !inbox.items.empty(); });
      items.swap(inbox.items);
    }
    for (auto& it : items) {
      if (it.rejected) {
        std::cerr << "speleo-relay: refused MapProduct " << it.packet.product_id << ": " << it.error << "\n";
        chain.reject(it.packet, it.t_s, DropReason::kInvalid);
      } else if (it.offer) {
        chain.offer(std::move(it.packet), it.t_s);
      } else {
        chain.schedule_arrival(it.hop, std::move(it.packet), it.t_s);
      }
    }
    chain.advance_to(o.clock.now_s());
    std::uint64_t misses = 0;
    for (const auto& l : links) misses += l->writer_events().offered_deadline_missed;
    if (misses > logged_misses) {
      std::cerr << "speleo-relay: DDS deadline: " << misses - logged_misses
                << " more hop-writer deadline period(s) without a sample (link idle or out of contact)\n";
      logged_misses = misses;
    }
  }
  const double end = o.end_s > 0.0 ? o.end_s : o.clock.now_s();
  chain.finish(std::max(end, chain.now()));
  nlohmann::json dds = nlohmann::json::array();
  for (std::size_t h = 0; h < n; ++h) {
    nlohmann::json j{{"name", config.hops[h].name},
                     {"flow_controller_bytes_per_s", links[h]->flow_bytes_per_second()},
                     {"writer", writer_json(links[h]->writer_events())}};
    if (h < readers.size()) j["reader"] = reader_json(readers[h]->events());
    dds.push_back(j);
  }
  write_relay_outputs(chain, o.output / "relay", "real_time", chain.now(),
                      {{"dds", dds}, {"dds_write_failures", write_failures}, {"epoch_ns", o.clock.epoch_ns}});
  std::cerr << "speleo-relay: offered " << chain.bytes_offered() << " B, last hop delivered "
            << chain.bytes_delivered() << " B\n";
  return write_failures == 0 ? 0 : 1;
}

int run_earth_realtime(const RelayConfig& config, const RealtimeOptions& o) {
  const HopConfig& last = config.hops.back();
  qos::Participant participant(o.dds);
  std::mutex mutex;
  EarthArchive archive(config.baseline_resolution);
  HopReader reader(participant, last, config, [&](const speleo::RelayPacket& m) {
    const double t = std::max(m.finish_s(), o.clock.now_s()) + last.delay_s;
    const std::lock_guard lock(mutex);
    archive.add(from_message(m), t);
  });
  std::cerr << "speleo-relay earth: listening on " << relay_hop_topic(last.name) << "\n";
  while (!stopping(o)) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const double end = o.end_s > 0.0 ? o.end_s : o.clock.now_s();
  const std::lock_guard lock(mutex);
  archive.write(o.output / "earth", end);
  nlohmann::json s = archive.summary(end);
  s["dds_reader"] = reader_json(reader.events());
  io::write_file_atomic(o.output / "earth" / "summary.json", s.dump(2) + "\n");
  std::cerr << "speleo-relay earth: received " << s["bytes_received"] << " B, " << s["products_complete"]
            << " products complete\n";
  return 0;
}

int run_offer_realtime(const RelayConfig& config, const RealtimeOptions& o) {
  qos::Participant participant(o.dds);
  qos::TopicWriter<speleo::MapProduct, speleo::MapProductPubSubType> writer(participant, idl::kMapProducts);
  const auto products = scripted_products(config, true);
  std::uint64_t failures = 0;
  for (const Product& p : products) {
    std::this_thread::sleep_until(o.clock.wall(p.offered_s));
    if (o.stop && o.stop->load()) break;
    const auto stamp = static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                      std::chrono::system_clock::now().time_since_epoch())
                                                      .count());
    for (const Packet& c : chunk_product(p, config)) {
      if (!writer.write(to_product(c, stamp))) {
        ++failures;
        std::cerr << "speleo-relay offer: write failed for product " << p.product_id << "\n";
      }
    }
  }
  std::cerr << "speleo-relay offer: " << products.size() << " products offered\n";
  while (!stopping(o)) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  return failures == 0 ? 0 : 1;
}

}  // namespace speleo::relay
