#pragma once
// Translates between Elements of a Space (grid indices per axis) and the bit
// vectors / bulk keys of the space's BDD variables in level order.
#include "detail/bdd_walk.hpp"

#include <sense/layout.hpp>
#include <sense/set.hpp>

#include <cstdint>
#include <vector>

namespace sense::detail {

class SpaceCodec {
 public:
  SpaceCodec(const Layout& layout, const Space& space);

  const std::vector<int>& sorted_vars() const noexcept { return sorted_vars_; }
  std::size_t components() const noexcept { return components_.size(); }
  std::uint64_t size(std::size_t component) const noexcept { return components_[component].size; }

  // Element from a minterm (one byte per sorted variable); false if some
  // component holds an invalid code.
  bool decode(const std::vector<std::uint8_t>& bits, Element& out) const;
  // The bulk key of a component's value, to be OR-ed over all components.
  Key key_part(std::size_t component, std::uint64_t value) const noexcept;
  Key key(const Element& e) const noexcept;

 private:
  struct Component {
    std::uint64_t size = 0;
    std::vector<int> position_of_bit;  // bit j (weight 2^j) -> position in sorted_vars
  };
  std::vector<int> sorted_vars_;
  std::vector<Component> components_;
};

}  // namespace sense::detail
