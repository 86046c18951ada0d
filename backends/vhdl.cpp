// Backend `vhdl`: a synthesizable combinational entity (VHDL-2008, ieee
// std_logic): encoded state (and mode) in, action bits, valid (and advance)
// out, one signal per netlist node as a conditional assignment (a 2:1 mux);
// for dynamic controllers a clocked wrapper with the mode register; and a
// self-checking test bench for GHDL.
#include "common/hdl.hpp"
#include "common/hdl_remote.hpp"

#include <sense/plugin/register.hpp>

#include <fmt/format.h>

namespace sense::backends {
namespace {

std::string ref(BooleanNetlist::Ref r) {
  if (r == BooleanNetlist::zero) return "'0'";
  if (r == BooleanNetlist::one) return "'1'";
  return fmt::format("n{}", BooleanNetlist::node_index(r));
}

std::string entity(const CodegenModel& m, const std::string& name, const std::string& source) {
  const BooleanNetlist& net = m.netlist;
  std::string v = fmt::format("-- {}.vhd: the controller as a combinational VHDL-2008 entity (backend vhdl).\n", name);
  v += commented(interface_lines(m, source), "--");
  v += "library ieee;\nuse ieee.std_logic_1164.all;\n\n";
  v +=
      fmt::format("entity {} is\n  port (\n    state   : in  std_logic_vector({} downto 0);\n", name, m.state_bits - 1);
  if (m.dynamic())
    v +=
        fmt::format("    mode    : in  std_logic_vector({} downto 0);  -- the mode after advancing\n", m.mode_bits - 1);
  v += fmt::format(
      "    action  : out std_logic_vector({} downto 0);\n    valid   : out std_logic{}", m.action_bits - 1,
      m.dynamic() ? ";\n    advance : out std_logic);  -- the given mode advances at this state\n" : ");\n");
  v += fmt::format("end entity {};\n\n", name);
  v += fmt::format("architecture netlist of {} is\n  signal x : std_logic_vector({} downto 0);\n", name,
                   m.input_bits() - 1);
  for (std::size_t i = 0; i < net.nodes().size(); ++i) v += fmt::format("  signal n{} : std_logic;\n", i);
  v += fmt::format("begin\n  x <= {};\n  -- node i = high when x(input) = '1' else low\n",
                   m.dynamic() ? "mode & state" : "state");
  for (std::size_t i = 0; i < net.nodes().size(); ++i) {
    const BooleanNetlist::Node& n = net.nodes()[i];
    v += fmt::format("  n{} <= {} when x({}) = '1' else {};\n", i, ref(n.high), n.input, ref(n.low));
  }
  for (std::size_t j = 0; j < m.action_bits; ++j) {
    v += fmt::format("  action({}) <= {};\n", j, ref(net.output(fmt::format("a{}", j)).ref));
  }
  v += fmt::format("  valid <= {};\n", ref(net.output("valid").ref));
  if (m.dynamic()) v += fmt::format("  advance <= {};\n", ref(net.output("advance").ref));
  v += "end architecture netlist;\n";
  if (m.dynamic()) {
    v += fmt::format(R"(
-- The dynamic controller: the mode register (reset to 0, synchronous) and its
-- switching. In mode k at the applied state, the mode becomes k+1 (mod {0}) if
-- k advances there; action and valid are the new mode's; the register takes
-- the new mode at the rising edge of clk when valid.
library ieee;
use ieee.std_logic_1164.all;
use ieee.numeric_std.all;

entity {1}_clocked is
  port (
    clk    : in  std_logic;
    rst    : in  std_logic;
    state  : in  std_logic_vector({2} downto 0);
    action : out std_logic_vector({3} downto 0);
    valid  : out std_logic;
    mode   : out std_logic_vector({4} downto 0));
end entity {1}_clocked;

architecture rtl of {1}_clocked is
  signal current   : std_logic_vector({4} downto 0) := (others => '0');
  signal next_mode : std_logic_vector({4} downto 0);
  signal advance   : std_logic;
  signal acting_valid : std_logic;
begin
  switching : entity work.{1} port map (state => state, mode => current, action => open, valid => open, advance => advance);
  next_mode <= current when advance /= '1' else
               (others => '0') when unsigned(current) = {5} else
               std_logic_vector(unsigned(current) + 1);
  acting : entity work.{1} port map (state => state, mode => next_mode, action => action, valid => acting_valid, advance => open);
  valid <= acting_valid;
  mode <= current;
  registers : process (clk)
  begin
    if rising_edge(clk) then
      if rst = '1' then
        current <= (others => '0');
      elsif acting_valid = '1' then
        current <= next_mode;
      end if;
    end if;
  end process registers;
end architecture rtl;
)",
                     m.modes, name, m.state_bits - 1, m.action_bits - 1, m.mode_bits - 1, m.modes - 1);
  }
  return v;
}

std::string bench(const CodegenModel& m, const std::string& name, const HdlTestData& d) {
  const std::size_t S = m.state_bits, B = m.mode_bits, A = m.action_bits, I = m.input_bits();
  std::string t = fmt::format("-- tb_{}.vhd: applies the vectors of {}_vectors.txt ({} of them) and compares.\n", name,
                              name, d.vector_count);
  t += "library ieee;\nuse ieee.std_logic_1164.all;\nuse std.textio.all;\n\n";
  t += fmt::format("entity tb_{0} is\nend entity tb_{0};\n\narchitecture bench of tb_{0} is\n", name);
  t += fmt::format("  signal state : std_logic_vector({} downto 0);\n", S - 1);
  if (m.dynamic())
    t += fmt::format("  signal mode : std_logic_vector({} downto 0);\n  signal advance : std_logic;\n", B - 1);
  t += fmt::format("  signal action : std_logic_vector({} downto 0);\n  signal valid : std_logic;\n", A - 1);
  if (m.dynamic()) {
    t += fmt::format(
        "  signal clk, rst : std_logic := '0';\n  signal cstate : std_logic_vector({} downto 0);\n"
        "  signal caction : std_logic_vector({} downto 0);\n  signal cvalid : std_logic;\n"
        "  signal cmode : std_logic_vector({} downto 0);\n",
        S - 1, A - 1, B - 1);
  }
  t += "begin\n";
  t += fmt::format("  dut : entity work.{} port map (state => state{}, action => action, valid => valid{});\n", name,
                   m.dynamic() ? ", mode => mode" : "", m.dynamic() ? ", advance => advance" : "");
  if (m.dynamic()) {
    t += fmt::format(
        "  wrapper : entity work.{}_clocked port map (clk => clk, rst => rst, state => cstate, action => caction, "
        "valid => cvalid, mode => cmode);\n",
        name);
  }
  t += fmt::format(R"(
  check : process
    file vectors : text open read_mode is "{0}_vectors.txt";
    variable l : line;
    variable v : std_logic_vector({1} downto 0);
    variable errors, count : natural := 0;
)",
                   name, vector_width(m) - 1);
  if (m.dynamic()) {
    t += fmt::format(
        "    file steps : text open read_mode is \"{}_sequence.txt\";\n    variable s : std_logic_vector({} downto 0);\n"
        "    variable serrors, scount : natural := 0;\n",
        name, sequence_width(m) - 1);
  }
  t += "  begin\n    while not endfile(vectors) loop\n      readline(vectors, l);\n      read(l, v);\n";
  t += fmt::format("      state <= v({} downto 0);\n", S - 1);
  if (m.dynamic()) t += fmt::format("      mode <= v({} downto {});\n", I - 1, S);
  t += "      wait for 1 ns;\n";
  t += fmt::format("      if valid /= v({0}) or (v({0}) = '1' and (action /= v({1} downto {2}){3})) then\n", I + A,
                   I + A - 1, I, m.dynamic() ? fmt::format(" or advance /= v({})", I + A + 1) : "");
  t +=
      "        errors := errors + 1;\n        if errors <= 10 then\n"
      "          report \"MISMATCH at vector \" & integer'image(count) severity error;\n        end if;\n      end if;\n"
      "      count := count + 1;\n    end loop;\n";
  t +=
      "    if errors = 0 then\n      report \"PASS: \" & integer'image(count) & \" vectors\";\n    else\n"
      "      report \"FAIL: \" & integer'image(errors) & \" of \" & integer'image(count) & \" vectors differ\" severity failure;\n"
      "    end if;\n";
  if (m.dynamic()) {
    t += fmt::format(R"(    -- The clocked wrapper over a run that switches modes: each line holds the
    -- register's mode before the step, valid, action, state.
    rst <= '1';
    cstate <= (others => '0');
    wait for 1 ns;
    clk <= '1';
    wait for 1 ns;
    clk <= '0';
    rst <= '0';
    while not endfile(steps) loop
      readline(steps, l);
      read(l, s);
      cstate <= s({0} downto 0);
      wait for 1 ns;
      if cmode /= s({1} downto {2}) or cvalid /= s({3}) or (s({3}) = '1' and caction /= s({4} downto {5})) then
        serrors := serrors + 1;
        if serrors <= 10 then
          report "MISMATCH at step " & integer'image(scount) severity error;
        end if;
      end if;
      clk <= '1';
      wait for 1 ns;
      clk <= '0';
      scount := scount + 1;
    end loop;
    if serrors = 0 then
      report "PASS: " & integer'image(scount) & " steps of the mode sequence";
    else
      report "FAIL: " & integer'image(serrors) & " of " & integer'image(scount) & " steps differ" severity failure;
    end if;
)",
                     S - 1, sequence_width(m) - 1, sequence_width(m) - B, S + A, S + A - 1, S);
  }
  t += "    wait;\n  end process check;\nend architecture bench;\n";
  return t;
}

