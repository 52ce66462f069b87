#pragma once
/// @file hop_queue.hpp
/// @brief One hop's store-and-forward queue: earliest deadline first within priority (ties: first offered),
/// newer products superseding queued older ones of classes marked `supersede`.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <tuple>
#include <vector>

#include "speleo/relay/packet.hpp"

namespace speleo::relay {

class HopQueue {
 public:
  explicit HopQueue(const RelayConfig& config) : config_(config) {}

  /// Queues @p p. Packets it supersedes (and @p p itself, when a newer product of its key was seen here
  /// before) are appended to @p superseded instead.
  void push(Packet p, std::vector<Packet>& superseded);
  /// Takes the most urgent packet, or nullopt when empty.
  [[nodiscard]] std::optional<Packet> pop();
  [[nodiscard]] bool empty() const { return queue_.empty(); }
  [[nodiscard]] std::size_t size() const { return queue_.size(); }
  [[nodiscard]] std::uint64_t bytes() const { return bytes_; }
  /// Removes and returns every packet for which @p drop holds.
  [[nodiscard]] std::vector<Packet> remove_if(const std::function<bool(const Packet&)>& drop);

 private:
  using Order = std::tuple<std::uint32_t, double, std::uint64_t>;      // priority, deadline, arrival
  using Key = std::tuple<std::uint32_t, std::uint8_t, std::uint32_t>;  // source, class, robot

  const RelayConfig& config_;
  std::map<Order, Packet> queue_;
  std::map<Key, std::uint64_t> newest_;  // newest product id seen per key (supersede classes)
  std::uint64_t bytes_ = 0;
  std::uint64_t arrivals_ = 0;
};

}  // namespace speleo::relay
