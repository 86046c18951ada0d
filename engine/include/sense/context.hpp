#pragma once
// Context: the one owner of BuDDy in the process. It initialises the package
// once, installs the hooks (errors become sense::BddError instead of exit(),
// garbage collections are silent unless verbose), sizes the node table for
// large runs and hands out BDD variables. Nothing else calls bdd_init,
// bdd_setvarnum or bdd_done.
#include <sense/export.hpp>

#include <cstddef>
#include <cstdint>

namespace sense {

struct ContextOptions {
  std::size_t initial_nodes = std::size_t{1} << 20;  // node table at start (20 bytes a node)
  std::size_t cache_size = std::size_t{1} << 18;  // entries per operator cache at start
  int cache_ratio = 4;  // caches grow with the table: nodes/ratio
  std::size_t max_increase = std::size_t{1} << 23;  // nodes added per table resize at most
  // Grow the table when a garbage collection frees less than this share (BuDDy:
  // 20). Fixed points keep many large iterates alive; growing early saves most
  // collections and keeps the operator caches (which grow with the table) large.
  int min_free_percent = 70;  // two-robots reach: 21.7 s at 20, 15.8 s at 50, 13.7 s at 70
  std::size_t node_limit = 0;  // 0: unlimited
  bool verbose = false;  // report garbage collections on stderr
  // A test mode: the table grows in small steps and only when a collection frees
  // almost nothing, so BuDDy collects garbage very often. Every output must be
  // the same as without it (docs/architecture.md, "Raw node indices").
  bool gc_stress = false;
};

// The smallest initial node table the context accepts (BuDDy itself fails on
// tables of a few nodes).
inline constexpr std::size_t min_initial_nodes = 1024;

struct ContextStats {
  std::size_t allocated_nodes = 0;  // node table size
  std::size_t live_nodes = 0;  // nodes in use (including dead, uncollected ones)
  std::size_t gc_count = 0;
  int variables = 0;
  bool gc_stress = false;
};

class SENSE_API Context {
 public:
  // Initialises BuDDy with these options; throws if it was initialised before.
  static Context& init(const ContextOptions& options = {});
  // The context, initialised with default options on first use.
  static Context& get();
  static bool initialized() noexcept;

  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  ~Context();

  // Appends `count` fresh variables below all existing ones and returns the
  // index of the first. The variable order is the index order: the engine
  // never reorders, so a layout's order is fixed when it allocates.
  int allocate_variables(int count);
  int variable_count() const;

  // A hard cap on the node table (0 = none). Hitting it raises a BddError with
  // ErrorCategory::resource; the context stays usable afterwards.
  void set_node_limit(std::size_t nodes);
  std::size_t node_limit() const noexcept { return node_limit_; }

  // Grows the node table, between operations, until `nodes` are free (within
  // the node limit and the memory). A large operation that runs out of nodes
  // half-way stops for a collection and a resize, which empty the operator
  // caches, and then recomputes: Inver's step relation took 0.26 s instead of
  // 0.065 s. Rules call this before their big products.
  void reserve_nodes(std::size_t nodes);

  void set_verbose(bool verbose) noexcept;
  ContextStats stats() const;

 private:
  explicit Context(const ContextOptions& options);
  std::size_t node_limit_ = 0;
  bool gc_stress_ = false;
  int max_increase_ = 0;
};

}  // namespace sense