std::string readme(const CodegenModel& m, const std::string& name, const std::string& source, const HdlTestData& d) {
  std::string r = fmt::format("# {}: the controller as VHDL\n\n", name);
  r += fmt::format(
      "Generated by `sense-engine codegen --backend vhdl` from `{}`. VHDL-2008, `ieee.std_logic_1164` (and `numeric_std` in the wrapper).\n\n",
      source);
  r += fmt::format(
      "- `{0}.vhd`: entity `{0}`, combinational and synthesizable: `state` ({1} bits){2} in, `action` ({3} bits), "
      "`valid`{4} out; one signal per BDD node (a 2:1 mux).\n",
      name, m.state_bits,
      m.dynamic() ? fmt::format(" and `mode` ({} bits, the mode after advancing)", m.mode_bits) : "", m.action_bits,
      m.dynamic() ? " and `advance`" : "");
  if (m.dynamic()) {
    r += fmt::format(
        "- entity `{0}_clocked` (same file): `clk`, `rst` (synchronous, to mode 0), `state` in; `action`, `valid` and "
        "the mode register `mode` out. The register takes the new mode at the rising edge when `valid`.\n",
        name);
  }
  r += fmt::format(
      "- `tb_{0}.vhd`: a self-checking test bench: {1} vectors in `{0}_vectors.txt`{2}; reports PASS, or FAIL with "
      "severity failure (non-zero exit status).\n\n",
      name, d.vector_count,
      m.dynamic() ? fmt::format(", and a {}-step mode-switching run of the clocked wrapper in `{}_sequence.txt`",
                                d.sequence_steps, name)
                  : "");
  r += fmt::format(
      "## Simulate (GHDL)\n\n```\nghdl -a --std=08 {0}.vhd tb_{0}.vhd\nghdl -e --std=08 tb_{0}\nghdl -r --std=08 tb_{0}\n```\n\n",
      name);
  r += "## Interface\n\n```\n" + commented(interface_lines(m, source), "") + "```\n";
  return r;
}

