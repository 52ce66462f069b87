/// @file relay_chain.cpp
/// @brief The scheduler: events, dispatch (EDF within priority), drops, accounting, CSV samples.

#include "speleo/relay/relay_chain.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "speleo/relay/framing.hpp"

namespace speleo::relay {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

RelayChain::RelayChain(RelayConfig config, bool internal_transport)
    : config_(std::move(config)), internal_(internal_transport) {
  config_.validate();
  const std::size_t n = config_.hops.size();
  for (const auto& h : config_.hops) {
    timelines_.emplace_back(h);
    queues_.emplace_back(config_);
  }
  state_.resize(n);
  for (std::size_t i = 0; i < n; ++i) state_[i].rng.seed(config_.hops[i].seed);
  stats_.resize(n);
  at_last_sample_.resize(n);
  series_.resize(n);
  next_sample_ = config_.csv_period_s;
}

std::uint64_t RelayChain::bytes_delivered() const {
  return internal_ ? earth_bytes_ : stats_.back().delivered_bytes;
}

void RelayChain::push_event(double t, Kind kind, std::size_t hop, std::size_t slot) {
  events_.push(Event{t, seq_++, kind, hop, slot});
}

double RelayChain::next_event_time() const {
  return events_.empty() ? kInf : events_.top().t;
}

void RelayChain::offer(Packet p, double t_s) {
  const double t = std::max(t_s, now_);
  sample_until(t);
  now_ = t;
  offered_ += p.payload_bytes;
  p.offered_s = t;
  arrive(0, std::move(p), t);
}

void RelayChain::reject(const Packet& p, double t_s, DropReason reason) {
  rejected_ += p.payload_bytes;
  drops_.push_back(PacketEvent{p.uid, p.product_id, p.chunk_index, 0, p.data_class, p.payload_bytes,
                               std::max(t_s, now_), false, reason});
}

void RelayChain::schedule_arrival(std::size_t hop, Packet p, double t_s) {
  std::size_t slot;
  if (!free_slots_.empty()) {
    slot = free_slots_.back();
    free_slots_.pop_back();
    parked_[slot] = std::move(p);
  } else {
    slot = parked_.size();
    parked_.push_back(std::move(p));
  }
  push_event(std::max(t_s, now_), Kind::kArrive, hop, slot);
}

void RelayChain::advance_to(double t_s) {
  while (!events_.empty() && events_.top().t <= t_s) {
    const Event e = events_.top();
    events_.pop();
    sample_until(e.t);
    now_ = std::max(now_, e.t);
    handle(e);
  }
  sample_until(t_s);
  now_ = std::max(now_, t_s);
}

void RelayChain::handle(const Event& e) {
  switch (e.kind) {
    case Kind::kTxDone: {
      HopState& s = state_[e.hop];
      HopStats& st = stats_[e.hop];
      s.busy = false;
      Packet p = std::move(s.sending);
      st.queued_bytes -= p.payload_bytes;
      st.delivered_bytes += p.payload_bytes;
      st.delivered_wire_bytes += s.sending_wire;
      ++st.packets_delivered;
      st.in_transit_bytes += p.payload_bytes;
      if (internal_) schedule_arrival(e.hop + 1, std::move(p), e.t + config_.hops[e.hop].delay_s);
      request_dispatch(e.hop, e.t);
      break;
    }
    case Kind::kArrive: {
      Packet p = std::move(parked_[e.slot]);
      free_slots_.push_back(e.slot);
      stats_[e.hop - 1].in_transit_bytes -= p.payload_bytes;
      arrive(e.hop, std::move(p), e.t);
      break;
    }
    case Kind::kWake:
      state_[e.hop].wake_pending = false;
      try_dispatch(e.hop, e.t);
      break;
  }
}

void RelayChain::arrive(std::size_t hop, Packet p, double t) {
  if (hop == config_.hops.size()) {  // Earth
    earth_bytes_ += p.payload_bytes;
    const bool late = t > p.deadline_s;
    if (late) {
      ++late_;
      ++stats_.back().deadline_misses;
      std::ostringstream m;
      m << "deadline miss: product " << p.product_id << " chunk " << p.chunk_index << " ("
        << to_string(p.data_class) << ") reached Earth at " << t << " s, deadline " << p.deadline_s << " s";
      log(m.str());
    }
    deliveries_.push_back(PacketEvent{p.uid, p.product_id, p.chunk_index, static_cast<std::uint32_t>(hop),
                                      p.data_class, p.payload_bytes, t, late, DropReason::kSuperseded});
    if (deliver_) deliver_(p, t);
    return;
  }
  HopStats& st = stats_[hop];
  st.offered_bytes += p.payload_bytes;
  ++st.packets_offered;
  st.queued_bytes += p.payload_bytes;
  mark_busy(hop, t);
  std::vector<Packet> superseded;
  queues_[hop].push(std::move(p), superseded);
  for (auto& q : superseded) {
    st.queued_bytes -= q.payload_bytes;
    drop(hop, std::move(q), t, DropReason::kSuperseded);
  }
  request_dispatch(hop, t);
}

void RelayChain::request_dispatch(std::size_t hop, double t) {
  // Dispatch as an event at t, so that every packet arriving at the same instant is queued before the
  // hop picks the most urgent one.
  HopState& s = state_[hop];
  if (s.busy || s.wake_pending) return;
  s.wake_pending = true;
  push_event(t, Kind::kWake, hop);
}

void RelayChain::mark_busy(std::size_t hop, double t) {
  if (state_[hop].busy_since < 0.0) state_[hop].busy_since = t;
}

void RelayChain::drop(std::size_t hop, Packet p, double t, DropReason reason) {
  HopStats& st = stats_[hop];
  st.dropped_bytes[static_cast<std::size_t>(reason)] += p.payload_bytes;
  ++st.packets_dropped;
  if (reason == DropReason::kDeadlineUnreachable) {
    ++st.deadline_misses;
    std::ostringstream m;
    m << "deadline miss: product " << p.product_id << " chunk " << p.chunk_index << " ("
      << to_string(p.data_class) << ") dropped at hop " << config_.hops[hop].name << " at " << t
      << " s: cannot reach Earth before " << p.deadline_s << " s";
    log(m.str());
  }
  drops_.push_back(PacketEvent{p.uid, p.product_id, p.chunk_index, static_cast<std::uint32_t>(hop),
                               p.data_class, p.payload_bytes, t, false, reason});
}

double RelayChain::earliest_delivery(std::size_t hop, const Packet& p, double t_s) const {
  double t = t_s;
  for (std::size_t i = hop; i < config_.hops.size(); ++i) {
    t = timelines_[i].finish_time(t,
                                  static_cast<double>(wire_bytes(config_.hops[i].framing, p.payload_bytes)));
    t += config_.hops[i].delay_s;
  }
  return t;
}

std::uint64_t RelayChain::draw_wire_bytes(std::size_t hop, std::uint64_t payload) {
  const HopConfig& h = config_.hops[hop];
  const std::uint64_t once = wire_bytes(h.framing, payload);
  if (h.loss <= 0.0) return once;
  // Each packet is sent again until it gets through (ARQ); a resend costs the packet's full size.
  HopState& s = state_[hop];
  const std::uint64_t packets = packet_count(h.framing, payload);
  const std::uint64_t full =
      std::min<std::uint64_t>(payload, h.framing.max_payload_bytes) + h.framing.header_bytes;
  std::uint64_t extra = 0;
  for (std::uint64_t k = 0; k < packets; ++k) {
    while (s.uniform(s.rng) < h.loss) extra += full;
  }
  return once + extra;
}

void RelayChain::try_dispatch(std::size_t hop, double t) {
  HopState& s = state_[hop];
  HopStats& st = stats_[hop];
  if (s.busy) return;
  if (queues_[hop].empty()) {
    if (s.busy_since >= 0.0) {
      st.busy_capacity_bytes += timelines_[hop].capacity_bytes(s.busy_since, t);
      s.busy_since = -1.0;
    }
    return;
  }
  if (!timelines_[hop].up(t)) {
    if (!s.wake_pending) {
      const double up = timelines_[hop].next_up(t);
      if (std::isfinite(up)) {
        s.wake_pending = true;
        push_event(up, Kind::kWake, hop);
      }
    }
    return;
  }
  while (auto p = queues_[hop].pop()) {
    if (earliest_delivery(hop, *p, t) > p->deadline_s) {
      st.queued_bytes -= p->payload_bytes;
      drop(hop, std::move(*p), t, DropReason::kDeadlineUnreachable);
      continue;
    }
    const std::uint64_t wire = draw_wire_bytes(hop, p->payload_bytes);
    const double finish = timelines_[hop].finish_time(t, static_cast<double>(wire));
    st.wire_bytes += wire;
    s.busy = true;
    s.sending = std::move(*p);
    s.sending_wire = wire;
    if (send_) send_(hop, s.sending, t, finish);
    push_event(finish, Kind::kTxDone, hop);
    return;
  }
  try_dispatch(hop, t);  // everything was dropped: close the busy interval
}

void RelayChain::sample_until(double t) {
  while (next_sample_ <= t) {
    for (std::size_t h = 0; h < stats_.size(); ++h) {
      const HopStats& now = stats_[h];
      HopStats& was = at_last_sample_[h];
      series_[h].push_back(HopSample{
          next_sample_, now.queued_bytes, now.offered_bytes - was.offered_bytes,
          now.delivered_bytes - was.delivered_bytes, timelines_[h].capacity_bytes(last_sample_, next_sample_),
          now.dropped_total() - was.dropped_total(), now.deadline_misses - was.deadline_misses,
          now.delivered_wire_bytes - was.delivered_wire_bytes});
      was = now;
    }
    last_sample_ = next_sample_;
    next_sample_ += config_.csv_period_s;
  }
}

void RelayChain::finish(double t_s) {
  advance_to(t_s);
  if (last_sample_ < t_s) {  // a last, partial row
    next_sample_ = t_s;
    sample_until(t_s);
  }
  for (std::size_t h = 0; h < state_.size(); ++h) {
    if (state_[h].busy_since >= 0.0) {
      stats_[h].busy_capacity_bytes += timelines_[h].capacity_bytes(state_[h].busy_since, t_s);
      state_[h].busy_since = t_s;
    }
  }
}

}  // namespace speleo::relay
