#pragma once
// How the `c` and `cpp` backends write the netlist: one function per node
// (readable, and what a compiler inlines best for small controllers), or a
// constant node table walked by a loop. A randomly determinised robot
// controller has 839,301 nodes: as functions that is 70 MB of C that GCC did
// not compile in 13 minutes and 18 GB; as a table it is 20 MB of data that
// compiles in seconds, and the walk takes as many steps as the functions'
// calls.
#include <sense/boolean_netlist.hpp>
#include <sense/error.hpp>
#include <sense/plugin/options.hpp>

#include <fmt/format.h>

#include <cstdint>
#include <string>

namespace sense::backends {

enum class NetlistForm { functions, table };

// Above this many nodes, form=auto writes a table.
inline constexpr std::size_t table_form_above = 20000;

inline OptionSpec netlist_form_option() {
  return {"form",
          OptionType::text,
          std::string("auto"),
          fmt::format("functions (one per netlist node), table (a constant node table and a loop) or auto (a table "
                      "above {} nodes)",
                      table_form_above),
          false,
          {"auto", "functions", "table"}};
}

inline NetlistForm netlist_form(const Options& options, const BooleanNetlist& net, const std::string& backend) {
  const std::string& form = options.text("form");
  if (form == "functions") return NetlistForm::functions;
  if (form == "table") return NetlistForm::table;
  if (form == "auto") return net.nodes().size() > table_form_above ? NetlistForm::table : NetlistForm::functions;
  throw Error(fmt::format("{}: option form must be functions, table or auto, not '{}'", backend, form),
              ErrorCategory::usage);
}

// The form in words, for the generated README.
inline std::string netlist_form_text(NetlistForm form, const BooleanNetlist& net) {
  return form == NetlistForm::functions
      ? fmt::format("one function per node, {} nodes", net.nodes().size())
      : fmt::format("a constant table of {} nodes and a loop that walks it", net.nodes().size());
}

// The node table as the initialiser of an array of 3 * max(1, nodes) unsigned
// 32-bit integers, input, low, high per node (references: 0 false, 1 true,
// r >= 2 node r - 2). An empty netlist gets one unused node, because neither C
// nor C++ allows an empty array.
inline std::string node_table_initialiser(const BooleanNetlist& net) {
  const std::size_t n = net.nodes().size();
  if (n == 0) return "  0, 0, 0\n";
  std::string out;
  out.reserve(n * 24);
  for (std::size_t i = 0; i < n; ++i) {
    const BooleanNetlist::Node& node = net.nodes()[i];
    out +=
        fmt::format("{}{}, {}, {}{}", i % 4 == 0 ? "  " : " ", node.input, node.low, node.high, i + 1 < n ? "," : "");
    if (i % 4 == 3 || i + 1 == n) out += '\n';
  }
  return out;
}

inline std::size_t node_table_entries(const BooleanNetlist& net) {
  return 3 * (net.nodes().empty() ? std::size_t{1} : net.nodes().size());
}

}  // namespace sense::backends
