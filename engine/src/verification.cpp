#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/progress.hpp>
#include <sense/verification.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>

namespace sense {
namespace {

// The closed loop on the model's partitioned form R = C ∧ G ∧ [s'_shift = σ(s, a)]
// (DESIGN.md 4.0), without building the monolithic relation (which for the
// two-robots model does not fit in memory): an image conjoins with C and G,
// quantifies the current slots that σ copies nowhere, and renames (σ's
// sources to their targets, the fresh next slots to current); a predecessor
// renames the set the other way and quantifies only the fresh next slots.
// Product states are kept as one state BDD per mode: at[k] = the states s
// with the loop in (s, k) before the mode logic runs at s.
class ClosedLoop {
 public:
  ClosedLoop(const Controller& c, const NcsModel& m)
      : c_(c), layout_(*m.layout), k_(c.modes.size()), valid_(m.valid()), step_(m.step) {
    // Pairs and advance sets hold on the domain only (controller.hpp). The pairs
    // are left as they are (conjoined with the domain they can be much larger):
    // every use below meets them with states of the domain, and the state sets
    // derived from them are conjoined with it.
    for (const ControllerMode& mode : c.modes) {
      pairs_.push_back(mode.pairs);
      advance_.push_back(mode.advance & c.domain);
    }
    std::vector<std::pair<SlotRef, SlotRef>> image_map, pre_map;
    std::vector<bool> is_source(layout_.slots().size(), false);
    for (const auto& [from, to] : m.shift) {
      image_map.push_back({{from, Copy::current}, {to, Copy::current}});
      pre_map.push_back({{to, Copy::current}, {from, Copy::current}});
      is_source[from] = true;
    }
    Space fresh_next;
    for (std::size_t f : m.fresh) {
      image_map.push_back({{f, Copy::next}, {f, Copy::current}});
      pre_map.push_back({{f, Copy::current}, {f, Copy::next}});
      fresh_next.push_back({f, Copy::next});
    }
    Space dropped;
    for (const SlotRef& r : c.state) {
      if (!is_source[r.slot]) dropped.push_back(r);
    }
    if (!is_source[c.input]) dropped.push_back({c.input, Copy::current});
    to_successor_ = layout_.renaming(image_map);
    to_shifted_ = layout_.renaming(pre_map);
    dropped_cube_ = layout_.cube(dropped);
    fresh_next_cube_ = layout_.cube(fresh_next);
    input_cube_ = layout_.cube({{c.input, Copy::current}});
    // G's enabledness, without C: it is used on domain states, and a domain state outside C
    // fails the "allowed" check on its own.
    has_successor_ = bdd_exist(step_, fresh_next_cube_);
  }

  std::size_t modes() const { return k_; }
  std::size_t after(std::size_t k) const { return (k + 1) % k_; }
  const bdd& advance(std::size_t k) const { return advance_[k]; }
  const bdd& pairs(std::size_t k) const { return pairs_[k]; }

