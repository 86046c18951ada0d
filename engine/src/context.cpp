#include <sense/bdd.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/log.hpp>
#include <sense/memory.hpp>

#include "detail/buddy_internals.hpp"

#include <fmt/format.h>

#include <cstdlib>

#include <algorithm>
#include <climits>
#include <memory>

namespace sense {
namespace {

std::unique_ptr<Context> instance;
// Set when BuDDy ran out of memory: its tables may be gone (a failed realloc in
// bdd_noderesize leaves no node table), so nothing may touch them again.
bool poisoned = false;
std::size_t gc_count = 0;
bool verbose_gc = false;

// BuDDy calls this instead of exit(). Throwing unwinds through BuDDy's C frames
// (built with unwind tables on Debian); every BuDDy operation re-initialises
// its internal reference stack on entry, so the package stays usable.
void on_bdd_error(int code) {
  const char* text = bdd_errstring(code);
  switch (code) {
    case BDD_NODENUM:
      bdd_clear_error();  // also resets the operator caches
      throw BddError(code,
                     fmt::format("the BDD node limit ({} nodes) was reached; raise it or simplify the model",
                                 instance ? instance->node_limit() : 0),
                     ErrorCategory::resource);
    case BDD_MEMORY:
      // bdd_clear_error would reset caches that the failed resize left invalid (a SIGSEGV).
      // Stopping the package instead makes every later reference count change a no-op, so
      // the unwinding that follows frees no node; the tables are left to the process's end.
      poisoned = true;
      bddrunning = 0;
      throw BddError(code, "the BDD package ran out of memory (raise the memory limit or simplify the model)",
                     ErrorCategory::resource);
    default:
      throw BddError(code, fmt::format("BDD package error: {} (code {})", text ? text : "unknown", code),
                     ErrorCategory::internal);
  }
}

void on_bdd_gc(int pre, bddGbcStat* stat) {
  if (pre) return;
  ++gc_count;
  if (verbose_gc && stat) {
    log::detail(fmt::format("BDD garbage collection #{}: {} of {} nodes free, {} ms total", stat->num, stat->freenodes,
                            stat->nodes, stat->sumtime * 1000 / CLOCKS_PER_SEC));
  }
}

int checked_int(std::size_t value, const char* what) {
  if (value > static_cast<std::size_t>(INT_MAX)) {
    throw Error(fmt::format("{} of {} exceeds BuDDy's limit of {}", what, value, INT_MAX), ErrorCategory::usage);
  }
  return static_cast<int>(value);
}

// The growth of the table under gc_stress: 16,384 nodes at a time, once a
// collection frees less than 5 % of it (randomly determinised robot codegen:
// 163 collections and 19 s instead of 0 and 7 s; 1 % took 632 and 57 s).
constexpr int stress_increase = 16384;
constexpr int stress_min_free_percent = 5;

}  // namespace

Context& Context::init(const ContextOptions& options) {
  if (instance || bdd_isrunning()) throw Error("the BDD package is already initialised", ErrorCategory::internal);
  instance.reset(new Context(options));
  return *instance;
}

Context& Context::get() {
  if (!instance) return init();
  return *instance;
}

bool Context::initialized() noexcept { return static_cast<bool>(instance); }

Context::Context(const ContextOptions& options) : gc_stress_(options.gc_stress) {
  if (options.initial_nodes < min_initial_nodes) {
    throw Error(fmt::format("the initial node table size must be at least {} nodes (got {})", min_initial_nodes,
                            options.initial_nodes),
                ErrorCategory::usage);
  }
  const int nodes = checked_int(options.initial_nodes, "initial node table size");
  const int cache = checked_int(options.cache_size, "cache size");
  if (const int rc = bdd_init(nodes, cache); rc < 0) {
    throw BddError(rc, fmt::format("cannot initialise the BDD package: {}", bdd_errstring(rc)),
                   ErrorCategory::resource);
  }
  // Hooks must be installed after bdd_init, which installs BuDDy's defaults.
  bdd_error_hook(&on_bdd_error);
  bdd_gbc_hook(&on_bdd_gc);
  bdd_resize_hook(nullptr);
  max_increase_ = options.gc_stress ? stress_increase : checked_int(options.max_increase, "maximum table increase");
  bdd_setmaxincrease(max_increase_);
  if (options.cache_ratio > 0) bdd_setcacheratio(options.cache_ratio);
  bdd_setminfreenodes(options.gc_stress ? stress_min_free_percent : options.min_free_percent);
  verbose_gc = options.verbose;
  if (options.node_limit != 0) set_node_limit(options.node_limit);
}

Context::~Context() {
  // bdd objects destroyed after this point are harmless (delref is a no-op
  // once the package has stopped); Renaming checks bdd_isrunning(). After a
  // memory error the tables may be half gone: leave them to the process's end.
  if (!poisoned) bdd_done();
}

int Context::allocate_variables(int count) {
  if (count < 0) throw Error("negative variable count", ErrorCategory::internal);
  const int first = bdd_varnum();
  if (count == 0) return first;
  if (first + count > 0x1FFFFF) {
    throw Error(fmt::format("the model needs {} BDD variables; BuDDy supports at most {}", first + count, 0x1FFFFF),
                ErrorCategory::resource);
  }
  // bdd_setvarnum needs at least one variable; extvarnum appends below all others.
  if (first == 0) {
    if (const int rc = bdd_setvarnum(count); rc < 0) throw BddError(rc, bdd_errstring(rc), ErrorCategory::internal);
  } else {
    if (const int rc = bdd_extvarnum(count); rc < 0) throw BddError(rc, bdd_errstring(rc), ErrorCategory::internal);
  }
  return first;
}

int Context::variable_count() const { return bdd_varnum(); }

void Context::set_node_limit(std::size_t nodes) {
  const int limit = nodes == 0 ? 0 : checked_int(nodes, "node limit");
  // BuDDy accepts only limits above the current table size.
  if (limit != 0 && limit <= bdd_getallocnum()) {
    throw Error(fmt::format("node limit {} must exceed the current node table size {}", limit, bdd_getallocnum()),
                ErrorCategory::usage);
  }
  bdd_setmaxnodenum(limit);
  node_limit_ = nodes;
}

void Context::reserve_nodes(std::size_t nodes) {
  // bdd_noderesize rehashes every node; the operator caches follow the new size at the next operation.
  // Under gc_stress the table grows by just what is missing, so that it stays nearly full.
  constexpr double node_bytes = 20;
  while (static_cast<std::size_t>(bdd_getallocnum() - bdd_getnodenum()) < nodes) {
    const int before = bdd_getallocnum();
    if (node_limit_ != 0 && static_cast<std::size_t>(before) >= node_limit_) break;
    if (static_cast<double>(before) * 2 * node_bytes > static_cast<double>(available_memory())) break;
    if (gc_stress_) {
      const std::size_t missing = nodes - static_cast<std::size_t>(bdd_getallocnum() - bdd_getnodenum());
      bdd_setmaxincrease(static_cast<int>(std::min<std::size_t>(missing + stress_increase, INT_MAX / 2)));
    }
    const int rc = bdd_noderesize(1);
    if (gc_stress_) bdd_setmaxincrease(max_increase_);
    if (rc != 0 || bdd_getallocnum() <= before) break;
  }
}

void Context::set_verbose(bool verbose) noexcept { verbose_gc = verbose; }

ContextStats Context::stats() const {
  ContextStats s;
  s.allocated_nodes = static_cast<std::size_t>(bdd_getallocnum());
  s.live_nodes = static_cast<std::size_t>(bdd_getnodenum());
  s.gc_count = gc_count;
  s.gc_stress = gc_stress_;
  s.variables = bdd_varnum();
  return s;
}

}  // namespace sense
