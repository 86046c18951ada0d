#pragma once
// The actuator at the plant (docs/simulation.md, "The network"): it applies an
// action at a sampling instant, at least ca_min and at most ca_max periods after
// the controller sent it (packets carry their send step), the newest one that
// has arrived; with none it holds its input. While the channel initialises (the
// window ca_min..ca_max reaches before step 0) it applies u0, as the model's
// initial input slots say. simulate's network and the ns-3 co-simulation both
// drive this one object, so the two cannot disagree on what reaches the plant.
#include <sense/delay_bounds.hpp>
#include <sense/export.hpp>
#include <sense/set.hpp>

#include <cstddef>
#include <map>

namespace sense {

class SENSE_API Actuator {
 public:
  Actuator(const DelayBounds& delays, Element u0);

  // An action packet sent at step `sent_at` has arrived (before the instant it may act at).
  void arrived(std::size_t sent_at, Element action);
  // The input applied from sampling instant k on (k increasing, once per instant).
  const Element& apply(std::size_t k);
  // Whether a packet sent at `sent_at` that arrives by instant `k` can still be applied.
  bool still_applicable(std::size_t sent_at, std::size_t k) const noexcept { return k <= sent_at + ca_max_; }

 private:
  std::size_t ca_min_, ca_max_;
  Element u0_, applied_;
  std::map<std::size_t, Element> arrived_;  // by send step, newest last
};

}  // namespace sense
