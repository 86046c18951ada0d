// Backend `verilog`: a synthesizable combinational module (Verilog-2001):
// encoded state (and mode) in, action bits, valid (and advance) out, one
// wire per netlist node as a 2:1 mux; for dynamic controllers a clocked
// wrapper with the mode register; and a self-checking test bench for Icarus.
#include "common/hdl.hpp"
#include "common/hdl_remote.hpp"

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

// A netlist as wires over input vector x, node i as wire <prefix>i.
std::string netlist_wires(const BooleanNetlist& net, const std::string& prefix) {
  auto at = [&](BooleanNetlist::Ref r) {
    return BooleanNetlist::is_constant(r) ? ref(r) : fmt::format("{}{}", prefix, BooleanNetlist::node_index(r));
  };
  std::string v;
  for (std::size_t i = 0; i < net.nodes().size(); ++i) {
    const BooleanNetlist::Node& n = net.nodes()[i];
    v += fmt::format("  wire {}{} = x[{}] ? {} : {};\n", prefix, i, n.input, at(n.high), at(n.low));
  }
  return v;
}

std::string range(const HdlRemote::Range& r) { return fmt::format("[{}:{}]", r.first + r.bits - 1, r.first); }

// The tracking functions and the clocked remote controller (hdl_remote.hpp).
std::string remote_modules(const HdlRemote& h, const std::string& name) {
  const RemoteController& r = *h.r;
  const std::size_t S = h.state_bits, A = h.action_bits, B = h.mode_bits, P = h.plant_bits, F = r.fresh_bits;
  const std::size_t I = r.input_bits(), O = h.tracking_outputs();
  std::string v = fmt::format(
      "// {0}_remote.v: the remote controller as a clocked Verilog-2001 module (backend verilog); do not edit.\n"
      "// Its belief is one state, kept in a register (README.md, \"The remote controller\").\n\n",
      name);
  // The tracking functions.
  v += fmt::format(
      "// For each fresh bit i, whether the model's step G lets it be 1 (y[2i]) or 0 (y[2i+1]) from the state and\n"
      "// the action (x[{0}:0], x[{1}:{2}]); G at y[{3}] and C at y[{4}] (x[{6}:{5}]: the fresh slots' next bits).\n",
      S - 1, S + A - 1, S, 2 * F, 2 * F + 1, S + A, I - 1);
  v += fmt::format("module {}_tracking (\n  input  wire [{}:0] x,\n  output wire [{}:0] y\n);\n", name, I - 1, O - 1);
  v += netlist_wires(r.tracking, "t");
  auto tref = [&](BooleanNetlist::Ref x) {
    return BooleanNetlist::is_constant(x) ? ref(x) : fmt::format("t{}", BooleanNetlist::node_index(x));
  };
  for (std::size_t i = 0; i < F; ++i) {
    v += fmt::format("  assign y[{}] = {};\n  assign y[{}] = {};\n", 2 * i, tref(r.can_be_one[i]), 2 * i + 1,
                     tref(r.can_be_zero[i]));
  }
  v += fmt::format("  assign y[{}] = {};\n  assign y[{}] = {};\nendmodule\n\n", 2 * F, tref(r.tracking_step), 2 * F + 1,
                   tref(r.tracking_valid));
  // The remote controller.
  v += fmt::format(
      "module {0}_remote (\n"
      "  input  wire clk,\n"
      "  input  wire rst,                 // synchronous: instant 0, the initial state from x0 and u0\n"
      "  input  wire [{1}:0] x0,          // the initial plant cell\n"
      "  input  wire [{2}:0] u0,          // the initial input (encoded action)\n"
      "  input  wire pkt_valid,           // a measurement packet, stored at the rising edge unless sample\n"
      "  input  wire [{3}:0] pkt_taken_at, // the instant it was taken at\n"
      "  input  wire [{1}:0] pkt_cell,\n"
      "  input  wire sample,              // one sampling instant: the entity steps at this rising edge\n"
      "  output reg  [{2}:0] action,\n"
      "  output reg  [1:0] status,         // 0 act, 1 outside the domain, 2 contradiction, 3 ambiguous\n",
      name, P - 1, A - 1, remote_instant_bits - 1);
  if (h.m->dynamic()) v += fmt::format("  output reg  [{}:0] mode,\n", B - 1);
  v += fmt::format("  output reg  [{}:0] instant        // of the next sample\n);\n", remote_instant_bits - 1);
  v += fmt::format(
      "  reg [{0}:0] s;                    // the model's state at the last instant\n"
      "  reg [{1}:0] hist [0:{2}];          // hist[j]: the action sent j+1 instants ago\n"
      "  reg lost;\n"
      "  reg [{3}:0] buf_cell [0:{4}];      // measurements by instant mod {5}\n"
      "  reg [{6}:0] buf_at [0:{4}];\n"
      "  reg buf_ok [0:{4}];\n"
      "  integer j;\n"
      "  wire [{1}:0] last = hist[0];\n"
      "  wire first = instant == {7}'d0;\n",
      S - 1, A - 1, h.sent_depth - 1, P - 1, h.buffer - 1, h.buffer, remote_instant_bits - 1, remote_instant_bits);
  // The initial state.
  v += fmt::format("  wire [{}:0] init;\n", S - 1);
  for (std::size_t i = 0; i < r.slots.size(); ++i) {
    const std::string value =
        initial_value(h, i, [](std::uint64_t code, std::size_t bits) { return fmt::format("{}'d{}", bits, code); });
    v += fmt::format("  assign init{} = {};  // {}\n", range(h.slots[i]), value, r.slots[i].name);
  }
  // Measurements.
  const std::string tb = fmt::format("[{}:0]", h.buffer_bits - 1);
  for (std::size_t o = 0; o < r.observations.size(); ++o) {
    const RemoteObservation& ob = r.observations[o];
    if (ob.kind != Observation::Kind::measurement) continue;
    v += fmt::format(
        "  // observation {0}: the measurement of age {1} (instants), in slot {2}\n"
        "  wire [{3}:0] t{0} = instant - {4}'d{1};\n"
        "  wire before{0} = instant < {4}'d{1};\n"
        "  wire present{0} = !before{0} && buf_ok[t{0}{5}] && buf_at[t{0}{5}] == t{0};\n"
        "  wire [{6}:0] value{0} = buf_cell[t{0}{5}];\n",
        o, ob.age, r.slots[ob.slot].name, remote_instant_bits - 1, remote_instant_bits, tb, P - 1);
  }
  // The deduction: a measured slot's bits from the last state and action alone (for a missing
  // measurement), a hidden slot's also from the measured slots' next values.
  v += fmt::format("  wire [{}:0] deduced, deduced_hidden;\n  wire [{}:0] measured_next;\n", O - 1, F - 1);
  v += fmt::format("  {}_tracking deduce (.x({{{{{}{{1'b0}}}}, last, s}}), .y(deduced));\n", name, F);
  v += fmt::format("  {}_tracking deduce_hidden (.x({{measured_next, last, s}}), .y(deduced_hidden));\n", name);
  // The bits 2j (can be 1) or 2j+1 (can be 0) of a deduction, for the fresh bits of `fr`, MSB first.
  auto pick = [](const std::string& from, const HdlRemote::Range& fr, std::size_t odd) {
    std::string out;
    for (std::size_t j = fr.bits; j-- > 0;)
      out += fmt::format("{}{}[{}]", out.empty() ? "" : ", ", from, 2 * (fr.first + j) + odd);
    return "{" + out + "}";
  };
  v += fmt::format("  wire [{0}:0] advanced;\n  wire [{1}:0] fresh_next;\n", S - 1, F - 1);
  std::vector<std::string> ambiguous;
  const std::vector<SlotSource> sources = slot_sources(h);
  for (std::size_t i = 0; i < r.slots.size(); ++i) {
    const SlotSource& src = sources[i];
    const std::string at = range(h.slots[i]);
    switch (src.kind) {
      case SlotSource::Kind::keep: v += fmt::format("  assign advanced{0} = s{0};\n", at); break;
      case SlotSource::Kind::slot:
        v += fmt::format("  assign advanced{} = s{};\n", at, range(h.slots[src.slot]));
        break;
      case SlotSource::Kind::action: v += fmt::format("  assign advanced{} = last;\n", at); break;
      case SlotSource::Kind::fresh: {
        const HdlRemote::Range fr{*h.fresh_first[i], h.slots[i].bits};
        const std::string from = src.measured() ? "deduced" : "deduced_hidden";
        std::string value = pick(from, fr, 0), any = "1'b0";
        for (auto o = src.measured_by.rbegin(); o != src.measured_by.rend(); ++o) {
          value = fmt::format("present{0} ? value{0} : {1}", *o, value);
          any = fmt::format("present{} || {}", *o, any);
        }
        v += fmt::format("  wire [{}:0] next{} = {};  // {}\n", fr.bits - 1, i, value, r.slots[i].name);
        v += fmt::format("  assign advanced{} = next{};\n", at, i);
        v += fmt::format("  assign measured_next{} = {};\n", range(fr),
                         src.measured() ? fmt::format("next{}", i) : fmt::format("{}'d0", fr.bits));
        ambiguous.push_back(fmt::format("(!({}) && |({} & {}))", any, pick(from, fr, 0), pick(from, fr, 1)));
        v += fmt::format("  assign fresh_next{} = c{};\n", range(fr), at);
        break;
      }
    }
  }
  v += fmt::format("  wire [{}:0] c = first ? s : advanced;  // the candidate state\n", S - 1);
  v += "  wire ambiguous = !first && (" + (ambiguous.empty() ? std::string("1'b0") : ambiguous.front());
  for (std::size_t i = 1; i < ambiguous.size(); ++i) v += "\n    || " + ambiguous[i];
  v += ");\n";
  // Checks.
  v += fmt::format("  wire [{}:0] at_step, at_state;\n", O - 1);
  v += fmt::format("  {}_tracking stepping (.x({{fresh_next, last, s}}), .y(at_step));\n", name);
  v += fmt::format("  {}_tracking checking (.x({{{{{}{{1'b0}}}}, c}}), .y(at_state));\n", name, F + A);
  std::string observed = "1'b1";
  for (std::size_t o = 0; o < r.observations.size(); ++o) {
    const RemoteObservation& ob = r.observations[o];
    const std::string at = range(h.slots[ob.slot]);
    if (ob.kind == Observation::Kind::sent_action) {
      observed += fmt::format("\n    && c{} == hist[{}]", at, ob.age - 1);
    } else if (ob.flag) {
      const std::size_t f = h.slots[*ob.flag].first;
      observed += fmt::format(
          "\n    && (before{0} ? c[{1}] == 1'b1 : !present{0} || (c{2} == value{0} && c[{1}] == 1'b0))", o, f, at);
    } else {
      observed += fmt::format("\n    && (!present{0} || c{1} == value{0})", o, at);
    }
  }
  v += fmt::format("  wire consistent = (first || at_step[{0}]) && ({1}at_state[{2}])\n    && {3};\n", 2 * F,
                   r.closed ? "!first || " : "", 2 * F + 1, observed);
  // The controller on the candidate.
  v += fmt::format("  wire [{}:0] act;\n  wire valid;\n", A - 1);
  if (h.m->dynamic()) {
    v += fmt::format(
        "  wire advance;\n"
        "  wire [{0}:0] next_mode = advance ? (mode == {1}'d{2} ? {1}'d0 : mode + 1'b1) : mode;\n"
        "  {3} switching (.state(c), .mode(mode), .action(), .valid(), .advance(advance));\n"
        "  {3} acting (.state(c), .mode(next_mode), .action(act), .valid(valid), .advance());\n",
        B - 1, B, h.modes() - 1, name);
  } else {
    v += fmt::format("  {} acting (.state(c), .action(act), .valid(valid));\n", name);
  }
  v += "  wire [1:0] answer = lost ? 2'd2 : ambiguous ? 2'd3 : !consistent ? 2'd2 : !valid ? 2'd1 : 2'd0;\n";
  v += fmt::format(
      "  always @(posedge clk) begin\n"
      "    if (rst) begin\n"
      "      s <= init;\n"
      "      for (j = 0; j < {0}; j = j + 1) hist[j] <= u0;\n"
      "      for (j = 0; j < {1}; j = j + 1) buf_ok[j] <= 1'b0;\n"
      "      lost <= 1'b0;\n"
      "      instant <= {2}'d0;\n"
      "      status <= 2'd0;\n"
      "      action <= {3}'d0;\n"
      "{4}"
      "    end else if (sample) begin\n"
      "      status <= answer;\n"
      "      action <= act;\n"
      "      instant <= instant + 1'b1;\n"
      "      if (answer == 2'd0) begin\n"
      "        s <= c;\n"
      "{5}"
      "        for (j = {0} - 1; j > 0; j = j - 1) hist[j] <= hist[j - 1];\n"
      "        hist[0] <= act;\n"
      "      end else begin\n"
      "        lost <= 1'b1;\n"
      "      end\n"
      "    end else if (pkt_valid && pkt_taken_at <= instant && instant - pkt_taken_at < {2}'d{1}) begin\n"
      "      buf_cell[pkt_taken_at{6}] <= pkt_cell;\n"
      "      buf_at[pkt_taken_at{6}] <= pkt_taken_at;\n"
      "      buf_ok[pkt_taken_at{6}] <= 1'b1;\n"
      "    end\n"
      "  end\nendmodule\n",
      h.sent_depth, h.buffer, remote_instant_bits, A, h.m->dynamic() ? fmt::format("      mode <= {}'d0;\n", B) : "",
      h.m->dynamic() ? "        mode <= next_mode;\n" : "", tb);
  return v;
}

