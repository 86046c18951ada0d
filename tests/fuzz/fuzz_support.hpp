#pragma once
// What every fuzz target shares (docs/fuzzing.md): one BuDDy session, set up
// before the first input, and the rule that a sense::Error is the expected
// rejection of bad input while anything else is a finding: an exception of
// another type escapes and terminates, an internal-category error (exit 3 in
// the CLI) aborts, and the sanitizers report the rest.
#include <sense/context.hpp>
#include <sense/error.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

namespace sense::fuzz {

// Small tables to start with; the limit turns runaway inputs into a resource
// error (an expected rejection) long before libFuzzer's RSS limit.
//
// BuDDy never frees variables: every layout a target decodes appends fresh ones
// (Context::allocate_variables), a few thousand a second, and BuDDy 2.4 cannot
// be restarted within a process (bdd_done frees bdd_support's scratch array but
// keeps its size: the next session's first bdd_support writes through a null
// pointer). So a fuzzing process runs a minute at most: scripts/fuzz.sh
// restarts it on the grown corpus.
inline ContextOptions context_options() {
  ContextOptions options;
  options.initial_nodes = std::size_t{1} << 16;
  options.cache_size = std::size_t{1} << 14;
  options.node_limit = std::size_t{1} << 22;  // 80 MB of nodes
  return options;
}

inline void init_context() {
  if (!Context::initialized()) Context::init(context_options());
}

inline std::string_view text_of(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Runs one input: sense::Error is a rejection, except the internal category.
template <class F>
void run_input(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    if (e.category() == ErrorCategory::internal) {
      std::fprintf(stderr, "sense fuzz: internal error (exit 3 in the CLI): %s\n", e.what());
      std::abort();
    }
  }
}

}  // namespace sense::fuzz
