#include "detail/flat_diagram.hpp"

#include <sense/controller_queries.hpp>
#include <sense/artifact_files.hpp>
#include <sense/error.hpp>
#include <sense/ncs_model.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <thread>

namespace sense {

using detail::FlatDiagram;

namespace {

// Batched queries enumerate the action codes below a state: 2^20 codes at most.
constexpr std::size_t max_action_bits = 20;

void set_code(const Domain& d, std::uint64_t code, std::uint8_t* value_of) {
  for (int j = 0; j < d.bits; ++j) value_of[d.current[static_cast<std::size_t>(j)]] = (code >> j) & 1U;
}

}  // namespace

ControllerQueries::~ControllerQueries() = default;

ControllerQueries::ControllerQueries(const std::string& path) : path_(path), c_(read_controller(path).controller) {
  for (const SlotRef& r : c_.state) {
    if (c_.ncs.declaration(r.slot).role == SlotRole::packet_flag) continue;
    const Slot& slot = c_.layout->slot(r.slot);
    written_.push_back({r.slot, slot.name, columns_, c_.ncs.flag_of(r.slot)});
    columns_ += slot.grid.dimension();
  }
  domain_ = std::make_unique<FlatDiagram>(c_.domain);
  for (const ControllerMode& m : c_.modes) {
    pairs_.emplace_back(m.pairs);
    advance_.emplace_back(m.advance);
  }
  variables_ = bdd_varnum();
  input_position_.assign(static_cast<std::size_t>(variables_), -1);
  const Slot& input = c_.layout->slot(c_.input);
  std::vector<std::size_t> offset;
  for (const Domain& d : input.domains) {
    offset.push_back(action_bits_);
    for (int j = 0; j < d.bits; ++j)
      input_position_[static_cast<std::size_t>(d.current[static_cast<std::size_t>(j)])] =
          static_cast<int>(action_bits_ + static_cast<std::size_t>(j));
    action_bits_ += static_cast<std::size_t>(d.bits);
  }
  if (action_bits_ > max_action_bits) {
    throw Error(fmt::format("{}: the input grid has {} bits; batched queries enumerate at most {}", path, action_bits_,
                            max_action_bits));
  }
  const Grid& grid = input.grid;
  action_flat_count_ = grid.points();
  flat_of_code_.assign(std::size_t{1} << action_bits_, -1);
  std::vector<std::uint64_t> idx(grid.dimension());
  for (std::uint64_t code = 0; code < flat_of_code_.size(); ++code) {
    bool on_grid = true;
    for (std::size_t a = 0; a < grid.dimension(); ++a) {
      idx[a] = (code >> offset[a]) & ((std::uint64_t{1} << input.domains[a].bits) - 1);
      on_grid = on_grid && idx[a] < grid.axis(a).points;
    }
    if (on_grid) flat_of_code_[code] = static_cast<std::int64_t>(grid.flat(idx));
  }
}

std::vector<std::string> ControllerQueries::column_names() const {
  std::vector<std::string> out;
  for (const WrittenSlot& w : written_) {
    const std::size_t n = c_.layout->slot(w.slot).grid.dimension();
    for (std::size_t a = 0; a < n; ++a) out.push_back(n == 1 ? w.name : fmt::format("{}[{}]", w.name, a));
  }
  return out;
}

std::vector<double> ControllerQueries::action_values(std::size_t flat) const {
  const Grid& grid = c_.layout->slot(c_.input).grid;
  std::vector<std::uint64_t> idx(grid.dimension());
  grid.unflat(flat, idx);
  return grid.values_of(idx);
}

bool ControllerQueries::encode(const double* row, std::uint8_t* value_of) const {
  for (const WrittenSlot& w : written_) {
    const Slot& slot = c_.layout->slot(w.slot);
    const std::size_t n = slot.grid.dimension();
    bool none = true;
    for (std::size_t a = 0; a < n; ++a) none = none && std::isnan(row[w.first_column + a]);
    if (w.flag) set_code(c_.layout->slot(*w.flag).domains.at(0), none ? 1 : 0, value_of);
    for (std::size_t a = 0; a < n; ++a) {
      std::uint64_t code = 0;
      if (!none) {
        const auto k = slot.grid.axis(a).index_of(row[w.first_column + a]);
        if (!k) return false;
        code = *k;
      } else if (!w.flag) {
        return false;  // NaN where no packet flag is: not a state
      }
      set_code(slot.domains[a], code, value_of);
    }
  }
  return true;
}

// Every action code below `node`, the input bits in `fixed` set as in `bits`.
void ControllerQueries::collect(std::uint32_t node, const FlatDiagram& d, const std::uint8_t* value_of,
                                std::uint32_t fixed, std::uint32_t bits, std::uint8_t* out) const {
  while (!FlatDiagram::terminal(node)) {
    const FlatDiagram::Node& n = d.node(node);
    const int p = input_position_[static_cast<std::size_t>(n.var)];
    if (p < 0) {
      node = value_of[n.var] ? n.high : n.low;
      continue;
    }
    const std::uint32_t bit = std::uint32_t{1} << p;
    collect(n.low, d, value_of, fixed | bit, bits, out);
    node = n.high;
    fixed |= bit;
    bits |= bit;
  }
  if (node == 0) return;
  // True: every completion of the free bits.
  const std::uint32_t all = (std::uint32_t{1} << action_bits_) - 1, free = all & ~fixed;
  for (std::uint32_t sub = free;; sub = (sub - 1) & free) {
    out[bits | sub] = 1;
    if (sub == 0) break;
  }
}

void ControllerQueries::query(const double* states, std::size_t rows, std::size_t mode, std::uint8_t* in_domain,
                              std::uint8_t* admissible) const {
  if (mode >= c_.modes.size())
    throw Error(fmt::format("mode {} does not exist (the controller has {})", mode, c_.modes.size()),
                ErrorCategory::usage);
  const std::size_t threads = std::clamp<std::size_t>(std::thread::hardware_concurrency(), 1, 16);
  const std::size_t chunk = std::max<std::size_t>(1, (rows + threads - 1) / threads);
  auto work = [&](std::size_t begin, std::size_t end) {
    std::vector<std::uint8_t> value_of(static_cast<std::size_t>(variables_), 0);
    std::vector<std::uint8_t> codes(flat_of_code_.size());
    for (std::size_t r = begin; r < end; ++r) {
      std::uint8_t* row_out = admissible ? admissible + r * action_flat_count_ : nullptr;
      if (row_out) std::fill(row_out, row_out + action_flat_count_, 0);
      const bool ok = encode(states + r * columns_, value_of.data()) && domain_->evaluate(value_of.data());
      in_domain[r] = ok;
      if (!ok || !row_out) continue;
      const std::size_t k = advance_[mode].evaluate(value_of.data()) ? (mode + 1) % c_.modes.size() : mode;
      std::fill(codes.begin(), codes.end(), 0);
      collect(pairs_[k].root(), pairs_[k], value_of.data(), 0, 0, codes.data());
      for (std::size_t code = 0; code < codes.size(); ++code) {
        if (codes[code] && flat_of_code_[code] >= 0) row_out[flat_of_code_[code]] = 1;
      }
    }
  };
  if (rows < 4096 || threads == 1) {
    work(0, rows);
    return;
  }
  std::vector<std::thread> pool;
  for (std::size_t b = 0; b < rows; b += chunk) pool.emplace_back(work, b, std::min(rows, b + chunk));
  for (std::thread& t : pool) t.join();
}

CoverageGrid ControllerQueries::coverage(std::size_t ax, std::size_t ay, std::optional<std::size_t> mode) const {
  const std::size_t x1 = c_.ncs.plant_state;
  const Slot& slot = c_.layout->slot(x1);
  const Grid& g = slot.grid;
  if (g.dimension() == 1) ay = ax;
  if ((ax == ay && g.dimension() > 1) || ax >= g.dimension() || ay >= g.dimension()) {
    throw Error(fmt::format("coverage: two different axes of the plant state, each below {}", g.dimension()),
                ErrorCategory::usage);
  }
  bdd win = c_.domain;
  if (mode) {
    if (*mode >= c_.modes.size())
      throw Error(fmt::format("mode {} does not exist (the controller has {})", *mode, c_.modes.size()),
                  ErrorCategory::usage);
    win = bdd_exist(c_.pairs_on_domain(*mode), c_.layout->cube({{c_.input, Copy::current}}));
  }
  CoverageGrid out;
  if (c_.provenance.contains("initial_input")) {
    const Grid& ug = c_.layout->slot(c_.input).grid;
    if (const auto u0 = ug.indices_of(c_.provenance["initial_input"].get<std::vector<double>>())) {
      win &= initial_values(c_.ncs, *c_.layout, bddtrue, *u0);
      out.from_initial = true;
    }
  }
  Space others;
  for (const SlotRef& r : c_.state) {
    if (r.slot != x1) others.push_back(r);
  }
  const FlatDiagram win_x1(bdd_exist(win, c_.layout->cube(others)));
  std::optional<FlatDiagram> obstacles;
  std::vector<FlatDiagram> targets;
  for (const auto& [name, set] : c_.sets) {
    if (name == "obstacles") obstacles.emplace(set.function());
  }
  for (const auto& [name, set] : c_.acceptance.pictured_targets()) {
    targets.emplace_back(set.function());
    out.targets.push_back({name, {}});
  }
  out.width = g.axis(ax).points;
  out.height = ax == ay ? 1 : g.axis(ay).points;
  const std::size_t cells = out.width * out.height;
  out.winning.assign(cells, 0);
  out.obstacles.assign(cells, obstacles ? 1 : 0);
  for (auto& t : out.targets) t.second.assign(cells, 0);
  for (std::uint64_t i = 0; i < g.axis(ax).points; ++i) out.x.push_back(g.axis(ax).value(i));
  if (ax != ay)
    for (std::uint64_t i = 0; i < g.axis(ay).points; ++i) out.y.push_back(g.axis(ay).value(i));
  std::vector<std::uint8_t> value_of(static_cast<std::size_t>(bdd_varnum()), 0);
  std::vector<std::uint64_t> idx(g.dimension());
  const std::uint64_t points = g.points();
  for (std::uint64_t id = 0; id < points; ++id) {
    g.unflat(id, idx);
    for (std::size_t a = 0; a < g.dimension(); ++a) set_code(slot.domains[a], idx[a], value_of.data());
    const std::size_t cell = (ax == ay ? 0 : idx[ay] * out.width) + idx[ax];
    if (win_x1.evaluate(value_of.data())) out.winning[cell] = 1;
    // A projected cell is an obstacle only if every plant state over it is one.
    if (obstacles && !obstacles->evaluate(value_of.data())) out.obstacles[cell] = 0;
    for (std::size_t t = 0; t < targets.size(); ++t) {
      if (targets[t].evaluate(value_of.data())) out.targets[t].second[cell] = 1;
    }
  }
  return out;
}

}  // namespace sense
