// Checks generated C++ code (backend cpp, namespace ctrl) against the
// expected-actions file, like check_c.c. Usage: check_cpp EXPECTED.
#include "ctrl.hpp"

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  std::ifstream in(argv[1], std::ios::binary);
  std::string header, magic;
  std::getline(in, header);
  std::istringstream h(header);
  unsigned version = 0, modes = 0, fields = 0, values = 0, index_bytes = 0;
  unsigned long long actions = 0;
  h >> magic >> version >> modes >> fields >> values >> index_bytes >> actions;
  if (magic != "sense-expected" || modes != ctrl::modes || fields != ctrl::fields || values != ctrl::state_values ||
      actions != ctrl::actions) {
    std::cerr << "the file does not match the generated code\n";
    return 2;
  }
  const std::size_t size = 2 + (fields + 7) / 8 + values * index_bytes + (actions + 7) / 8;
  std::vector<unsigned char> r(size);
  std::size_t checked = 0, outside = 0, errors = 0;
  while (in.read(reinterpret_cast<char*>(r.data()), static_cast<std::streamsize>(size))) {
    const unsigned mode = r[0];
    const bool advance = r[1] & 1u, valid = (r[1] >> 1) & 1u;
    const unsigned char* idx = r.data() + 2 + (fields + 7) / 8;
    const unsigned char* mask = idx + values * index_bytes;
    ctrl::StateValues v{};
    ctrl::Waiting waiting{};
    for (unsigned i = 0; i < fields; ++i) waiting[i] = (r[2 + i / 8] >> (i % 8)) & 1u;
    for (unsigned i = 0; i < values; ++i) {
      std::uint64_t k = 0;
      for (unsigned j = 0; j < index_bytes; ++j) k |= std::uint64_t{idx[i * index_bytes + j]} << (8 * j);
      v[i] = ctrl::state_eta[i] * static_cast<double>(k) + ctrl::state_first[i];
    }
    ++checked;
    bool ok = true;
    const std::optional<ctrl::State> s = ctrl::encode(v, waiting);
    ctrl::Controller c;
    if (!s) {
      ok = false;
    } else if (!valid) {
      ++outside;
      ok = !ctrl::valid(*s) && !c(v, waiting) && c.mode() == 0;
    } else {
      const unsigned after = advance ? (mode + 1) % ctrl::modes : mode;
      c.reset(mode);
      const auto action = c(v, waiting);
      const auto index = ctrl::evaluate(*s, after);
      ok = ctrl::valid(*s) && ctrl::advances(*s, mode) == advance && action && c.mode() == after && index;
      if (ok) {
        std::uint64_t flat = 0, weight = 1;
        for (std::size_t i = 0; i < ctrl::action_values; ++i) {
          flat += (*index)[i] * weight;
          weight *= ctrl::action_points[i];
        }
        ok = flat < actions && ((mask[flat / 8] >> (flat % 8)) & 1u) && ctrl::decode(*index) == *action;
      }
    }
    if (!ok && ++errors <= 10)
      std::cerr << "MISMATCH record " << checked << " mode " << mode << " valid " << valid << '\n';
  }
  ctrl::StateValues off = ctrl::state_first;
  off[0] -= ctrl::state_eta[0];
  if (ctrl::encode(off)) {
    std::cerr << "MISMATCH: a value off the grid was encoded\n";
    ++errors;
  }
  std::cout << "checked " << checked << " states (" << outside << " outside the domain): " << errors << " errors\n";
  return errors || checked == 0 ? 1 : 0;
}