std::string range(const HdlRemote::Range& r) { return fmt::format("({} downto {})", r.first + r.bits - 1, r.first); }

std::string bits_literal(std::uint64_t value, std::size_t bits) {
  std::vector<bool> b(bits, false);
  for (std::size_t j = 0; j < bits; ++j) b[j] = ((value >> j) & 1) != 0;
  return "\"" + bit_string(b) + "\"";
}

// The tracking functions and the clocked remote controller (hdl_remote.hpp).
std::string remote_entities(const HdlRemote& h, const std::string& name) {
  const RemoteController& r = *h.r;
  const std::size_t S = h.state_bits, A = h.action_bits, B = h.mode_bits, P = h.plant_bits, F = r.fresh_bits;
  const std::size_t I = r.input_bits(), O = h.tracking_outputs(), T = remote_instant_bits;
  const bool dynamic = h.m->dynamic();
  std::string v = fmt::format(
      "-- {0}_remote.vhd: the remote controller as a clocked VHDL-2008 entity (backend vhdl); do not edit.\n"
      "-- Its belief is one state, kept in a register (README.md, \"The remote controller\").\n\n",
      name);
  v += fmt::format(
      "-- For each fresh bit i, whether the model's step G lets it be 1 (y(2i)) or 0 (y(2i+1)) from the state and\n"
      "-- the action (x({0} downto 0), x({1} downto {2})); G at y({3}) and C at y({4}) (x({6} downto {5}): the\n"
      "-- fresh slots' next bits).\n",
      S - 1, S + A - 1, S, 2 * F, 2 * F + 1, S + A, I - 1);
  v += "library ieee;\nuse ieee.std_logic_1164.all;\n\n";
  v += fmt::format(
      "entity {0}_tracking is\n  port (\n    x : in  std_logic_vector({1} downto 0);\n"
      "    y : out std_logic_vector({2} downto 0));\nend entity {0}_tracking;\n\n",
      name, I - 1, O - 1);
  const BooleanNetlist& net = r.tracking;
  auto tref = [&](BooleanNetlist::Ref x) {
    return BooleanNetlist::is_constant(x) ? ref(x) : fmt::format("t{}", BooleanNetlist::node_index(x));
  };
  v += fmt::format("architecture netlist of {}_tracking is\n", name);
  for (std::size_t i = 0; i < net.nodes().size(); ++i) v += fmt::format("  signal t{} : std_logic;\n", i);
  v += "begin\n";
  for (std::size_t i = 0; i < net.nodes().size(); ++i) {
    const BooleanNetlist::Node& n = net.nodes()[i];
    v += fmt::format("  t{} <= {} when x({}) = '1' else {};\n", i, tref(n.high), n.input, tref(n.low));
  }
  for (std::size_t i = 0; i < F; ++i) {
    v += fmt::format("  y({}) <= {};\n  y({}) <= {};\n", 2 * i, tref(r.can_be_one[i]), 2 * i + 1,
                     tref(r.can_be_zero[i]));
  }
  v += fmt::format("  y({}) <= {};\n  y({}) <= {};\nend architecture netlist;\n\n", 2 * F, tref(r.tracking_step),
                   2 * F + 1, tref(r.tracking_valid));
  // The remote controller.
  v += "library ieee;\nuse ieee.std_logic_1164.all;\nuse ieee.numeric_std.all;\n\n";
  v += fmt::format(
      "entity {0}_remote is\n"
      "  port (\n"
      "    clk          : in  std_logic;\n"
      "    rst          : in  std_logic;  -- synchronous: instant 0, the initial state from x0 and u0\n"
      "    x0           : in  std_logic_vector({1} downto 0);  -- the initial plant cell\n"
      "    u0           : in  std_logic_vector({2} downto 0);  -- the initial input (encoded action)\n"
      "    pkt_valid    : in  std_logic;  -- a measurement packet, stored at the rising edge unless sample\n"
      "    pkt_taken_at : in  std_logic_vector({3} downto 0);  -- the instant it was taken at\n"
      "    pkt_cell     : in  std_logic_vector({1} downto 0);\n"
      "    sample       : in  std_logic;  -- one sampling instant: the entity steps at this rising edge\n"
      "    action       : out std_logic_vector({2} downto 0);\n"
      "    status       : out std_logic_vector(1 downto 0);  -- 0 act, 1 outside the domain, 2 contradiction, 3 ambiguous\n",
      name, P - 1, A - 1, T - 1);
  if (dynamic) v += fmt::format("    mode         : out std_logic_vector({} downto 0);\n", B - 1);
  v += fmt::format(
      "    instant      : out std_logic_vector({} downto 0));  -- of the next sample\nend entity {}_remote;\n\n", T - 1,
      name);
  v += fmt::format("architecture rtl of {}_remote is\n", name);
  v += fmt::format(
      "  type actions_t is array (0 to {0}) of std_logic_vector({1} downto 0);\n"
      "  type cells_t is array (0 to {2}) of std_logic_vector({3} downto 0);\n"
      "  type instants_t is array (0 to {2}) of unsigned({4} downto 0);\n"
      "  signal s, init, advanced, c : std_logic_vector({5} downto 0);\n"
      "  signal hist : actions_t;  -- hist(j): the action sent j+1 instants ago\n"
      "  signal lost : std_logic := '0';\n"
      "  signal buf_cell : cells_t;  -- measurements by instant mod {6}\n"
      "  signal buf_at : instants_t;\n"
      "  signal buf_ok : std_logic_vector({2} downto 0) := (others => '0');\n"
      "  signal k : unsigned({4} downto 0) := (others => '0');\n"
      "  signal last, act, action_r : std_logic_vector({1} downto 0);\n"
      "  signal status_r, answer : std_logic_vector(1 downto 0);\n"
      "  signal first, ambiguous, consistent, valid : std_logic;\n"
      "  signal x_deduce, x_hidden, x_step, x_check : std_logic_vector({7} downto 0);\n"
      "  signal deduced, deduced_hidden, at_step, at_state : std_logic_vector({8} downto 0);\n"
      "  -- can be 1 / 0, per fresh bit: m from the state and action, h also from the measured next values\n"
      "  signal one_m, zero_m, one_h, zero_h, measured_next, fresh_next : std_logic_vector({9} downto 0);\n"
      "  constant no_fresh : std_logic_vector({9} downto 0) := (others => '0');\n"
      "  constant no_input : std_logic_vector({10} downto 0) := (others => '0');\n",
      h.sent_depth - 1, A - 1, h.buffer - 1, P - 1, T - 1, S - 1, h.buffer, I - 1, O - 1, F - 1, F + A - 1);
  if (dynamic) {
    v += fmt::format(
        "  signal mode_r, next_mode : std_logic_vector({} downto 0) := (others => '0');\n  signal advance : std_logic;\n",
        B - 1);
  }
  for (std::size_t o = 0; o < r.observations.size(); ++o) {
    if (r.observations[o].kind != Observation::Kind::measurement) continue;
    v += fmt::format(
        "  signal t{0} : unsigned({1} downto 0) := (others => '0');\n  signal before{0}, present{0} : std_logic;\n"
        "  signal value{0} : std_logic_vector({2} downto 0);\n",
        o, T - 1, P - 1);
  }
  v += "begin\n  last <= hist(0);\n  first <= '1' when k = 0 else '0';\n";
  for (std::size_t i = 0; i < r.slots.size(); ++i) {
    v += fmt::format("  init{} <= {};  -- {}\n", range(h.slots[i]), initial_value(h, i, bits_literal), r.slots[i].name);
  }
  const std::string index_bits = fmt::format("({} downto 0)", h.buffer_bits - 1);
  for (std::size_t o = 0; o < r.observations.size(); ++o) {
    const RemoteObservation& ob = r.observations[o];
    if (ob.kind != Observation::Kind::measurement) continue;
    v += fmt::format(
        "  -- observation {0}: the measurement of age {1} (instants), in slot {2}\n"
        "  t{0} <= k - {1};\n"
        "  before{0} <= '1' when k < {1} else '0';\n"
        "  present{0} <= '1' when before{0} = '0' and buf_ok(to_integer(t{0}{3})) = '1' and "
        "buf_at(to_integer(t{0}{3})) = t{0} else '0';\n"
        "  value{0} <= buf_cell(to_integer(t{0}{3}));\n",
        o, ob.age, r.slots[ob.slot].name, index_bits);
  }
  v += fmt::format(
      "  x_deduce <= no_fresh & last & s;\n  deduce : entity work.{0}_tracking port map (x => x_deduce, y => deduced);\n"
      "  x_hidden <= measured_next & last & s;\n"
      "  deduce_hidden : entity work.{0}_tracking port map (x => x_hidden, y => deduced_hidden);\n",
      name);
  for (std::size_t i = 0; i < F; ++i) {
    v += fmt::format(
        "  one_m({0}) <= deduced({1});\n  zero_m({0}) <= deduced({2});\n"
        "  one_h({0}) <= deduced_hidden({1});\n  zero_h({0}) <= deduced_hidden({2});\n",
        i, 2 * i, 2 * i + 1);
  }
  std::vector<std::string> ambiguous;
  const std::vector<SlotSource> sources = slot_sources(h);
  for (std::size_t i = 0; i < r.slots.size(); ++i) {
    const SlotSource& src = sources[i];
    const std::string at = range(h.slots[i]);
    switch (src.kind) {
      case SlotSource::Kind::keep: v += fmt::format("  advanced{0} <= s{0};\n", at); break;
      case SlotSource::Kind::slot: v += fmt::format("  advanced{} <= s{};\n", at, range(h.slots[src.slot])); break;
      case SlotSource::Kind::action: v += fmt::format("  advanced{} <= last;\n", at); break;
      case SlotSource::Kind::fresh: {
        const HdlRemote::Range fr{*h.fresh_first[i], h.slots[i].bits};
        const std::string one = src.measured() ? "one_m" : "one_h", zero = src.measured() ? "zero_m" : "zero_h";
        std::string value, any = "false";
        for (const std::size_t o : src.measured_by) {
          value += fmt::format("value{0} when present{0} = '1' else ", o);
          any += fmt::format(" or present{} = '1'", o);
        }
        v += fmt::format("  advanced{} <= {}{}{};  -- {}\n", at, value, one, range(fr), r.slots[i].name);
        v += fmt::format("  measured_next{} <= {};\n", range(fr),
                         src.measured() ? fmt::format("advanced{}", at) : "(others => '0')");
        ambiguous.push_back(
            fmt::format("(not ({}) and unsigned({}{} and {}{}) /= 0)", any, one, range(fr), zero, range(fr)));
        v += fmt::format("  fresh_next{} <= c{};\n", range(fr), at);
        break;
      }
    }
  }
  v += "  c <= s when first = '1' else advanced;  -- the candidate state\n";
  v += "  ambiguous <= '1' when first = '0' and (" + (ambiguous.empty() ? std::string("false") : ambiguous.front());
  for (std::size_t i = 1; i < ambiguous.size(); ++i) v += "\n    or " + ambiguous[i];
  v += ") else '0';\n";
  v += fmt::format(
      "  x_step <= fresh_next & last & s;\n  x_check <= no_input & c;\n"
      "  stepping : entity work.{0}_tracking port map (x => x_step, y => at_step);\n"
      "  checking : entity work.{0}_tracking port map (x => x_check, y => at_state);\n",
      name);
  std::string observed = "true";
  for (std::size_t o = 0; o < r.observations.size(); ++o) {
    const RemoteObservation& ob = r.observations[o];
    const std::string at = range(h.slots[ob.slot]);
    if (ob.kind == Observation::Kind::sent_action) {
      observed += fmt::format("\n    and c{} = hist({})", at, ob.age - 1);
    } else if (ob.flag) {
      const std::size_t f = h.slots[*ob.flag].first;
      observed += fmt::format(
          "\n    and ((before{0} = '1' and c({1}) = '1') or (before{0} = '0' and (present{0} = '0' or (c{2} = value{0} "
          "and c({1}) = '0'))))",
          o, f, at);
    } else {
      observed += fmt::format("\n    and (present{0} = '0' or c{1} = value{0})", o, at);
    }
  }
  v += fmt::format(
      "  consistent <= '1' when (first = '1' or at_step({0}) = '1') and ({1}at_state({2}) = '1')\n    and {3} else '0';\n",
      2 * F, r.closed ? "first = '0' or " : "", 2 * F + 1, observed);
  if (dynamic) {
    v += fmt::format(
        "  switching : entity work.{0} port map (state => c, mode => mode_r, action => open, valid => open, advance => advance);\n"
        "  next_mode <= mode_r when advance /= '1' else\n"
        "               (others => '0') when unsigned(mode_r) = {1} else\n"
        "               std_logic_vector(unsigned(mode_r) + 1);\n"
        "  acting : entity work.{0} port map (state => c, mode => next_mode, action => act, valid => valid, advance => open);\n",
        name, h.modes() - 1);
  } else {
    v += fmt::format("  acting : entity work.{} port map (state => c, action => act, valid => valid);\n", name);
  }
  v += "  answer <= \"10\" when lost = '1' else \"11\" when ambiguous = '1' else \"10\" when consistent = '0' else\n"
       "            \"01\" when valid = '0' else \"00\";\n";
  v += fmt::format(
      "  registers : process (clk)\n"
      "  begin\n"
      "    if rising_edge(clk) then\n"
      "      if rst = '1' then\n"
      "        s <= init;\n"
      "        hist <= (others => u0);\n"
      "        buf_ok <= (others => '0');\n"
      "        lost <= '0';\n"
      "        k <= (others => '0');\n"
      "        status_r <= \"00\";\n"
      "        action_r <= (others => '0');\n"
      "{0}"
      "      elsif sample = '1' then\n"
      "        status_r <= answer;\n"
      "        action_r <= act;\n"
      "        k <= k + 1;\n"
      "        if answer = \"00\" then\n"
      "          s <= c;\n"
      "{1}"
      "          for j in {2} downto 1 loop\n"
      "            hist(j) <= hist(j - 1);\n"
      "          end loop;\n"
      "          hist(0) <= act;\n"
      "        else\n"
      "          lost <= '1';\n"
      "        end if;\n"
      "      elsif pkt_valid = '1' and unsigned(pkt_taken_at) <= k and k - unsigned(pkt_taken_at) < {3} then\n"
      "        buf_cell(to_integer(unsigned(pkt_taken_at{4}))) <= pkt_cell;\n"
      "        buf_at(to_integer(unsigned(pkt_taken_at{4}))) <= unsigned(pkt_taken_at);\n"
      "        buf_ok(to_integer(unsigned(pkt_taken_at{4}))) <= '1';\n"
      "      end if;\n"
      "    end if;\n"
      "  end process registers;\n"
      "  action <= action_r;\n  status <= status_r;\n  instant <= std_logic_vector(k);\n{5}"
      "end architecture rtl;\n",
      dynamic ? "        mode_r <= (others => '0');\n" : "", dynamic ? "          mode_r <= next_mode;\n" : "",
      h.sent_depth - 1, h.buffer, index_bits, dynamic ? "  mode <= mode_r;\n" : "");
  return v;
}