  // The states at which mode j picks the action: not advancing in j, or advancing into j.
  std::vector<bdd> acting(const std::vector<bdd>& at) const {
    std::vector<bdd> out(k_, bddfalse);
    for (std::size_t k = 0; k < k_; ++k) {
      out[k] |= at[k] & !advance(k);
      out[after(k)] |= at[k] & advance(k);
    }
    return out;
  }
  // Successors (in mode j) of the states acting in mode j.
  bdd post(const bdd& acting_states, std::size_t j) const { return image(acting_states & pairs(j)); }
  // The successors of a set of state-action pairs.
  bdd image(const bdd& pairs_set) const {
    return to_successor_.apply(bdd_appex(pairs_set & valid_, step_, bddop_and, dropped_cube_));
  }
  // The state-action pairs with a successor in z (states, current copies).
  bdd pairs_into(const bdd& z) const {
    return valid_ & bdd_appex(step_, to_shifted_.apply(z), bddop_and, fresh_next_cube_);
  }
  std::vector<bdd> post(const std::vector<bdd>& at) const {
    const std::vector<bdd> act = acting(at);
    std::vector<bdd> out(k_);
    for (std::size_t j = 0; j < k_; ++j) out[j] = post(act[j], j);
    return out;
  }
  // Product states with some successor in z (existential predecessor).
  std::vector<bdd> pre_exists(const std::vector<bdd>& z) const {
    std::vector<bdd> via(k_);  // states that, acting in mode j, have a successor in z[j]
    for (std::size_t j = 0; j < k_; ++j) {
      via[j] = c_.domain & bdd_appex(pairs(j), pairs_into(z[j]), bddop_and, input_cube_);
    }
    std::vector<bdd> out(k_);
    for (std::size_t k = 0; k < k_; ++k) out[k] = (bdd_not(advance(k)) & via[k]) | (advance(k) & via[after(k)]);
    return out;
  }
  // States at which some action of mode j has no successor in the model.
  bdd blocked_states(std::size_t j) const {
    return c_.domain & bdd_appex(pairs(j), bdd_not(has_successor_), bddop_and, input_cube_);
  }
  Element blocked_action(const Element& s, std::size_t j) const {
    const Element pair = Set(c_.layout, pair_space(), point(s) & pairs(j) & !has_successor_).elements(1).at(0);
    return Element(pair.end() - static_cast<std::ptrdiff_t>(input_width()), pair.end());
  }
  // States with an action of mode j that can lead into `into`.
  bdd predecessors(std::size_t j, const bdd& into) const {
    return c_.domain & bdd_appex(pairs(j), pairs_into(into), bddop_and, input_cube_);
  }
  // States at which mode j has some action (on the domain; outside it anything).
  bdd with_action(std::size_t j) const { return bdd_exist(pairs(j), input_cube_); }

  // Explicit steps for counterexamples.
  Element pick(const bdd& states) const { return Set(c_.layout, c_.state, states).elements(1).at(0); }
  bdd point(const Element& s) const { return Set::point(c_.layout, c_.state, s).function(); }
  std::size_t acting_mode(const Element& s, std::size_t k) const {
    return (point(s) & advance(k)) != bddfalse ? after(k) : k;
  }
  // One action of mode j at s leading into `into` (states, current copies), and the successor.
  std::optional<std::pair<Element, Element>> step_into(const Element& s, std::size_t j, const bdd& into) const {
    const bdd sp = point(s) & pairs(j);
    const bdd leading = sp & pairs_into(into);
    if (leading == bddfalse) return std::nullopt;
    const Element pair = Set(c_.layout, pair_space(), leading).elements(1).at(0);
    const Element action(pair.end() - static_cast<std::ptrdiff_t>(input_width()), pair.end());
    const bdd act = layout_.point({c_.input, Copy::current}, action);
    const bdd succ = image(point(s) & act) & into;
    return std::make_pair(action, pick(succ));
  }
  Space pair_space() const {
    Space p = c_.state;
    p.push_back({c_.input, Copy::current});
    return p;
  }
  std::size_t input_width() const { return layout_.slot(c_.input).grid.dimension(); }

