// Backend `verilog`: a synthesizable combinational module (Verilog-2001):
// encoded state (and mode) in, action bits, valid (and advance) out, one
// wire per netlist node as a 2:1 mux; for dynamic controllers a clocked
// wrapper with the mode register; and a self-checking test bench for Icarus.
#include "common/hdl.hpp"

#include <sense/plugin/register.hpp>

#include <fmt/format.h>

namespace sense::backends {
namespace {

std::string ref(BooleanNetlist::Ref r) {
  if (r == BooleanNetlist::zero) return "1'b0";
  if (r == BooleanNetlist::one) return "1'b1";
  return fmt::format("n{}", BooleanNetlist::node_index(r));
}

std::string module(const CodegenModel& m, const std::string& name, const std::string& source) {
  const BooleanNetlist& net = m.netlist;
  std::string v =
      fmt::format("// {}.v: the controller as a combinational Verilog-2001 module (backend verilog).\n", name);
  v += commented(interface_lines(m, source), "//");
  v += fmt::format("module {} (\n  input  wire [{}:0] state,\n", name, m.state_bits - 1);
  if (m.dynamic()) v += fmt::format("  input  wire [{}:0] mode,     // the mode after advancing\n", m.mode_bits - 1);
  v += fmt::format("  output wire [{}:0] action,\n  output wire valid{}\n);\n", m.action_bits - 1,
                   m.dynamic() ? ",\n  output wire advance   // the given mode advances at this state" : "");
  v += fmt::format("  wire [{}:0] x = {};\n", m.input_bits() - 1, m.dynamic() ? "{mode, state}" : "state");
  v += "  // node i = x[input] ? high : low\n";
  for (std::size_t i = 0; i < net.nodes().size(); ++i) {
    const BooleanNetlist::Node& n = net.nodes()[i];
    v += fmt::format("  wire n{} = x[{}] ? {} : {};\n", i, n.input, ref(n.high), ref(n.low));
  }
  for (std::size_t j = 0; j < m.action_bits; ++j) {
    v += fmt::format("  assign action[{}] = {};\n", j, ref(net.output(fmt::format("a{}", j)).ref));
  }
  v += fmt::format("  assign valid = {};\n", ref(net.output("valid").ref));
  if (m.dynamic()) v += fmt::format("  assign advance = {};\n", ref(net.output("advance").ref));
  v += "endmodule\n";
  if (m.dynamic()) {
    v += fmt::format(R"(
// The dynamic controller: the mode register (reset to 0, synchronous) and its
// switching. In mode k at the applied state, the mode becomes k+1 (mod {0}) if
// k advances there; action and valid are the new mode's; the register takes
// the new mode at the rising edge of clk when valid.
module {1}_clocked (
  input  wire clk,
  input  wire rst,
  input  wire [{2}:0] state,
  output wire [{3}:0] action,
  output wire valid,
  output reg  [{4}:0] mode
);
  wire advance;
  wire [{4}:0] next_mode = advance ? (mode == {6}'d{5} ? {6}'d0 : mode + 1'b1) : mode;
  {1} switching (.state(state), .mode(mode), .action(), .valid(), .advance(advance));
  {1} acting (.state(state), .mode(next_mode), .action(action), .valid(valid), .advance());
  always @(posedge clk) begin
    if (rst) mode <= {6}'d0;
    else if (valid) mode <= next_mode;
  end
endmodule
)",
                     m.modes, name, m.state_bits - 1, m.action_bits - 1, m.mode_bits - 1, m.modes - 1, m.mode_bits);
  }
  return v;
}

std::string bench(const CodegenModel& m, const std::string& name, const HdlTestData& d) {
  const std::size_t S = m.state_bits, B = m.mode_bits, A = m.action_bits, I = m.input_bits();
  std::string t = fmt::format("// tb_{}.v: applies {} vectors from {}_vectors.txt and compares.\n`timescale 1ns/1ps\n",
                              name, d.vector_count, name);
  t += fmt::format("module tb_{};\n  localparam N = {}, W = {};\n  reg [W-1:0] vectors [0:N-1];\n  reg [W-1:0] v;\n",
                   name, d.vector_count, vector_width(m));
  t += fmt::format("  reg [{}:0] state;\n", S - 1);
  if (m.dynamic()) t += fmt::format("  reg [{}:0] mode;\n  wire advance;\n", B - 1);
  t += fmt::format("  wire [{}:0] action;\n  wire valid;\n  integer i, errors;\n", A - 1);
  t += fmt::format("  {} dut (.state(state){}, .action(action), .valid(valid){});\n", name,
                   m.dynamic() ? ", .mode(mode)" : "", m.dynamic() ? ", .advance(advance)" : "");
  t += fmt::format("  initial begin\n    $readmemb(\"{}_vectors.txt\", vectors);\n    errors = 0;\n", name);
  t += "    for (i = 0; i < N; i = i + 1) begin\n      v = vectors[i];\n";
  t += fmt::format("      state = v[{}:0];\n", S - 1);
  if (m.dynamic()) t += fmt::format("      mode = v[{}:{}];\n", I - 1, S);
  t += "      #1;\n";
  const std::string exp_valid = fmt::format("v[{}]", I + A);
  t += fmt::format("      if (valid !== {0} || ({0} && (action !== v[{1}:{2}]{3}))) begin\n", exp_valid, I + A - 1, I,
                   m.dynamic() ? fmt::format(" || advance !== v[{}]", I + A + 1) : "");
  t +=
      "        errors = errors + 1;\n        if (errors <= 10) $display(\"MISMATCH vector %0d: %b gives valid %b action %b\", i, v, valid, action);\n      end\n    end\n";
  if (m.dynamic()) {
    t += fmt::format(
        "    if (errors == 0) $display(\"PASS: %0d vectors\", N);\n    else $display(\"FAIL: %0d of %0d vectors differ\", errors, N);\n");
    t += "    run_sequence;\n    $finish;\n  end\n";
    // The clocked wrapper over the mode-switching run.
    t += fmt::format(R"(
  // The clocked wrapper over a run that switches modes ({0}_sequence.txt):
  // each line holds the register's mode before the step, valid, action, state.
  localparam M = {1}, SW = {2};
  reg [SW-1:0] steps [0:M-1];
  reg [SW-1:0] s;
  reg clk, rst;
  reg [{3}:0] cstate;
  wire [{4}:0] caction;
  wire cvalid;
  wire [{5}:0] cmode;
  integer j, serrors;
  {0}_clocked wrapper (.clk(clk), .rst(rst), .state(cstate), .action(caction), .valid(cvalid), .mode(cmode));
  task run_sequence;
    begin
      $readmemb("{0}_sequence.txt", steps);
      serrors = 0;
      clk = 0; rst = 1; cstate = 0;
      #1 clk = 1; #1 clk = 0; rst = 0;
      for (j = 0; j < M; j = j + 1) begin
        s = steps[j];
        cstate = s[{3}:0];
        #1;
        if (cmode !== s[SW-1:SW-{6}] || cvalid !== s[{7}] || (s[{7}] && caction !== s[{8}:{9}])) begin
          serrors = serrors + 1;
          if (serrors <= 10) $display("MISMATCH step %0d: %b gives mode %b valid %b action %b", j, s, cmode, cvalid, caction);
        end
        clk = 1; #1 clk = 0;
      end
      if (serrors == 0) $display("PASS: %0d steps of the mode sequence", M);
      else $display("FAIL: %0d of %0d steps differ", serrors, M);
    end
  endtask
)",
                     name, d.sequence_steps, sequence_width(m), S - 1, A - 1, B - 1, B, S + A, S + A - 1, S);
  } else {
    t +=
        "    if (errors == 0) $display(\"PASS: %0d vectors\", N);\n    else $display(\"FAIL: %0d of %0d vectors differ\", errors, N);\n    $finish;\n  end\n";
  }
  t += "endmodule\n";
  return t;
}

std::string readme(const CodegenModel& m, const std::string& name, const std::string& source, const HdlTestData& d) {
  std::string r = fmt::format("# {}: the controller as Verilog\n\n", name);
  r += fmt::format("Generated by `sense-engine codegen --backend verilog` from `{}`.\n\n", source);
  r += fmt::format(
      "- `{0}.v`: module `{0}`, combinational and synthesizable: `state` ({1} bits){2} in, `action` ({3} bits), "
      "`valid`{4} out; one wire per BDD node (a 2:1 mux).\n",
      name, m.state_bits,
      m.dynamic() ? fmt::format(" and `mode` ({} bits, the mode after advancing)", m.mode_bits) : "", m.action_bits,
      m.dynamic() ? " and `advance`" : "");
  if (m.dynamic()) {
    r += fmt::format(
        "- module `{0}_clocked` (same file): `clk`, `rst` (synchronous, to mode 0), `state` in; `action`, `valid` and "
        "the mode register `mode` out. The register takes the new mode at the rising edge when `valid`.\n",
        name);
  }
  r += fmt::format(
      "- `tb_{0}.v`: a self-checking test bench: {1} vectors in `{0}_vectors.txt`{2}; prints PASS or FAIL.\n\n", name,
      d.vector_count,
      m.dynamic() ? fmt::format(", and a {}-step mode-switching run of the clocked wrapper in `{}_sequence.txt`",
                                d.sequence_steps, name)
                  : "");
  r += fmt::format("## Simulate (Icarus Verilog)\n\n```\niverilog -g2005 -o tb_{0} {0}.v tb_{0}.v\nvvp tb_{0}\n```\n\n",
                   name);
  r += fmt::format("## Count cells (Yosys)\n\n```\nyosys -q -p 'read_verilog {0}.v; synth -top {0}; stat'\n```\n\n",
                   name);
  r += "## Interface\n\n```\n" + commented(interface_lines(m, source), "") + "```\n";
  return r;
}

class VerilogBackend final : public Backend {
 public:
  std::string describe() const override {
    return "Verilog-2001 combinational module (+ clocked mode wrapper) and a self-checking test bench";
  }
  std::vector<GeneratedFile> generate(const BackendRequest& q, const Options&) const override {
    const HdlTestData d = hdl_test_data(q);
    std::vector<GeneratedFile> out{{q.name + ".v", module(q.model, q.name, q.source)},
                                   {"tb_" + q.name + ".v", bench(q.model, q.name, d)},
                                   {q.name + "_vectors.txt", d.vectors}};
    if (q.model.dynamic()) out.push_back({q.name + "_sequence.txt", d.sequence});
    out.push_back({"README.md", readme(q.model, q.name, q.source, d)});
    return out;
  }
};

}  // namespace
}  // namespace sense::backends

SENSE_REGISTER_PLUGIN(sense::backends::VerilogBackend, backend, "verilog", "1.0",
                      "Verilog module of a determinised controller, with a test bench")