std::string remote_bench(const HdlRemote& h, const std::string& name, const RemoteTrace& t) {
  const std::size_t A = h.action_bits, B = h.mode_bits, P = h.plant_bits, W = t.width, T = remote_instant_bits;
  const bool dynamic = h.m->dynamic();
  std::string v = fmt::format(
      "-- tb_{0}_remote.vhd: replays {0}_remote_trace.txt ({1} cycles, {2} samples) and compares every answer.\n"
      "library ieee;\nuse ieee.std_logic_1164.all;\nuse std.textio.all;\n\n"
      "entity tb_{0}_remote is\nend entity tb_{0}_remote;\n\narchitecture bench of tb_{0}_remote is\n"
      "  signal clk, rst, pkt_valid, sample : std_logic := '0';\n"
      "  signal x0, pkt_cell : std_logic_vector({3} downto 0);\n"
      "  signal u0, action : std_logic_vector({4} downto 0);\n"
      "  signal pkt_taken_at, instant : std_logic_vector({5} downto 0);\n"
      "  signal status : std_logic_vector(1 downto 0);\n",
      name, t.cycles, t.samples, P - 1, A - 1, T - 1);
  if (dynamic) v += fmt::format("  signal mode : std_logic_vector({} downto 0);\n", B - 1);
  v += fmt::format(
      "begin\n"
      "  dut : entity work.{0}_remote port map (clk => clk, rst => rst, x0 => x0, u0 => u0, pkt_valid => pkt_valid,\n"
      "    pkt_taken_at => pkt_taken_at, pkt_cell => pkt_cell, sample => sample, action => action, status => status{1},\n"
      "    instant => instant);\n",
      name, dynamic ? ", mode => mode" : "");
  v += fmt::format(
      "  replay : process\n"
      "    file trace : text open read_mode is \"{0}_remote_trace.txt\";\n"
      "    variable l : line;\n"
      "    variable v : std_logic_vector({1} downto 0);\n"
      "    variable errors, samples, cycle : natural := 0;\n"
      "  begin\n"
      "    while not endfile(trace) loop\n"
      "      readline(trace, l);\n"
      "      read(l, v);\n"
      "      rst <= '0';\n      pkt_valid <= '0';\n      sample <= '0';\n"
      "      if v({2} downto {3}) = \"10\" then\n        rst <= '1';\n"
      "      elsif v({2} downto {3}) = \"01\" then\n        pkt_valid <= '1';\n"
      "      else\n        sample <= '1';\n      end if;\n"
      "      x0 <= v({4} downto 0);\n      u0 <= v({5} downto {6});\n"
      "      pkt_cell <= v({4} downto 0);\n      pkt_taken_at <= v({7} downto {6});\n"
      "      wait for 1 ns;\n      clk <= '1';\n      wait for 1 ns;\n      clk <= '0';\n"
      "      if v({2} downto {3}) = \"00\" then\n"
      "        samples := samples + 1;\n"
      "        if status /= v(1 downto 0) or (v(1 downto 0) = \"00\" and action /= v({8} downto 2)){9} then\n"
      "          errors := errors + 1;\n"
      "          if errors <= 10 then\n"
      "            report \"MISMATCH at cycle \" & integer'image(cycle) severity error;\n"
      "          end if;\n"
      "        end if;\n"
      "      end if;\n"
      "      cycle := cycle + 1;\n"
      "    end loop;\n"
      "    if errors = 0 then\n"
      "      report \"PASS: \" & integer'image(samples) & \" samples of the remote controller\";\n"
      "    else\n"
      "      report \"FAIL: \" & integer'image(errors) & \" of \" & integer'image(samples) & \" samples differ\" severity failure;\n"
      "    end if;\n"
      "    wait;\n"
      "  end process replay;\nend architecture bench;\n",
      name, W - 1, W - 1, W - 2, P - 1, P + A - 1, P, P + T - 1, A + 1,
      dynamic ? fmt::format(" or mode /= v({} downto {})", A + B + 1, A + 2) : "");
  return v;
}