 private:
  const Controller& c_;
  const Layout& layout_;
  std::size_t k_;
  bdd valid_, step_, dropped_cube_, fresh_next_cube_, input_cube_, has_successor_;
  Renaming to_successor_, to_shifted_;
  std::vector<bdd> pairs_, advance_;
};

bool any(const std::vector<bdd>& v) {
  for (const bdd& b : v) {
    if (b != bddfalse) return true;
  }
  return false;
}

}  // namespace

namespace {

using Product = std::vector<bdd>;  // one state set per mode

// The product states (s, k) whose acting mode (k, or k+1 after advancing) has s in per_acting_mode.
Product at_view(const ClosedLoop& loop, const Product& at, const std::vector<bdd>& per_acting_mode) {
  Product out(loop.modes());
  for (std::size_t k = 0; k < loop.modes(); ++k) {
    out[k] = at[k] &
        ((bdd_not(loop.advance(k)) & per_acting_mode[k]) | (loop.advance(k) & per_acting_mode[loop.after(k)]));
  }
  return out;
}

Product operator&(const Product& a, const Product& b) {
  Product out(a.size());
  for (std::size_t k = 0; k < a.size(); ++k) out[k] = a[k] & b[k];
  return out;
}
Product operator|(const Product& a, const Product& b) {
  Product out(a.size());
  for (std::size_t k = 0; k < a.size(); ++k) out[k] = a[k] | b[k];
  return out;
}
Product operator-(const Product& a, const Product& b) {
  Product out(a.size());
  for (std::size_t k = 0; k < a.size(); ++k) out[k] = a[k] & bdd_not(b[k]);
  return out;
}
Product with(const Product& a, const bdd& f) {
  Product out(a.size());
  for (std::size_t k = 0; k < a.size(); ++k) out[k] = a[k] & f;
  return out;
}

// The first (mode, state) of a nonempty product set.
std::pair<std::size_t, Element> pick(const ClosedLoop& loop, const Product& p) {
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (p[k] != bddfalse) return {k, loop.pick(p[k])};
  }
  throw Error("internal: pick from an empty product set", ErrorCategory::internal);
}

// A path from the initial product states to (v, k), backwards through the
// rings; `expandable` holds the states the search expanded (all but reach targets).
std::vector<ClosedLoopStep> prefix_to(const ClosedLoop& loop, const std::vector<Product>& rings, const bdd& expandable,
                                      const Element& v, std::size_t k) {
  std::size_t i = 0;
  while (i < rings.size() && (rings[i][k] & loop.point(v)) == bddfalse) ++i;
  if (i == rings.size())
    throw Error("internal: a counterexample state outside the reached rings", ErrorCategory::internal);
  std::vector<ClosedLoopStep> back{{v, k, std::nullopt}};
  Element cur = v;
  std::size_t mode = k;
  for (; i > 0; --i) {
    const bdd pred = loop.predecessors(mode, loop.point(cur)) & expandable;
    const std::size_t before = (mode + loop.modes() - 1) % loop.modes();
    bdd candidates = rings[i - 1][mode] & !loop.advance(mode) & pred;
    std::size_t from = mode;
    if (candidates == bddfalse) {
      candidates = rings[i - 1][before] & loop.advance(before) & pred;
      from = before;
    }
    if (candidates == bddfalse) throw Error("internal: no predecessor in the previous ring", ErrorCategory::internal);
    const Element u = loop.pick(candidates);
    const auto step = loop.step_into(u, mode, loop.point(cur));
    back.push_back({u, from, step->first});
    cur = u;
    mode = from;
  }
  return {back.rbegin(), back.rend()};
}

// Backward layers from z inside `within`: layers[0] = z, layers[i+1] = layers[i] ∪ (within ∧ EX layers[i]).
std::vector<Product> layers_to(const ClosedLoop& loop, const Product& z, const Product& within) {
  std::vector<Product> layers{z};
  for (;;) {
    const Product next = layers.back() | (within & loop.pre_exists(layers.back()));
    if (next == layers.back()) break;
    layers.push_back(next);
  }
  return layers;
}

// From (s, k), one step or more to a state of layers[0], stepping down the layers.
void walk_to(const ClosedLoop& loop, const std::vector<Product>& layers, std::vector<ClosedLoopStep>& path) {
  bool moved = false;
  for (;;) {
    ClosedLoopStep& here = path.back();
    if (moved && (layers[0][here.mode] & loop.point(here.state)) != bddfalse) return;
    const std::size_t j = loop.acting_mode(here.state, here.mode);
    bool stepped = false;
    for (const Product& layer : layers) {
      if (auto step = loop.step_into(here.state, j, layer[j])) {
        here.action = step->first;
        path.push_back({step->second, j, std::nullopt});
        stepped = true;
        break;
      }
    }
    if (!stepped) throw Error("internal: a lasso walk found no successor", ErrorCategory::internal);
    moved = true;
  }
}

}  // namespace

