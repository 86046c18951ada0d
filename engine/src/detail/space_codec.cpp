#include "detail/space_codec.hpp"

#include <sense/error.hpp>

namespace sense::detail {

SpaceCodec::SpaceCodec(const Layout& layout, const Space& space) {
  const std::vector<int> vars = layout.vars(space);
  sorted_vars_ = sort_by_level(vars);
  if (sorted_vars_.size() != vars.size()) throw Error("a space lists a slot copy twice", ErrorCategory::internal);
  const std::vector<int> pos = positions_by_level(sorted_vars_);
  for (const SlotRef& ref : space) {
    for (const Domain& d : layout.slot(ref.slot).domains) {
      Component c;
      c.size = d.size;
      for (int v : d.vars(ref.copy)) c.position_of_bit.push_back(pos[static_cast<std::size_t>(bdd_var2level(v))]);
      components_.push_back(std::move(c));
    }
  }
}

bool SpaceCodec::decode(const std::vector<std::uint8_t>& bits, Element& out) const {
  out.resize(components_.size());
  for (std::size_t c = 0; c < components_.size(); ++c) {
    std::uint64_t value = 0;
    const auto& p = components_[c].position_of_bit;
    for (std::size_t j = 0; j < p.size(); ++j) value |= std::uint64_t{bits[static_cast<std::size_t>(p[j])]} << j;
    if (value >= components_[c].size) return false;
    out[c] = value;
  }
  return true;
}

Key SpaceCodec::key_part(std::size_t component, std::uint64_t value) const noexcept {
  const int n = static_cast<int>(sorted_vars_.size());
  const auto& p = components_[component].position_of_bit;
  Key k = 0;
  for (std::size_t j = 0; j < p.size(); ++j) {
    if ((value >> j) & 1) k |= Key{1} << (n - 1 - p[j]);
  }
  return k;
}

Key SpaceCodec::key(const Element& e) const noexcept {
  Key k = 0;
  for (std::size_t c = 0; c < components_.size(); ++c) k |= key_part(c, e[c]);
  return k;
}

}  // namespace sense::detail
