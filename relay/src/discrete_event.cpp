/// @file discrete_event.cpp
/// @brief The discrete-event loop.

#include "speleo/relay/discrete_event.hpp"

#include <cmath>

namespace speleo::relay {

double run_discrete_event(RelayChain& chain, const std::vector<Product>& products, double end_s) {
  const bool bounded = end_s > 0.0;
  std::size_t next = 0;
  double t = 0.0;
  while (true) {
    const double offer_t = next < products.size() ? products[next].offered_s : INFINITY;
    const double event_t = chain.next_event_time();
    const double step = std::min(offer_t, event_t);
    if (!std::isfinite(step) || (bounded && step > end_s)) break;
    t = step;
    if (offer_t <= event_t) {
      // Every event before t has run; those at t (a dispatch among them) wait until every offer at t is in.
      for (auto& p : chunk_product(products[next], chain.config())) chain.offer(std::move(p), t);
      ++next;
    } else {
      chain.advance_to(t);
    }
  }
  const double stop = bounded ? end_s : std::max(t, chain.now());
  chain.finish(stop);
  return stop;
}

}  // namespace speleo::relay