namespace {

// One verification: the closed loop, the acceptance condition lifted onto the
// model's state, and the rings of the forward search that counterexamples walk.
class Verifier {
 public:
  Verifier(const Controller& c, const NcsModel& m)
      : c_(c),
        spec_(c.acceptance),
        start_(std::chrono::steady_clock::now()),
        stage_("verify"),
        loop_(checked(c), m),
        k_count_(loop_.modes()) {
    log::detail(fmt::format("verify: the closed loop is set up ({:.2f} s)", elapsed()));
    const bdd valid = m.valid();
    auto lift = [&](const Set& s) { return m.lift(s).function() & valid; };
    allowed_ = valid;
    if (spec_.safe) allowed_ &= lift(spec_.safe->second);
    for (const auto& [name, set] : spec_.avoid) allowed_ &= !lift(set);
    for (const auto& [name, set] : spec_.targets) {
      targets_.push_back(lift(set));
      target_union_ |= targets_.back();
    }
    // A reach run is done in the target only where the target is allowed.
    if (is_reach()) target_union_ &= allowed_;
    report_.property = spec_.property();
    if (spec_.has_targets() && targets_.empty()) throw Error("the controller's acceptance condition has no target");
    expandable_ = is_reach() ? !target_union_ : bddtrue;
  }

  VerificationReport run() {
    if (auto failed = explore_reachable()) return *failed;
    report_.reachable = 0;
    for (const bdd& r : reached_) report_.reachable += Set(c_.layout, c_.state, r).count();
    return check_liveness();
  }

 private:
  using Goal = Acceptance::Goal;

  static const Controller& checked(const Controller& c) {
    if (c.modes.empty()) throw Error("the controller has no modes");
    return c;
  }
  bool is_reach() const { return spec_.goal == Goal::reach; }
  double elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

  VerificationReport finish(std::string failure, std::vector<ClosedLoopStep> path, std::optional<std::size_t> cycle) {
    report_.passed = failure.empty();
    report_.failure = std::move(failure);
    report_.path = std::move(path);
    report_.cycle_start = cycle;
    report_.seconds = elapsed();
    return report_;
  }
  VerificationReport fail_at(const Product& where, std::string failure) {
    const auto [k, v] = pick(loop_, where);
    return finish(std::move(failure), prefix_to(loop_, rings_, expandable_, v, k), std::nullopt);
  }

  // Forward reachability of the product, ring by ring, with the safety checks on every new
  // ring; a failure when one fails.
  std::optional<VerificationReport> explore_reachable() {
    rings_ = {Product(k_count_, c_.domain)};
    reached_ = rings_.back();
    Product fresh = reached_;
    std::vector<bdd> undefined(k_count_), blocked(k_count_);
    for (std::size_t j = 0; j < k_count_; ++j) {
      undefined[j] = !loop_.with_action(j);
      log::detail(
          fmt::format("verify: mode {}: with action ({:.2f} s, {} nodes)", j, elapsed(), bdd_nodecount(undefined[j])));
      blocked[j] = loop_.blocked_states(j);
      log::detail(fmt::format("verify: mode {}: states without an action, blocked actions ({:.2f} s)", j, elapsed()));
    }
    for (;;) {
      const std::size_t ring = rings_.size() - 1;
      stage_.update(ring, fmt::format("ring {} of the reachable states", ring));
      const Product active = with(fresh, expandable_);
      const Product no_action = at_view(loop_, active, undefined);
      if (any(no_action)) return fail_at(no_action, "the controller has no action at a reachable state");
      log::detail(fmt::format("verify: ring {}: actions everywhere ({:.2f} s)", ring, elapsed()));
      const Product stuck = at_view(loop_, active, blocked);
      if (any(stuck)) {
        const auto [k, v] = pick(loop_, stuck);
        auto path = prefix_to(loop_, rings_, expandable_, v, k);
        path.back().action = loop_.blocked_action(v, loop_.acting_mode(v, k));
        return finish("the controller admits an action that has no successor in the model", std::move(path),
                      std::nullopt);
      }
      log::detail(fmt::format("verify: ring {}: every action has a successor ({:.2f} s)", ring, elapsed()));
      const Product outside = with(active, !allowed_);
      if (any(outside)) {
        return fail_at(outside,
                       "a reachable state is not allowed (outside the model or the safe set, or in an avoid set)");
      }
      ++report_.iterations;
      log::detail(fmt::format("verify: ring {}: allowed ({:.2f} s)", ring, elapsed()));
      if (closed(fresh, ring)) break;
      const Product next = reached_ | loop_.post(with(fresh, expandable_));
      if (next == reached_) break;
      for (std::size_t k = 0; k < k_count_; ++k) fresh[k] = next[k] & !reached_[k];
      reached_ = next;
      rings_.push_back(reached_);
      log::detail(fmt::format("verify: ring {}", rings_.size() - 1));
    }
    return std::nullopt;
  }

