#include <sense/codegen_vectors.hpp>
#include <sense/error.hpp>

#include "detail/bdd_walk.hpp"
#include "detail/space_codec.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <ostream>
#include <random>

namespace sense {
namespace {

// Draws elements of a set (over a space of the controller) uniformly.
class ElementSampler {
 public:
  ElementSampler(const Layout& layout, const Space& space, const bdd& f)
      : codec_(layout, space), sampler_(f, codec_.sorted_vars()) {}
  bool empty() const noexcept { return sampler_.empty(); }
  Element draw(std::mt19937_64& rng) const {
    Element e;
    // Sets hold valid codes only, so every draw decodes.
    if (!codec_.decode(sampler_.sample(rng), e))
      throw Error("internal: sampled an invalid code", ErrorCategory::internal);
    return e;
  }

 private:
  detail::SpaceCodec codec_;
  detail::MintermSampler sampler_;
};

std::size_t state_axes(const CodegenModel& m) {
  std::size_t n = 0;
  for (const CodegenSlot& s : m.slots) n += s.axes.size();
  return n;
}

// A state outside the domain: uniform over the grid, flagged slots at cell 0.
std::vector<Element> outside_states(const CodegenModel& m, std::size_t count, std::mt19937_64& rng) {
  const Controller& c = *m.admissible;
  const Set domain(c.layout, c.state, c.domain);
  std::vector<Element> out;
  for (std::size_t tries = 0; out.size() < count && tries < 100 * count; ++tries) {
    Element e;
    std::vector<std::size_t> offset;
    for (const CodegenSlot& s : m.slots) {
      offset.push_back(e.size());
      for (const CodegenAxis& a : s.axes)
        e.push_back(std::uniform_int_distribution<std::uint64_t>(0, a.points - 1)(rng));
    }
    for (std::size_t i = 0; i < m.slots.size(); ++i) {
      if (m.slots[i].flag && e[offset[*m.slots[i].flag]] == 1) {
        for (std::size_t a = 0; a < m.slots[i].axes.size(); ++a) e[offset[i] + a] = 0;
      }
    }
    if (!domain.contains(e)) out.push_back(std::move(e));
  }
  return out;
}

bool advances(const Controller& c, std::size_t mode, const Element& s) {
  if (c.modes.size() < 2) return false;
  return Set(c.layout, c.state, c.modes[mode].advance & c.domain).contains(s);
}

}  // namespace

std::vector<CodegenVector> codegen_vectors(const CodegenModel& m, std::size_t limit, std::size_t outside,
                                           std::uint64_t seed) {
  const Controller& det = *m.deterministic;
  std::mt19937_64 rng(seed);
  std::vector<CodegenVector> out;
  const std::size_t n_state = state_axes(m);
  Count total = 0;
  std::vector<bdd> acting;
  for (std::size_t k = 0; k < m.modes; ++k) {
    acting.push_back(det.modes[k].pairs & det.domain);
    total += Set(det.layout, det.pair_space(), acting.back()).count();
  }
  auto add = [&](std::size_t k, const Element& pair) {
    CodegenVector v;
    v.mode = k;
    v.state.assign(pair.begin(), pair.begin() + static_cast<long>(n_state));
    v.action.assign(pair.begin() + static_cast<long>(n_state), pair.end());
    v.valid = true;
    v.advance = advances(det, k, v.state);
    out.push_back(std::move(v));
  };
  if (total <= limit) {
    for (std::size_t k = 0; k < m.modes; ++k) {
      Set(det.layout, det.pair_space(), acting[k]).for_each([&](const Element& pair) {
        add(k, pair);
        return true;
      });
    }
  } else {
    std::vector<ElementSampler> samplers;
    for (std::size_t k = 0; k < m.modes; ++k) samplers.emplace_back(*det.layout, det.pair_space(), acting[k]);
    for (std::size_t i = 0; i < limit; ++i) {
      const std::size_t k = i % m.modes;
      if (!samplers[k].empty()) add(k, samplers[k].draw(rng));
    }
  }
  for (Element& s : outside_states(m, outside, rng)) {
    CodegenVector v;
    v.mode = std::uniform_int_distribution<std::size_t>(0, m.modes - 1)(rng);
    v.state = std::move(s);
    out.push_back(std::move(v));
  }
  return out;
}

std::vector<CodegenStep> codegen_mode_sequence(const CodegenModel& m, std::size_t steps, std::uint64_t seed) {
  const Controller& det = *m.deterministic;
  const std::size_t K = m.modes;
  std::mt19937_64 rng(seed);
  const bdd action_cube = det.layout->cube({{det.input, Copy::current}});
  std::vector<bdd> acts;  // states at which mode k has an action
  for (std::size_t k = 0; k < K; ++k) acts.push_back(bdd_exist(det.modes[k].pairs & det.domain, action_cube));
  std::vector<ElementSampler> stay, move;
  for (std::size_t k = 0; k < K; ++k) {
    const bdd adv = K > 1 ? det.modes[k].advance & det.domain : bddfalse;
    stay.emplace_back(*det.layout, det.state, acts[k] & !adv);
    move.emplace_back(*det.layout, det.state, adv & acts[(k + 1) % K]);
  }
  std::vector<CodegenStep> out;
  std::size_t mode = 0;
  std::uniform_int_distribution<int> percent(0, 99);
  for (std::size_t i = 0; i < steps; ++i) {
    CodegenStep step;
    step.mode_before = mode;
    const int p = percent(rng);
    if (p < 5) {
      std::vector<Element> o = outside_states(m, 1, rng);
      if (!o.empty()) {
        step.state = o[0];
        step.mode_after = mode;
        out.push_back(std::move(step));
        continue;
      }
    }
    const bool want_move = p >= 50 && !move[mode].empty();
    if (!want_move && stay[mode].empty() && move[mode].empty()) {
      throw Error(fmt::format("internal: mode {} has no state with an action", mode), ErrorCategory::internal);
    }
    const bool moving = want_move || stay[mode].empty();
    step.state = (moving ? move[mode] : stay[mode]).draw(rng);
    step.valid = true;
    step.mode_after = moving ? (mode + 1) % K : mode;
    const std::vector<Element> a = det.actions(step.state, step.mode_after);
    if (a.size() != 1)
      throw Error("internal: the determinised controller has no single action", ErrorCategory::internal);
    step.action = a[0];
    mode = step.mode_after;
    out.push_back(std::move(step));
  }
  return out;
}

std::size_t write_expected_actions(const CodegenModel& m, std::ostream& out, std::size_t outside, std::uint64_t seed) {
  const Controller& c = *m.admissible;
  if (m.modes > 255) throw Error("the expected-actions file holds at most 255 modes");
  std::uint64_t max_points = 1;
  for (const CodegenSlot& s : m.slots) {
    for (const CodegenAxis& a : s.axes) max_points = std::max(max_points, a.points);
  }
  const int index_bytes = max_points <= 0x100 ? 1 : max_points <= 0x10000 ? 2 : max_points <= 0x100000000ull ? 4 : 8;
  const std::size_t n_fields = m.fields.size();
  const std::size_t mask_bytes = static_cast<std::size_t>((m.action_points + 7) / 8);
  out << fmt::format("sense-expected 1 {} {} {} {} {}\n", m.modes, n_fields, m.state_values, index_bytes,
                     m.action_points);
  const std::size_t n_state = state_axes(m);
  std::vector<std::size_t> slot_offset;
  {
    std::size_t o = 0;
    for (const CodegenSlot& s : m.slots) slot_offset.push_back(o), o += s.axes.size();
  }
  std::size_t records = 0;
  std::string record;
  auto emit = [&](std::size_t mode, bool advance, bool valid, const Element& state,
                  const std::vector<std::uint64_t>& actions) {
    record.clear();
    record.push_back(static_cast<char>(mode));
    record.push_back(static_cast<char>((advance ? 1 : 0) | (valid ? 2 : 0)));
    std::string waiting((n_fields + 7) / 8, '\0');
    std::string indices;
    for (std::size_t f = 0; f < n_fields; ++f) {
      const CodegenSlot& s = m.slots[m.fields[f].slot];
      if (s.flag && state[slot_offset[*s.flag]] == 1)
        waiting[f / 8] = static_cast<char>(waiting[f / 8] | (1 << (f % 8)));
      for (std::size_t a = 0; a < s.axes.size(); ++a) {
        const std::uint64_t k = state[slot_offset[m.fields[f].slot] + a];
        for (int b = 0; b < index_bytes; ++b) indices.push_back(static_cast<char>((k >> (8 * b)) & 0xff));
      }
    }
    record += waiting;
    record += indices;
    std::string mask(mask_bytes, '\0');
    for (std::uint64_t a : actions) mask[a / 8] = static_cast<char>(mask[a / 8] | (1 << (a % 8)));
    record += mask;
    out.write(record.data(), static_cast<std::streamsize>(record.size()));
    ++records;
  };
  const std::size_t K = m.modes;
  for (std::size_t k = 0; k < K; ++k) {
    for (const bool adv : {false, true}) {
      if (adv && K < 2) continue;
      const bdd advance = K > 1 ? c.modes[k].advance : bddfalse;
      const std::size_t acting = adv ? (k + 1) % K : k;
      const bdd pairs = c.modes[acting].pairs & c.domain & (adv ? advance : !advance);
      Element current;
      std::vector<std::uint64_t> actions;
      Set(c.layout, c.pair_space(), pairs).for_each([&](const Element& pair) {
        if (!std::equal(current.begin(), current.end(), pair.begin()) || current.empty()) {
          if (!current.empty()) emit(k, adv, true, current, actions);
          current.assign(pair.begin(), pair.begin() + static_cast<long>(n_state));
          actions.clear();
        }
        actions.push_back(m.action_index(Element(pair.begin() + static_cast<long>(n_state), pair.end())));
        return true;
      });
      if (!current.empty()) emit(k, adv, true, current, actions);
    }
  }
  std::mt19937_64 rng(seed);
  for (const Element& s : outside_states(m, outside, rng)) {
    emit(std::uniform_int_distribution<std::size_t>(0, K - 1)(rng), false, false, s, {});
  }
  return records;
}

}  // namespace sense

namespace sense {

void for_each_decision(const CodegenModel& m,
                       const std::function<void(std::size_t, const Element&, const Element&)>& visit) {
  const Controller& det = *m.deterministic;
  const std::size_t n_state = state_axes(m);
  Element state, action;
  for (std::size_t k = 0; k < m.modes; ++k) {
    Set(det.layout, det.pair_space(), det.modes[k].pairs & det.domain).for_each([&](const Element& pair) {
      state.assign(pair.begin(), pair.begin() + static_cast<long>(n_state));
      action.assign(pair.begin() + static_cast<long>(n_state), pair.end());
      visit(k, state, action);
      return true;
    });
  }
}

void for_each_advance(const CodegenModel& m, const std::function<void(std::size_t, const Element&)>& visit) {
  const Controller& det = *m.deterministic;
  if (m.modes < 2) return;
  for (std::size_t k = 0; k < m.modes; ++k) {
    Set(det.layout, det.state, det.modes[k].advance & det.domain).for_each([&](const Element& s) {
      visit(k, s);
      return true;
    });
  }
}

}  // namespace sense
