#pragma once
/// @file link_model.hpp
/// @brief One robot's outgoing link in the discrete-event exploration harness: a serial line of a fixed
/// rate (bytes per second, or unlimited) that every peer hears (one transmission reaches all of them).
///
/// Timing. Accepted messages are transmitted one after the other, first come first served, at the rate:
/// a message accepted at time t starts at max(t, the previous one's end) and is delivered at its start +
/// bytes / rate. So transmitted_bytes(t) = rate x (busy time up to t) exactly, and while a backlog lasts
/// the link carries exactly rate x elapsed bytes. Unlimited: delivered at the time offered.
///
/// Disciplines.
///  - queue (the GMM keyframes: a reliable, KEEP_ALL writer): every message is accepted and waits.
///  - drop (the OG change-set packets, as a Linux `tc` token-bucket filter): a message is accepted only
///    when it fits in the queue, i.e. backlog_bytes(t) + bytes <= queue_bytes; otherwise it is dropped
///    whole and never delivered. queue_bytes stands for TBF's burst + limit.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <vector>

namespace speleo::explore {

enum class LinkDiscipline : std::uint8_t { queue, drop };

struct LinkOptions {
  double rate_bytes_per_second = std::numeric_limits<double>::infinity();  ///< infinity: unlimited
  LinkDiscipline discipline = LinkDiscipline::queue;
  double queue_bytes = 16384.0;  ///< drop discipline: backlog limit (TBF burst + limit)
  /// @throws std::invalid_argument naming the bad field.
  void validate() const;
  [[nodiscard]] bool unlimited() const {
    return rate_bytes_per_second == std::numeric_limits<double>::infinity();
  }
};

/// One message delivered to the peers.
struct Delivery {
  std::uint64_t id = 0;
  std::size_t bytes = 0;
  double offered_at = 0.0;
  double delivered_at = 0.0;
};

struct LinkStats {
  std::size_t offered_messages = 0, accepted_messages = 0, dropped_messages = 0, delivered_messages = 0;
  double offered_bytes = 0.0, dropped_bytes = 0.0, delivered_bytes = 0.0;
};

/// @brief The drop discipline as a tc tbf: a queue of max(rate x @p queue_seconds, two packets of
/// @p packet_bytes) bytes (none when the rate is unlimited). The fast mode's OG links and a robot's OG drop
/// queue (robot_agent/baseline_publisher.hpp) both use it.
[[nodiscard]] LinkOptions tbf_drop_queue(double rate_bytes_per_second, double queue_seconds,
                                         std::size_t packet_bytes);

class LinkModel {
 public:
  /// @throws std::invalid_argument when the options are invalid.
  explicit LinkModel(const LinkOptions& options = {});

  /// Offers a message of @p bytes at time @p t (not before the last offer or advance). Returns whether the
  /// link accepted it (drop discipline: false when it does not fit the queue).
  /// @throws std::invalid_argument when @p t goes back in time.
  bool offer(double t, std::size_t bytes, std::uint64_t id);
  /// Moves the clock to @p t and returns the messages delivered since the last call, in order.
  [[nodiscard]] std::vector<Delivery> advance(double t);

  /// Bytes put on the wire up to time now() (the head message's part included).
  [[nodiscard]] double transmitted_bytes() const;
  /// Accepted bytes not yet transmitted at now().
  [[nodiscard]] double backlog_bytes() const;
  [[nodiscard]] double now() const { return now_; }
  [[nodiscard]] const LinkStats& stats() const { return stats_; }
  [[nodiscard]] const LinkOptions& options() const { return options_; }

 private:
  struct InFlight {
    Delivery delivery;
    double start = 0.0;
  };
  void check_time(double t) const;

  LinkOptions options_;
  std::deque<InFlight> pending_;  // accepted, not yet delivered, in transmission order
  double busy_until_ = 0.0;       // when the last accepted message ends
  double now_ = 0.0;
  LinkStats stats_;
};

}  // namespace speleo::explore