  // Closed already? No action of a fresh state leads outside what is reached: an existential
  // predecessor of the complement, much cheaper than the image of the whole domain on large
  // models (the image quantifies the current slots of a large product; this quantifies the
  // fresh next slots of G only).
  bool closed(const Product& fresh, std::size_t ring) const {
    const std::vector<bdd> acting_now = loop_.acting(with(fresh, expandable_));
    bool escapes = false;
    for (std::size_t j = 0; j < k_count_ && !escapes; ++j) {
      escapes = acting_now[j] != bddfalse && (acting_now[j] & loop_.predecessors(j, bdd_not(reached_[j]))) != bddfalse;
      log::detail(fmt::format("verify: ring {}: mode {} closed: {} ({:.2f} s)", ring, j, !escapes, elapsed()));
    }
    log::detail(fmt::format("verify: ring {} checked{} ({:.2f} s)", ring, escapes ? "" : ", closed", elapsed()));
    return !escapes;
  }

  // Liveness on the reachable product.
  VerificationReport check_liveness() {
    stage_.update(rings_.size(), "liveness on the reachable states");
    if (is_reach()) {
      const Product z = greatest_avoiding(target_union_);
      if (any(z)) return lasso(z, "a run of the closed loop never reaches the target");
    } else if (spec_.goal == Goal::stay_eventually) {
      const Product holds = every_run_stays_eventually();
      if (holds != reached_) {
        // A cycle through a state outside the target has only states where it fails: Emerson-Lei
        // among them, νZ. B ∧ EX E[region U Z], for the lasso.
        const Product region = reached_ - holds;
        Product z = with(region, !target_union_);
        for (std::size_t iteration = 1;; ++iteration) {
          const std::vector<Product> ef = layers_to(loop_, z, region);
          const Product next = z & loop_.pre_exists(ef.back());
          liveness_iteration("runs that leave the target infinitely often", iteration, next);
          if (next == z) break;
          z = next;
        }
        if (!any(z)) throw Error("internal: verify found no cycle where persistence fails", ErrorCategory::internal);
        return lasso(z, "a run of the closed loop leaves the target infinitely often", region);
      }
    } else if (spec_.goal == Goal::parity) {
      // For each odd priority p, a cycle among priorities up to p through p (Emerson-Lei).
      bdd higher = bddfalse;
      for (std::size_t p = targets_.size(); p-- > 0;) {
        if (p % 2 == 1) {
          const Product region = with(reached_, bdd_not(higher));
          Product z = with(region, targets_[p]);
          for (std::size_t iteration = 1;; ++iteration) {
            const std::vector<Product> ef = layers_to(loop_, z, region);
            const Product next = z & loop_.pre_exists(ef.back());
            liveness_iteration(fmt::format("cycles through priority {}", p), iteration, next);
            if (next == z) break;
            z = next;
          }
          if (any(z)) {
            return lasso(z,
                         fmt::format("a run of the closed loop visits priority {} (odd) infinitely often and "
                                     "no greater one",
                                     p),
                         region);
          }
        }
        higher |= targets_[p];
      }
    } else if (spec_.goal == Goal::visit_each) {
      if (modes_cycle()) return finish("", {}, std::nullopt);
      for (std::size_t t = 0; t < targets_.size(); ++t) {
        const Product z = greatest_avoiding(targets_[t]);
        if (any(z))
          return lasso(z, fmt::format("a run of the closed loop stops visiting target '{}'", spec_.targets[t].first));
      }
    }
    return finish("", {}, std::nullopt);
  }

