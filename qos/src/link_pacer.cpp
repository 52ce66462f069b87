/// @file link_pacer.cpp
/// @brief LinkPacer: a trailing-window byte bound plus a fixed-rate grid, on the steady clock.

#include "speleo/qos/link_pacer.hpp"

#include <stdexcept>
#include <string>
#include <thread>

namespace speleo::qos {

std::uint64_t WireCost::of(std::uint64_t payload_bytes) const {
  std::uint64_t headers = data_datagram_bytes;
  if (fragment_payload_bytes > 0 && payload_bytes > fragment_payload_bytes) {
    const std::uint64_t fragments = (payload_bytes + fragment_payload_bytes - 1) / fragment_payload_bytes;
    headers = fragments * fragment_datagram_bytes;
  }
  return payload_bytes + headers + piggyback_bytes +
         static_cast<std::uint64_t>(heartbeat_datagrams) * heartbeat_datagram_bytes;
}

WireCost WireCost::for_mtu(std::uint32_t mtu_bytes) {
  WireCost c;
  c.fragment_payload_bytes = mtu_bytes - c.fragment_datagram_bytes - c.piggyback_bytes;
  return c;
}

void LinkPacerOptions::validate() const {
  const auto refuse = [](const char* field, const char* why) {
    throw std::invalid_argument(std::string("link pacer: ") + field + " " + why);
  };
  if (!(bytes_per_second > 0.0)) refuse("bytes_per_second", "must be positive");
  if (window.count() <= 0) refuse("window", "must be positive");
  if (jitter_margin.count() < 0) refuse("jitter_margin", "must not be negative");
  if (!(grid_fraction > 0.0 && grid_fraction <= 1.0)) refuse("grid_fraction", "must be in (0, 1]");
}

LinkPacer::LinkPacer(const LinkPacerOptions& options) : options_(options) {
  options_.validate();
  window_budget_ = options_.bytes_per_second * std::chrono::duration<double>(options_.window).count();
  span_ = options_.window + options_.jitter_margin;
}

LinkPacer::Clock::time_point LinkPacer::reserve(std::uint64_t cost, Clock::time_point now) {
  const std::lock_guard lock(mutex_);
  // The grid never runs ahead of an idle link: after idle it restarts at now (no saved-up burst).
  if (!started_ || grid_ < now) grid_ = now;
  started_ = true;
  Clock::time_point at = grid_;
  const auto forget_before = [this](Clock::time_point t) {
    while (!recent_.empty() && recent_.front().at + span_ <= t) {
      in_span_ -= recent_.front().cost;
      recent_.pop_front();
    }
  };
  forget_before(at);
  if (static_cast<double>(cost) > window_budget_) {
    ++oversize_;
    if (!recent_.empty()) at = std::max(at, recent_.back().at + span_);
    forget_before(at);
  } else {
    // Wait for the oldest releases to leave the trailing span until this one fits.
    while (static_cast<double>(in_span_ + cost) > window_budget_) {
      at = std::max(at, recent_.front().at + span_);
      forget_before(at);
    }
  }
  recent_.push_back({at, cost});
  in_span_ += cost;
  released_ += cost;
  const double slot_s = static_cast<double>(cost) / (options_.bytes_per_second * options_.grid_fraction);
  grid_ = at + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(slot_s));
  return at;
}

LinkPacer::Clock::duration LinkPacer::wait_for_slot(std::uint64_t cost) {
  const Clock::time_point now = Clock::now();
  const Clock::time_point at = reserve(cost, now);
  std::this_thread::sleep_until(at);
  return at - now;
}

std::uint64_t LinkPacer::bytes_released() const {
  const std::lock_guard lock(mutex_);
  return released_;
}

std::uint64_t LinkPacer::oversize() const {
  const std::lock_guard lock(mutex_);
  return oversize_;
}

}  // namespace speleo::qos
