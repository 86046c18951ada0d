#include <sense/error.hpp>
#include <sense/grid.hpp>
#include <sense/ncs_state.hpp>

#include <fmt/format.h>

#include <charconv>
#include <cmath>

namespace sense {
namespace {

std::string trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return std::string(s);
}

std::vector<std::string> split_on(std::string_view text, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t at = text.find(sep, start);
    out.push_back(trim(text.substr(start, at == std::string_view::npos ? std::string_view::npos : at - start)));
    if (at == std::string_view::npos) break;
    start = at + 1;
  }
  return out;
}

}  // namespace

NcsStateCodec::NcsStateCodec(std::shared_ptr<const Layout> layout, const NcsStructure& s) : layout_(std::move(layout)) {
  std::size_t offset = 0;
  for (std::size_t slot : s.state) {
    space_.push_back({slot, Copy::current});
    entries_.push_back({slot, offset, std::nullopt, false});
    if (slot == s.plant_state) plant_offset_ = offset, plant_slot_ = slot;
    offset += layout_->slot(slot).grid.dimension();
  }
  width_ = offset;
  for (const SlotDeclaration& d : s.slots) {
    if (d.role != SlotRole::packet_flag) continue;
    Entry* flag = nullptr;
    Entry* target = nullptr;
    for (Entry& e : entries_) {
      if (e.slot == d.slot) flag = &e;
      if (e.slot == *d.flagged) target = &e;
    }
    if (!flag || !target) throw Error("a flag slot or the slot it flags is not part of the state");
    flag->is_flag = true;
    target->flag = flag->offset;
  }
}

std::vector<std::string> NcsStateCodec::written_slots() const {
  std::vector<std::string> out;
  for (const Entry& e : entries_) {
    if (!e.is_flag) out.push_back(layout_->slot(e.slot).name);
  }
  return out;
}

std::string NcsStateCodec::format(const Element& x) const {
  std::string out;
  for (const Entry& e : entries_) {
    if (e.is_flag) continue;
    const Slot& slot = layout_->slot(e.slot);
    std::string text;
    if (e.flag && x.at(*e.flag) == 1) {
      text = "q";
    } else {
      for (std::size_t a = 0; a < slot.grid.dimension(); ++a) {
        text += (a ? ", " : "") + format_value(slot.grid.axis(a).value(x.at(e.offset + a)));
      }
      text = "(" + text + ")";
    }
    out += (out.empty() ? "" : "  ") + slot.name + " = " + text;
  }
  return out;
}

std::string NcsStateCodec::text(const Element& x) const {
  std::string out;
  for (const Entry& e : entries_) {
    if (e.is_flag) continue;
    const Slot& slot = layout_->slot(e.slot);
    std::string values;
    if (e.flag && x.at(*e.flag) == 1) {
      values = "q";
    } else {
      for (std::size_t a = 0; a < slot.grid.dimension(); ++a)
        values += (a ? "," : "") + format_value(slot.grid.axis(a).value(x.at(e.offset + a)));
    }
    out += (out.empty() ? "" : "/") + values;
  }
  return out;
}

nlohmann::json NcsStateCodec::to_json(const Element& x) const {
  nlohmann::json out = nlohmann::json::object();
  for (const Entry& e : entries_) {
    if (e.is_flag) continue;
    const Slot& slot = layout_->slot(e.slot);
    if (e.flag && x.at(*e.flag) == 1) {
      out[slot.name] = "q";
      continue;
    }
    nlohmann::json values = nlohmann::json::array();
    for (std::size_t a = 0; a < slot.grid.dimension(); ++a)
      values.push_back(slot.grid.axis(a).value(x.at(e.offset + a)));
    out[slot.name] = values;
  }
  return out;
}

Element NcsStateCodec::parse(std::string_view text) const {
  const std::vector<std::string> parts = split_on(text, '/');
  const std::vector<std::string> names = written_slots();
  if (parts.size() != names.size()) {
    std::string expected;
    for (const std::string& n : names) expected += (expected.empty() ? "" : "/") + n;
    throw Error(fmt::format("state '{}' has {} slots; this model's states are written {} (values separated by ',', "
                            "q for a slot without a packet yet)",
                            text, parts.size(), expected),
                ErrorCategory::usage);
  }
  Element out(width_, 0);
  std::size_t part = 0;
  for (const Entry& e : entries_) {
    if (e.is_flag) continue;
    const Slot& slot = layout_->slot(e.slot);
    const std::string& p = parts[part++];
    if (p == "q") {
      if (!e.flag)
        throw Error(fmt::format("slot {} cannot be q (only state slots that wait for a packet can)", slot.name));
      out[*e.flag] = 1;
      continue;  // a flagged slot holds cell 0
    }
    const std::vector<std::string> values = split_on(p, ',');
    if (values.size() != slot.grid.dimension()) {
      throw Error(fmt::format("slot {} of state '{}' has {} values, its grid has {} dimensions", slot.name, text,
                              values.size(), slot.grid.dimension()),
                  ErrorCategory::usage);
    }
    for (std::size_t a = 0; a < values.size(); ++a) {
      double v = 0;
      const auto [end, ec] = std::from_chars(values[a].data(), values[a].data() + values[a].size(), v);
      if (ec != std::errc() || end != values[a].data() + values[a].size()) {
        throw Error(fmt::format("slot {} of state '{}': '{}' is not a number", slot.name, text, values[a]),
                    ErrorCategory::usage);
      }
      const Axis& axis = slot.grid.axis(a);
      const double k = std::round((v - axis.first) / axis.eta);
      if (!(k >= 0 && k < static_cast<double>(axis.points))) {
        throw Error(fmt::format("slot {} of state '{}': {} lies outside the grid [{}, {}] of axis {}", slot.name, text,
                                values[a], format_value(axis.first), format_value(axis.last()), a));
      }
      const std::uint64_t idx = static_cast<std::uint64_t>(k);
      if (std::abs(axis.value(idx) - v) > 1e-9 * axis.eta) {
        throw Error(fmt::format("slot {} of state '{}': {} is not a grid point of axis {} (nearest: {})", slot.name,
                                text, values[a], a, format_value(axis.value(idx))));
      }
      out[e.offset + a] = idx;
    }
  }
  return out;
}

std::vector<double> NcsStateCodec::plant_state(const Element& x) const {
  const Slot& slot = layout_->slot(plant_slot_);
  std::vector<double> out;
  for (std::size_t a = 0; a < slot.grid.dimension(); ++a)
    out.push_back(slot.grid.axis(a).value(x.at(plant_offset_ + a)));
  return out;
}

}  // namespace sense