  // A sufficient condition for visiting every target, one mode at a time (the product check
  // costs a predecessor per mode per step): when every mode switches only inside its own
  // target, the modes cover all targets, and no run stays in a mode forever, then the modes
  // cycle and every target is visited infinitely often. Otherwise the product check decides.
  bool modes_cycle() const {
    std::map<std::string, bdd> target_of;
    for (std::size_t t = 0; t < targets_.size(); ++t) target_of[spec_.targets[t].first] = targets_[t];
    std::set<std::string> covered;
    for (std::size_t k = 0; k < k_count_; ++k) {
      const auto it = target_of.find(c_.modes[k].target);
      if (it == target_of.end()) return false;
      covered.insert(it->first);
      if ((reached_[k] & loop_.advance(k) & bdd_not(it->second)) != bddfalse) return false;
    }
    if (covered.size() != target_of.size()) return false;
    for (std::size_t k = 0; k < k_count_; ++k) {
      // A cycle among the states of mode k that do not advance (forward: see has_cycle_within).
      const bdd region = reached_[k] & bdd_not(loop_.advance(k));
      bdd z = region;
      std::size_t steps = 0;
      for (;;) {
        const bdd next = region & loop_.post(z, k);
        ++steps;
        if (next == z) break;
        z = next;
      }
      stage_.update(rings_.size(), fmt::format("liveness: mode {} of {}", k + 1, k_count_));
      log::detail(fmt::format("verify: mode {}: {} after {} steps ({:.2f} s)", k,
                              z == bddfalse ? "every run advances" : "a run may stay", steps, elapsed()));
      if (z != bddfalse) return false;
    }
    return true;
  }

  // The reachable states all of whose runs eventually stay in the target: μX. νY. (T ∧ AX Y) ∨ AX X
  // over the closed loop (AX: every successor in the set; every reachable state has one), each
  // outer iteration closed under the universal attractor (the states whose runs must enter what
  // already holds). The same least fixed point as without the attractor, in as many outer
  // iterations as the closed loop alternates between staying in the target and leaving it rather
  // than one per step of its transient: Emerson-Lei's νZ. B ∧ EX E[reached U Z] over the whole
  // closed loop took 545 backward searches on dcdc-stay, 35 s.
  Product every_run_stays_eventually() const {
    auto all_into = [&](const Product& z) { return reached_ - loop_.pre_exists(reached_ - z); };
    const Product t = with(reached_, target_union_);
    Product x(k_count_, bddfalse);
    std::size_t iteration = 0;
    for (;;) {
      const Product down = all_into(x);
      Product y = reached_;
      for (;;) {
        const Product next = (t & all_into(y)) | down;
        liveness_iteration("runs that stay in the target from some step on", ++iteration, next);
        if (next == y) break;
        y = next;
      }
      if (y == x) return x;
      for (x = y;;) {
        const Product next = x | all_into(x);
        liveness_iteration("runs that must enter what stays in the target", ++iteration, next);
        if (next == x) break;
        x = next;
      }
    }
  }

  // Whether the closed loop has a cycle inside `region`: νZ. region ∧ post(Z), the states of
  // region with a predecessor in what is left, is empty exactly when it has none (without a
  // cycle, every iteration loses the states that no state left leads to). Images are over
  // states; the existential predecessors of greatest_avoiding are over states and actions, the
  // larger products where G reads the action (vehicle-lossy: 0.05 s against 0.85 s an iteration).
  bool has_cycle_within(const Product& region, std::string_view what) const {
    Product z = region;
    for (std::size_t iteration = 1;; ++iteration) {
      const Product next = region & loop_.post(z);
      liveness_iteration(what, iteration, next);
      if (next == z) return any(z);
      z = next;
    }
  }

