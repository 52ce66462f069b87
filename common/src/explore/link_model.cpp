#include "speleo/explore/link_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace speleo::explore {

void LinkOptions::validate() const {
  if (!(rate_bytes_per_second > 0.0)) {
    throw std::invalid_argument("link: rate_bytes_per_second must be > 0 (infinity: unlimited)");
  }
  if (!(std::isfinite(queue_bytes) && queue_bytes >= 0.0)) {
    throw std::invalid_argument("link: queue_bytes must be finite and >= 0");
  }
}

LinkOptions tbf_drop_queue(double rate_bytes_per_second, double queue_seconds, std::size_t packet_bytes) {
  LinkOptions o;
  o.rate_bytes_per_second = rate_bytes_per_second;
  o.discipline = LinkDiscipline::drop;
  o.queue_bytes = o.unlimited() ? 0.0
                                : std::max(rate_bytes_per_second * queue_seconds,
                                           2.0 * static_cast<double>(packet_bytes));
  return o;
}

LinkModel::LinkModel(const LinkOptions& options) : options_((options.validate(), options)) {}

void LinkModel::check_time(double t) const {
  if (!(t >= now_) || !std::isfinite(t)) {
    throw std::invalid_argument("link: time " + std::to_string(t) + " before the link's clock " +
                                std::to_string(now_));
  }
}

double LinkModel::backlog_bytes() const {
  if (options_.unlimited()) return 0.0;
  return std::max(0.0, busy_until_ - now_) * options_.rate_bytes_per_second;
}

bool LinkModel::offer(double t, std::size_t bytes, std::uint64_t id) {
  check_time(t);
  now_ = t;
  ++stats_.offered_messages;
  stats_.offered_bytes += static_cast<double>(bytes);
  const double b = static_cast<double>(bytes);
  if (options_.discipline == LinkDiscipline::drop && !options_.unlimited() &&
      backlog_bytes() + b > options_.queue_bytes) {
    ++stats_.dropped_messages;
    stats_.dropped_bytes += b;
    return false;
  }
  ++stats_.accepted_messages;
  InFlight m;
  m.delivery = {id, bytes, t, t};
  if (!options_.unlimited()) {
    m.start = std::max(t, busy_until_);
    m.delivery.delivered_at = m.start + b / options_.rate_bytes_per_second;
    busy_until_ = m.delivery.delivered_at;
  } else {
    m.start = t;
  }
  pending_.push_back(m);
  return true;
}

std::vector<Delivery> LinkModel::advance(double t) {
  check_time(t);
  now_ = t;
  std::vector<Delivery> out;
  while (!pending_.empty() && pending_.front().delivery.delivered_at <= t) {
    out.push_back(pending_.front().delivery);
    stats_.delivered_bytes += static_cast<double>(out.back().bytes);
    ++stats_.delivered_messages;
    pending_.pop_front();
  }
  return out;
}

double LinkModel::transmitted_bytes() const {
  double bytes = stats_.delivered_bytes;
  for (const InFlight& m : pending_) {  // in transmission order: stop at the first not yet started
    if (options_.unlimited() || m.delivery.delivered_at <= now_) {
      bytes += static_cast<double>(m.delivery.bytes);
      continue;
    }
    if (m.start < now_) bytes += (now_ - m.start) * options_.rate_bytes_per_second;
    break;
  }
  return bytes;
}

}  // namespace speleo::explore