std::string remote_bench(const HdlRemote& h, const std::string& name, const RemoteTrace& t) {
  const std::size_t A = h.action_bits, B = h.mode_bits, P = h.plant_bits, W = t.width;
  std::string v = fmt::format(
      "// tb_{0}_remote.v: replays {0}_remote_trace.txt ({1} cycles, {2} samples) and compares every answer.\n"
      "`timescale 1ns/1ps\nmodule tb_{0}_remote;\n"
      "  localparam N = {1}, W = {3};\n"
      "  reg [W-1:0] trace [0:N-1];\n  reg [W-1:0] v;\n"
      "  reg clk, rst, pkt_valid, sample;\n"
      "  reg [{4}:0] x0, pkt_cell;\n  reg [{5}:0] u0;\n  reg [{6}:0] pkt_taken_at;\n"
      "  wire [{5}:0] action;\n  wire [1:0] status;\n  wire [{6}:0] instant;\n",
      name, t.cycles, t.samples, W, P - 1, A - 1, remote_instant_bits - 1);
  if (h.m->dynamic()) v += fmt::format("  wire [{}:0] mode;\n", B - 1);
  v += "  integer i, errors, samples;\n";
  v += fmt::format(
      "  {0}_remote dut (.clk(clk), .rst(rst), .x0(x0), .u0(u0), .pkt_valid(pkt_valid), .pkt_taken_at(pkt_taken_at),\n"
      "    .pkt_cell(pkt_cell), .sample(sample), .action(action), .status(status){1}, .instant(instant));\n",
      name, h.m->dynamic() ? ", .mode(mode)" : "");
  v += fmt::format(
      "  initial begin\n"
      "    $readmemb(\"{0}_remote_trace.txt\", trace);\n"
      "    errors = 0; samples = 0; clk = 0;\n"
      "    for (i = 0; i < N; i = i + 1) begin\n"
      "      v = trace[i];\n"
      "      rst = v[W-1:W-2] == 2'b10;\n"
      "      pkt_valid = v[W-1:W-2] == 2'b01;\n"
      "      sample = v[W-1:W-2] == 2'b00;\n"
      "      x0 = v[{1}:0];\n      u0 = v[{2}:{3}];\n"
      "      pkt_cell = v[{1}:0];\n      pkt_taken_at = v[{4}:{3}];\n"
      "      #1 clk = 1;\n      #1 clk = 0;\n"
      "      if (sample) begin\n"
      "        samples = samples + 1;\n"
      "        if (status !== v[1:0] || (v[1:0] == 2'd0 && action !== v[{5}:2]){6}) begin\n"
      "          errors = errors + 1;\n"
      "          if (errors <= 10) $display(\"MISMATCH cycle %0d: expected %b, status %b action %b\", i, v, status, action);\n"
      "        end\n"
      "      end\n"
      "    end\n"
      "    if (errors == 0) $display(\"PASS: %0d samples of the remote controller\", samples);\n"
      "    else $display(\"FAIL: %0d of %0d samples differ\", errors, samples);\n"
      "    $finish;\n"
      "  end\nendmodule\n",
      name, P - 1, P + A - 1, P, P + remote_instant_bits - 1, A + 1,
      h.m->dynamic() ? fmt::format(" || mode !== v[{}:{}]", A + B + 1, A + 2) : "");
  return v;
}

