#include <sense/actuator.hpp>

#include <utility>

namespace sense {

Actuator::Actuator(const DelayBounds& delays, Element u0)
    : ca_min_(static_cast<std::size_t>(delays.ca_min)),
      ca_max_(static_cast<std::size_t>(delays.ca_max)),
      u0_(std::move(u0)),
      applied_(u0_) {}

void Actuator::arrived(std::size_t sent_at, Element action) { arrived_[sent_at] = std::move(action); }

const Element& Actuator::apply(std::size_t k) {
  // Packets too old to act any more are gone for good.
  while (!arrived_.empty() && arrived_.begin()->first + ca_max_ < k) arrived_.erase(arrived_.begin());
  for (std::size_t i = ca_min_; i <= ca_max_; ++i) {
    if (i > k) {
      applied_ = u0_;  // channel initialisation: u0 until the first action is due
      break;
    }
    if (const auto it = arrived_.find(k - i); it != arrived_.end()) {
      applied_ = it->second;
      break;
    }
  }
  return applied_;
}

}  // namespace sense
