/// @file hop_queue.cpp
/// @brief EDF within priority, with supersession.

#include "speleo/relay/hop_queue.hpp"

namespace speleo::relay {

std::string_view to_string(DropReason r) {
  switch (r) {
    case DropReason::kSuperseded:
      return "superseded";
    case DropReason::kDeadlineUnreachable:
      return "deadline_unreachable";
    case DropReason::kInvalid:
      return "invalid";
  }
  return "?";
}

void HopQueue::push(Packet p, std::vector<Packet>& superseded) {
  if (config_.of(p.data_class).supersede) {
    const Key key{p.source_id, static_cast<std::uint8_t>(p.data_class), p.robot_id};
    auto [it, fresh] = newest_.try_emplace(key, p.product_id);
    if (!fresh && it->second > p.product_id) {
      superseded.push_back(std::move(p));
      return;
    }
    if (!fresh && it->second < p.product_id) {
      it->second = p.product_id;
      const std::uint64_t newest = p.product_id;
      for (auto& old : remove_if([&](const Packet& q) {
             return q.source_id == p.source_id && q.data_class == p.data_class && q.robot_id == p.robot_id &&
                    q.product_id < newest;
           })) {
        superseded.push_back(std::move(old));
      }
    }
  }
  bytes_ += p.payload_bytes;
  const Order order{p.priority, p.deadline_s, arrivals_++};
  queue_.emplace(order, std::move(p));
}

std::optional<Packet> HopQueue::pop() {
  if (queue_.empty()) return std::nullopt;
  auto node = queue_.extract(queue_.begin());
  bytes_ -= node.mapped().payload_bytes;
  return std::move(node.mapped());
}

std::vector<Packet> HopQueue::remove_if(const std::function<bool(const Packet&)>& drop) {
  std::vector<Packet> out;
  for (auto it = queue_.begin(); it != queue_.end();) {
    if (drop(it->second)) {
      bytes_ -= it->second.payload_bytes;
      out.push_back(std::move(it->second));
      it = queue_.erase(it);
    } else {
      ++it;
    }
  }
  return out;
}

}  // namespace speleo::relay
