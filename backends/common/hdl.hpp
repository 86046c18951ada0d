#pragma once
// Test data of the HDL backends: the vectors and mode-switching runs that
// their generated test benches read, one binary string (MSB first) a line.
//   vectors:  advance (dynamic only) | valid | action | mode | state
//   sequence: mode before the step | valid | action | state
#include "emit.hpp"

#include <sense/codegen_vectors.hpp>
#include <sense/plugin/backend.hpp>

#include <algorithm>
#include <string>

namespace sense::backends {

struct HdlTestData {
  std::string vectors, sequence;
  std::size_t vector_count = 0, sequence_steps = 0;
};

inline std::size_t vector_width(const CodegenModel& m) {
  return m.input_bits() + m.action_bits + 1 + (m.dynamic() ? 1 : 0);
}
inline std::size_t sequence_width(const CodegenModel& m) { return m.state_bits + m.action_bits + 1 + m.mode_bits; }

inline HdlTestData hdl_test_data(const BackendRequest& q) {
  const CodegenModel& m = q.model;
  HdlTestData d;
  const std::size_t outside = std::max<std::size_t>(100, q.vectors / 10);
  for (const CodegenVector& v : codegen_vectors(m, q.vectors, outside, q.seed)) {
    std::vector<bool> bits = m.encode(v.state, v.mode);
    bits = concat(bits, v.valid ? action_bits(m, v.action) : std::vector<bool>(m.action_bits, false));
    bits.push_back(v.valid);
    if (m.dynamic()) bits.push_back(v.valid && v.advance);
    d.vectors += bit_string(bits) + "\n";
    ++d.vector_count;
  }
  if (m.dynamic()) {
    for (const CodegenStep& s : codegen_mode_sequence(m, 1000, q.seed + 1)) {
      std::vector<bool> bits = m.encode(s.state, 0);
      bits.resize(m.state_bits);
      bits = concat(bits, s.valid ? action_bits(m, s.action) : std::vector<bool>(m.action_bits, false));
      bits.push_back(s.valid);
      for (std::size_t j = 0; j < m.mode_bits; ++j) bits.push_back(((s.mode_before >> j) & 1) != 0);
      d.sequence += bit_string(bits) + "\n";
      ++d.sequence_steps;
    }
  }
  return d;
}

}  // namespace sense::backends
