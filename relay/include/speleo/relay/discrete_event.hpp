#pragma once
/// @file discrete_event.hpp
/// @brief The fast clock: offers and chain events in time order, no waiting.

#include <vector>

#include "speleo/relay/offered_load.hpp"
#include "speleo/relay/relay_chain.hpp"

namespace speleo::relay {

/// @brief Offers @p products (in offer order) to @p chain (internal transport) and runs it until nothing
/// is left to do, or until @p end_s when it is positive. Closes the books (finish) and returns the end time.
double run_discrete_event(RelayChain& chain, const std::vector<Product>& products, double end_s = 0.0);

}  // namespace speleo::relay