  // The reachable states from which some run avoids `avoided` forever (none when the closed
  // loop has no cycle that avoids it, the check that passes: asked forward first).
  Product greatest_avoiding(const bdd& avoided) const {
    const Product region = with(reached_, bdd_not(avoided) & expandable_);
    if (!has_cycle_within(region, "cycles that avoid the target")) return Product(k_count_, bddfalse);
    Product z = region;
    for (std::size_t iteration = 1;; ++iteration) {
      const Product next = region & loop_.pre_exists(z);
      liveness_iteration("runs that avoid the target", iteration, next);
      if (next == z) return z;
      z = next;
    }
  }

  // One iteration of a liveness fixed point: on the progress line, and one line with --verbose
  // (on large closed loops these fixed points are most of the time verify takes).
  void liveness_iteration(std::string_view what, std::size_t iteration, const Product& z) const {
    if (!stage_.due() && log::level() < log::Level::verbose) return;
    std::size_t nodes = 0;
    for (const bdd& part : z) nodes += static_cast<std::size_t>(bdd_nodecount(part));
    const std::string detail = fmt::format("liveness, {}: iteration {}, {} nodes", what, iteration, nodes);
    stage_.update(rings_.size() + iteration, detail);
    log::detail(fmt::format("verify: {} ({:.2f} s)", detail, elapsed()));
  }

  // A counterexample lasso: a prefix to z, then around inside z until a state repeats.
  // The cycle stays inside `within` (default: the reachable states).
  VerificationReport lasso(const Product& z, std::string failure, const std::optional<Product>& within = std::nullopt) {
    const auto [k, v] = pick(loop_, z);
    std::vector<ClosedLoopStep> path = prefix_to(loop_, rings_, expandable_, v, k);
    const std::vector<Product> layers = layers_to(loop_, z, within ? *within : reached_);
    std::vector<std::size_t> waypoints{path.size() - 1};
    for (;;) {
      walk_to(loop_, layers, path);
      const ClosedLoopStep& end = path.back();
      for (std::size_t w : waypoints) {
        if (path[w].state == end.state && path[w].mode == end.mode) {
          path.pop_back();  // the cycle closes at path[w]
          return finish(std::move(failure), std::move(path), w);
        }
      }
      waypoints.push_back(path.size() - 1);
    }
  }

  const Controller& c_;
  const Acceptance& spec_;
  std::chrono::steady_clock::time_point start_;
  mutable ProgressStage stage_;
  const ClosedLoop loop_;
  std::size_t k_count_;
  VerificationReport report_;
  bdd allowed_, target_union_ = bddfalse, expandable_;
  std::vector<bdd> targets_;
  std::vector<Product> rings_;
  Product reached_;
};

VerificationReport verify_on(const Controller& c, const NcsModel& m) { return Verifier(c, m).run(); }

bool reads_any(const bdd& f, const bdd& cube) { return bdd_exist(f, cube) != f; }

// The history slots x2..xN of a closed model, when nothing but C reads them:
// not fresh, copied only into history, and outside the supports of G (but for
// their valid codes), of the controller's pairs and switching sets, and of its
// domain once C is taken out (domain = C ∧ ∃H. domain). Then every check can
// run on the other slots (the same argument as the reduced arena of synthesis,
// made and checked here on its own): a reduced path is the projection of a
// full path from the domain and back, the history being what the path left.
std::optional<std::vector<std::size_t>> history_of(const Controller& c, const NcsModel& m) {
  const std::vector<std::size_t> xs = m.plant_slots();
  if (!m.closed || xs.size() < 2) return std::nullopt;
  std::vector<std::size_t> h(xs.begin() + 1, xs.end());
  for (std::size_t s : h) {
    if (std::find(m.fresh.begin(), m.fresh.end(), s) != m.fresh.end()) return std::nullopt;
  }
  for (const auto& [from, to] : m.shift) {
    const bool from_h = std::find(h.begin(), h.end(), from) != h.end();
    const bool to_h = std::find(h.begin(), h.end(), to) != h.end();
    if (from_h && !to_h) return std::nullopt;
  }
  Space hs;
  for (std::size_t s : h) hs.push_back({s, Copy::current});
  const bdd cube = m.layout->cube(hs);
  if ((bdd_exist(m.step, cube) & m.layout->valid(hs)) != (m.step & m.layout->valid(hs))) return std::nullopt;
  for (const ControllerMode& mode : c.modes) {
    if (reads_any(mode.pairs, cube) || reads_any(mode.advance, cube)) return std::nullopt;
  }
  return h;
}

}  // namespace