class VhdlBackend final : public Backend {
 public:
  std::string describe() const override {
    return "VHDL-2008 combinational entity (+ clocked mode wrapper) and a self-checking test bench";
  }
  bool emits_remote_controller() const override { return true; }
  RemoteTracking remote_tracking() const override { return RemoteTracking::one_state; }
  std::vector<GeneratedFile> generate(const BackendRequest& q, const Options&) const override {
    const HdlTestData d = hdl_test_data(q);
    std::vector<GeneratedFile> out{{q.name + ".vhd", entity(q.model, q.name, q.source)},
                                   {"tb_" + q.name + ".vhd", bench(q.model, q.name, d)},
                                   {q.name + "_vectors.txt", d.vectors}};
    if (q.model.dynamic()) out.push_back({q.name + "_sequence.txt", d.sequence});
    std::string remote_section;
    if (const auto h = hdl_remote_for(q)) {
      const RemoteTrace t = remote_trace(*h, q.seed, 100);
      out.push_back({q.name + "_remote.vhd", remote_entities(*h, q.name)});
      if (t.samples > 0) {
        out.push_back({"tb_" + q.name + "_remote.vhd", remote_bench(*h, q.name, t)});
        out.push_back({q.name + "_remote_trace.txt", t.lines});
      } else {
        q.report("no test bench for the remote controller: no initial state in the domain was found");
      }
      remote_section = hdl_remote_readme(*h, q.name, "vhd", t) +
          fmt::format("```\nghdl -a --std=08 {0}.vhd {0}_remote.vhd tb_{0}_remote.vhd\nghdl -e --std=08 tb_{0}_remote\n"
                      "ghdl -r --std=08 tb_{0}_remote\n```\n\n",
                      q.name);
    }
    out.push_back({"README.md", readme(q.model, q.name, q.source, d) + remote_section});
    return out;
  }
};

}  // namespace
}  // namespace sense::backends

SENSE_REGISTER_PLUGIN(sense::backends::VhdlBackend, backend, "vhdl", "1.0",
                      "VHDL entity of a determinised controller, with a test bench")
