// Rule `prolonged` (DESIGN.md 4.1): constant delays, every packet padded to
// the maximum delay, N state slots and M input slots. The plant moves from
// x1 with the oldest buffered action uM. Option compat = "sense" reproduces
// SENSE's relation and counts exactly (docs/rules.md).
#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/ncs_builder.hpp>
#include <sense/plant_graph.hpp>
#include <sense/plugin/register.hpp>
#include <sense/plugin/rule.hpp>
#include <sense/transfer.hpp>

#include <fmt/format.h>

#include <chrono>

namespace {

using namespace sense;

// While the controller has no measurement (xN is q) its action is u0.
bdd frozen_action(const NcsModel& m, const ExpansionRequest& r) {
  const std::size_t flags = flag_slots(m).size();
  if (!r.initial_input || flags == 0) return bddtrue;
  return flag(m, flags - 1) >> m.layout->point({m.input, Copy::current}, *r.initial_input);
}

bdd first_flag_clear(const NcsModel& m) {
  const std::vector<std::size_t> flags = flag_slots(m);
  if (flags.empty()) return bddtrue;
  return !bdd_ithvar(m.layout->slot(flags[0]).domains[0].next[0]);
}

using Weight = PlantGraph::Weight;

// SENSE's counts as sums over chains of the explicit plant graph (DESIGN.md
// 4.0; ours: count_by_chains): 2^(Bu M) W_N + Σ_c [c = N-1 or 0 -> 0]
// (A^c deg)(cell 0) over all codes, and |U|^M W_N + the same sum on valid
// codes. On overflow of the 128-bit sums (or without the graph) the model is
// counted symbolically.
void count_sense(NcsModel& m, const PlantModel& plant) {
  const auto graph = plant_graph(plant);
  if (!graph) return;
  const std::size_t n = m.plant_slots().size(), inputs_m = m.action_slots().size();
  const Grid& ug = m.layout->slot(m.input).grid;
  const Count nu = Count(ug.points());
  std::vector<Weight> w(graph->degree.begin(), graph->degree.end());
  const bool self_loop = graph->has_edge(0, 0);
  Count q_part = 0;
  for (std::size_t c = 0; c < n; ++c) {
    if (c == n - 1 || self_loop) q_part += PlantGraph::total({w[0]}).value();
    if (c + 1 < n) {
      auto next = graph->forward(w);
      if (!next) return;
      w = std::move(*next);
    }
  }
  const auto total = PlantGraph::total(w);
  if (!total) return;
  m.transition_count = (Count(1) << (ug.total_bits() * static_cast<int>(inputs_m))) * *total + q_part;
  // On valid codes the M free input codes are grid points; during
  // initialisation every input equals the plant's, which F keeps valid.
  Count inputs = 1;
  for (std::size_t i = 0; i < inputs_m; ++i) inputs *= nu;
  m.valid_transition_count = inputs * *total + q_part;
}

class Prolonged final : public Rule {
 public:
  std::vector<OptionSpec> options() const override {
    return {{"compat",
             OptionType::text,
             std::string("none"),
             "\"sense\": reproduce SENSE's relation and its transition counts (quirks included)",
             false,
             {"none", "sense"}},
            order_option(),
            axis_order_option()};
  }
  std::string describe() const override {
    return "prolonged delays: constant sensor and actuator delays (FIFO channels)";
  }

  NcsModel expand(const ExpansionRequest& r, const Options& o, Context& context) const override {
    const DelayBounds& d = r.delays;
    require_actuator_delay(d, "prolonged");
    if (d.sc_min != d.sc_max || d.ca_min != d.ca_max) {
      throw Error("rule 'prolonged' needs constant delays (min = max in both channels); use rule 'time_varying'");
    }
    const std::string compat = o.text("compat");
    if (compat != "none" && compat != "sense")
      throw Error("rule 'prolonged': option compat must be \"none\" or \"sense\"");
    NcsLayoutSpec spec;
    spec.state_slots = static_cast<std::size_t>(d.sc_max);
    spec.input_slots = static_cast<std::size_t>(d.ca_max);
    spec.flag_current_state = compat == "sense";
    spec.interleave_inputs = interleaved_order(o, "prolonged");
    spec.state_axis_order =
        state_axis_order(o, "prolonged", r.plant.layout->slot(r.plant.layout->slot_index("x")).grid.dimension());
    prefetch_plant_graph(r.plant);  // the count's explicit work, beside the BDD work below
    NcsModel m = ncs_skeleton(r.plant, spec, context);
    const std::size_t oldest_input = m.action_slots().back();
    if (compat == "sense") {
      m = sense_compat(std::move(m), r.plant);
      count_sense(m, r.plant);
      return m;
    }

    const auto start = std::chrono::steady_clock::now();
    const auto at = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    m.valid_parts = chain_valid_parts(m, r.plant);  // channel initialisation and coherent chains
    prolonged_execution(m);
    m.closed = true;  // successors shift a coherent chain and add a plant step: valid again
    log::detail(fmt::format("prolonged: C in {:.3f} s", at()));
    m.step = step_relation(m, plant_step(m, r.plant, oldest_input) & first_flag_clear(m) & frozen_action(m, r));
    log::detail(fmt::format("prolonged: G at {:.3f} s", at()));
    count_by_chains(m, r.plant, r.initial_input.has_value());
    return m;
  }

 private:
  // SENSE's relation (sense-reference.md 2.3): chains on every slot, q slots
  // in cell 0, the N + 1 flag patterns, and while any flag is set every
  // input equal; counted over all codes of its variables.
  static NcsModel sense_compat(NcsModel m, const PlantModel& plant) {
    const std::vector<std::size_t> xs = m.plant_slots(), us = m.action_slots();
    const std::size_t n = xs.size();
    bdd inputs_equal = bddtrue;
    for (std::size_t i = 0; i + 1 < us.size(); ++i) {
      inputs_equal &= slots_equal(*m.layout, {us[i], Copy::current}, {us[i + 1], Copy::current});
    }
    bdd patterns = bddfalse, any_flag = bddfalse;
    for (std::size_t c = 0; c <= n; ++c) {  // flags set exactly on slots c+1..N (1-based); c = N: none
      bdd p = bddtrue;
      for (std::size_t k = 0; k < n; ++k) p &= k >= c ? flag(m, k) : !flag(m, k);
      if (c < n) {
        for (std::size_t k = c; k < n; ++k) p &= cell_zero(m, {xs[k], Copy::current});
        p &= inputs_equal;
      }
      patterns |= p;
    }
    for (std::size_t k = 0; k < n; ++k) any_flag |= flag(m, k);
    m.valid_parts = {patterns};
    for (std::size_t i = 0; i + 1 < n; ++i) m.valid_parts.push_back(chain_link(m, plant, i));
    const bdd action_equal = slots_equal(*m.layout, {m.input, Copy::current}, {us[0], Copy::current});
    m.step = plant_step(m, plant, us.back()) & first_flag_clear(m) & (any_flag >> action_equal);
    m.raw_codes = true;
    return m;
  }
};

}  // namespace

SENSE_REGISTER_PLUGIN(Prolonged, rule, "prolonged", "1.0",
                      "constant (prolonged) delays; compat = \"sense\" for SENSE's relation")
