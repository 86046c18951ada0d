// Backend `vhdl`: a synthesizable combinational entity (VHDL-2008, ieee
// std_logic): encoded state (and mode) in, action bits, valid (and advance)
// out, one signal per netlist node as a conditional assignment (a 2:1 mux);
// for dynamic controllers a clocked wrapper with the mode register; and a
// self-checking test bench for GHDL.
#include "common/hdl.hpp"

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

class VhdlBackend final : public Backend {
 public:
  std::string describe() const override {
    return "VHDL-2008 combinational entity (+ clocked mode wrapper) and a self-checking test bench";
  }
  std::vector<GeneratedFile> generate(const BackendRequest& q, const Options&) const override {
    const HdlTestData d = hdl_test_data(q);
    std::vector<GeneratedFile> out{{q.name + ".vhd", entity(q.model, q.name, q.source)},
                                   {"tb_" + q.name + ".vhd", bench(q.model, q.name, d)},
                                   {q.name + "_vectors.txt", d.vectors}};
    if (q.model.dynamic()) out.push_back({q.name + "_sequence.txt", d.sequence});
    out.push_back({"README.md", readme(q.model, q.name, q.source, d)});
    return out;
  }
};

}  // namespace
}  // namespace sense::backends

SENSE_REGISTER_PLUGIN(sense::backends::VhdlBackend, backend, "vhdl", "1.0",
                      "VHDL entity of a determinised controller, with a test bench")