VerificationReport verify_controller(const Controller& c, const NcsModel& m) {
  if (c.layout != m.layout)
    throw Error("internal: verify needs the controller on the model's layout", ErrorCategory::internal);
  const auto h = history_of(c, m);
  if (!h) return verify_on(c, m);
  Space hs;
  for (std::size_t s : *h) hs.push_back({s, Copy::current});
  const bdd cube = m.layout->cube(hs);
  const bdd valid = m.valid();
  const bdd reduced_domain = bdd_exist(c.domain, cube);
  if ((valid & reduced_domain) != c.domain) {
    log::detail("verify: the domain reads the history slots beyond C: checking on every slot");
    return verify_on(c, m);
  }
  auto in_h = [&](std::size_t s) { return std::find(h->begin(), h->end(), s) != h->end(); };
  NcsModel r = m;
  r.state.clear();
  for (std::size_t s : m.state) {
    if (!in_h(s)) r.state.push_back(s);
  }
  r.valid_parts = {bdd_exist(valid, cube)};
  r.step = bdd_exist(m.step, cube);
  r.shift.clear();
  for (const auto& [from, to] : m.shift) {
    if (!in_h(to)) r.shift.push_back({from, to});
  }
  Controller rc = c;
  rc.state = r.state_space();
  rc.domain = reduced_domain;
  log::detail(fmt::format("verify: on the slots that drive the future ({} history slot(s) left out)", h->size()));
  VerificationReport report = verify_on(rc, r);
  for (std::size_t s : *h) report.history.push_back(m.layout->slot(s).name);

  // Lift the counterexample to full states: the history is what the path left behind
  // (x(i+1) at step t+1 is xi at step t); the first state takes a valid completion.
  if (!report.path.empty()) {
    const Space full = c.state;
    auto offsets = [&](const Space& space) {
      std::map<std::size_t, std::pair<std::size_t, std::size_t>> at;  // slot -> (offset, axes)
      std::size_t o = 0;
      for (const SlotRef& ref : space) {
        const std::size_t axes = m.layout->slot(ref.slot).domains.size();
        at[ref.slot] = {o, axes};
        o += axes;
      }
      return std::make_pair(at, o);
    };
    const auto [full_at, full_width] = offsets(full);
    const auto [red_at, red_width] = offsets(rc.state);
    (void)red_width;
    std::optional<Element> previous;
    for (ClosedLoopStep& step : report.path) {
      Element e(full_width, 0);
      for (const auto& [slot, where] : red_at) {
        std::copy_n(step.state.begin() + static_cast<std::ptrdiff_t>(where.first), where.second,
                    e.begin() + static_cast<std::ptrdiff_t>(full_at.at(slot).first));
      }
      if (previous) {
        // A history slot at t+1 holds what its shift source held at t.
        for (const auto& [source, target] : m.shift) {
          if (!in_h(target) || !full_at.count(source)) continue;
          const auto& to = full_at.at(target);
          const auto& from = full_at.at(source);
          std::copy_n(previous->begin() + static_cast<std::ptrdiff_t>(from.first), from.second,
                      e.begin() + static_cast<std::ptrdiff_t>(to.first));
        }
      } else {
        const bdd here = Set::point(m.layout, rc.state, step.state).function() & valid;
        if (here != bddfalse) e = Set(m.layout, full, here).elements(1).at(0);
      }
      step.state = e;
      previous = e;
    }
  }
  return report;
}

}  // namespace sense