class VerilogBackend final : public Backend {
 public:
  std::string describe() const override {
    return "Verilog-2001 combinational module (+ clocked mode wrapper) and a self-checking test bench";
  }
  bool emits_remote_controller() const override { return true; }
  RemoteTracking remote_tracking() const override { return RemoteTracking::one_state; }
  std::vector<GeneratedFile> generate(const BackendRequest& q, const Options&) const override {
    const HdlTestData d = hdl_test_data(q);
    std::vector<GeneratedFile> out{{q.name + ".v", module(q.model, q.name, q.source)},
                                   {"tb_" + q.name + ".v", bench(q.model, q.name, d)},
                                   {q.name + "_vectors.txt", d.vectors}};
    if (q.model.dynamic()) out.push_back({q.name + "_sequence.txt", d.sequence});
    std::string remote_section;
    if (const auto h = hdl_remote_for(q)) {
      const RemoteTrace t = remote_trace(*h, q.seed, 100);
      out.push_back({q.name + "_remote.v", remote_modules(*h, q.name)});
      if (t.samples > 0) {
        out.push_back({"tb_" + q.name + "_remote.v", remote_bench(*h, q.name, t)});
        out.push_back({q.name + "_remote_trace.txt", t.lines});
      } else {
        q.report("no test bench for the remote controller: no initial state in the domain was found");
      }
      remote_section =
          hdl_remote_readme(*h, q.name, "v", t) +
          fmt::format(
              "```\niverilog -g2005 -o tb_{0}_remote {0}.v {0}_remote.v tb_{0}_remote.v\nvvp tb_{0}_remote\nyosys -q -p "
              "'read_verilog {0}.v {0}_remote.v; synth -top {0}_remote; stat'\n```\n\n",
              q.name);
    }
    out.push_back({"README.md", readme(q.model, q.name, q.source, d) + remote_section});
    return out;
  }
};

}  // namespace
}  // namespace sense::backends

SENSE_REGISTER_PLUGIN(sense::backends::VerilogBackend, backend, "verilog", "1.0",
                      "Verilog module of a determinised controller, with a test bench")
