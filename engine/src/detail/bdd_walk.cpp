#include "detail/bdd_walk.hpp"
#include "detail/buddy_internals.hpp"

#include <sense/error.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <unordered_map>

namespace sense::detail {
namespace {

Count times_pow2(const Count& c, int k) {
  if (c == 0 || k == 0) return c;
  if (static_cast<int>(boost::multiprecision::msb(c)) + k >= 511) {
    throw Error("count exceeds 2^511", ErrorCategory::resource);
  }
  return c << k;
}

[[noreturn]] void outside_support(int var) {
  throw Error(fmt::format("internal: BDD depends on variable {} outside the expected space", var),
              ErrorCategory::internal);
}

}  // namespace

std::vector<int> sort_by_level(std::span<const int> vars) {
  std::vector<int> out(vars.begin(), vars.end());
  std::sort(out.begin(), out.end(), [](int a, int b) { return bdd_var2level(a) < bdd_var2level(b); });
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::vector<int> positions_by_level(std::span<const int> sorted_vars) {
  std::vector<int> pos(static_cast<std::size_t>(bdd_varnum()) + 1, -1);
  for (std::size_t i = 0; i < sorted_vars.size(); ++i)
    pos[static_cast<std::size_t>(bdd_var2level(sorted_vars[i]))] = static_cast<int>(i);
  return pos;
}

namespace {

struct Walker {
  std::span<const int> vars;
  std::vector<int> pos;
  int n;

  int position(int node) const {
    if (node <= 1) return n;
    const int var = bdd_var(node);
    const int p = pos[static_cast<std::size_t>(bdd_var2level(var))];
    if (p < 0) outside_support(var);
    return p;
  }
};

}  // namespace

void for_each_minterm(const bdd& f, std::span<const int> sorted_vars,
                      const std::function<bool(const std::vector<std::uint8_t>&)>& visit) {
  Walker w{sorted_vars, positions_by_level(sorted_vars), static_cast<int>(sorted_vars.size())};
  std::vector<std::uint8_t> bits(sorted_vars.size(), 0);
  // Expands the don't-care positions [from, to) and continues at node.
  std::function<bool(int, int)> walk;
  std::function<bool(int, int, int)> expand = [&](int from, int to, int node) -> bool {
    if (from == to) return walk(node, to);
    bits[static_cast<std::size_t>(from)] = 0;
    if (!expand(from + 1, to, node)) return false;
    bits[static_cast<std::size_t>(from)] = 1;
    if (!expand(from + 1, to, node)) return false;
    return true;
  };
  walk = [&](int node, int p) -> bool {
    if (node == 0) return true;
    if (node == 1) {
      if (p == w.n) return visit(bits);
      return expand(p, w.n, 1);
    }
    const int q = w.position(node);
    if (q > p) return expand(p, q, node);
    bits[static_cast<std::size_t>(q)] = 0;
    if (!walk(bdd_low(node), q + 1)) return false;
    bits[static_cast<std::size_t>(q)] = 1;
    return walk(bdd_high(node), q + 1);
  };
  walk(f.id(), 0);
}

namespace {

Wide times_pow2(Wide c, int k) { return c << k; }

// Assignments of the variables at positions >= position(node), memoised per node.
template <class N>
N count_below(const Walker& w, const bdd& f) {
  std::unordered_map<int, N> memo;
  std::function<N(int)> count = [&](int node) -> N {
    if (node == 0) return N(0);
    if (node == 1) return N(1);
    if (const auto it = memo.find(node); it != memo.end()) return it->second;
    const int p = w.position(node);
    const int lo = bdd_low(node), hi = bdd_high(node);
    N c = times_pow2(count(lo), w.position(lo) - p - 1) + times_pow2(count(hi), w.position(hi) - p - 1);
    memo.emplace(node, c);
    return c;
  };
  const int root = f.id();
  return times_pow2(count(root), w.position(root));
}

}  // namespace

Count count_minterms(const bdd& f, std::span<const int> sorted_vars) {
  Walker w{sorted_vars, positions_by_level(sorted_vars), static_cast<int>(sorted_vars.size())};
  // Below 2^127 assignments 128-bit counts are exact, and much cheaper than
  // Count's (F of Inver, 357 k nodes: 0.15 s in 512 bits).
  if (sorted_vars.size() <= 127) return count_of(count_below<Wide>(w, f));
  return count_below<Count>(w, f);
}

namespace {

// Bottom-up construction on raw node indices: the bdd class would add a
// refcount round trip per temporary, which doubles the cost of the build.
// The rule (docs/architecture.md, "Raw node indices"): every node made is
// referenced before the next one is made (only making a node can start a
// garbage collection); the waiting low children are released by the
// destructor, so an exception (a node limit hit half-way) leaves at most the
// one node under construction referenced.
class KeyBuilder {
 public:
  KeyBuilder(std::span<const int> vars) : vars_(vars), n_(static_cast<int>(vars.size())) {
    for (int v : vars) levels_.push_back(static_cast<unsigned>(bdd_var2level(v)));
  }

  // One pass over the sorted keys, as a trie is built from a sorted list: when a key leaves
  // the previous key's path at depth d, the previous key's subtree below d is complete and is
  // made bottom-up; at d it becomes the low child that waits for the high one (pending).
  // No search, no recursion, no operator cache: nodes come from bdd_makenode directly (the
  // aircraft's 135 M pairs: a third of its construction went to ITE calls and binary
  // searches). Every node is referenced while it waits, so a collection that makenode
  // triggers on a full table keeps it. The BDD is the reduced trie: equal to the keys' set.
  BDD build(const Key* begin, const Key* end) {
    if (begin == end) return 0;
    pending_.assign(static_cast<std::size_t>(n_), -1);
    for (const Key* k = begin + 1; k != end; ++k) {
      const Key prev = *(k - 1);
      if (*k == prev) continue;
      const Key diff = *k ^ prev;
      const int high_bit = diff >> 64 ? 127 - __builtin_clzll(static_cast<std::uint64_t>(diff >> 64))
                                      : 63 - __builtin_clzll(static_cast<std::uint64_t>(diff));
      const int d = n_ - 1 - high_bit;  // the depth where the keys part: prev goes low, *k high
      pending_[static_cast<std::size_t>(d)] = finish(prev, d + 1);
    }
    return finish(*(end - 1), 0);
  }
  ~KeyBuilder() {
    for (BDD p : pending_) {
      if (p >= 0) bdd_delref(p);
    }
  }

 private:
  int bit(Key k, int i) const { return static_cast<int>((k >> (n_ - 1 - i)) & 1); }

  // The subtree of key k's path from depth n up to depth `top`, referenced: at each depth the
  // key's branch holds what was made below, the other one the pending low child (if the key
  // goes high) or nothing.
  BDD finish(Key k, int top) {
    BDD val = 1;
    for (int i = n_ - 1; i >= top; --i) {
      BDD& waiting = pending_[static_cast<std::size_t>(i)];
      const bool high = bit(k, i);
      const BDD low = high ? (waiting >= 0 ? waiting : 0) : val;
      const BDD node = bdd_makenode(levels_[static_cast<std::size_t>(i)], low, high ? val : 0);
      bdd_addref(node);  // before its children lose their references: a referenced node keeps them
      bdd_delref(val);
      if (high && waiting >= 0) {
        bdd_delref(waiting);
        waiting = -1;
      }
      val = node;
    }
    return val;
  }

  std::span<const int> vars_;
  int n_;
  std::vector<unsigned> levels_;
  std::vector<BDD> pending_;
};

}  // namespace

bdd build_from_sorted_keys(std::span<const Key> keys, std::span<const int> sorted_vars) {
  if (sorted_vars.size() > 128)
    throw Error("bulk BDD construction supports at most 128 variables", ErrorCategory::internal);
  KeyBuilder builder(sorted_vars);
  const BDD root = builder.build(keys.data(), keys.data() + keys.size());  // referenced
  bdd handle = adopt(root);
  bdd_delref(root);
  return handle;
}

bdd adopt(int root) {
  if (root <= 1) return root ? bddtrue : bddfalse;
  bdd_addref(root);
  // Composing the root's top variable with the root itself is the public way
  // to obtain a handle on exactly that node.
  const int var = bdd_var(root);
  std::unique_ptr<bddPair, void (*)(bddPair*)> pair(bdd_newpair(), [](bddPair* p) { bdd_freepair(p); });
  bdd_setbddpair(pair.get(), var, root);
  bdd handle = bdd_veccompose(bdd_ithvar(var), pair.get());
  bdd_delref(root);
  return handle;
}

}  // namespace sense::detail

namespace sense::detail {

MintermSampler::MintermSampler(const bdd& f, std::span<const int> sorted_vars)
    : keep_(f), root_(f.id()), vars_(sorted_vars.begin(), sorted_vars.end()), pos_(positions_by_level(sorted_vars)) {
  if (root_ != 0) count(root_);
}

int MintermSampler::position(int node) const {
  if (node <= 1) return static_cast<int>(vars_.size());
  const int p = pos_[static_cast<std::size_t>(bdd_var2level(bdd_var(node)))];
  if (p < 0) outside_support(bdd_var(node));
  return p;
}

double MintermSampler::count(int node) const {
  if (node <= 1) return node;
  if (const auto it = counts_.find(node); it != counts_.end()) return it->second;
  const int p = position(node), lo = bdd_low(node), hi = bdd_high(node);
  const double c = std::ldexp(count(lo), position(lo) - p - 1) + std::ldexp(count(hi), position(hi) - p - 1);
  counts_.emplace(node, c);
  return c;
}

std::vector<std::uint8_t> MintermSampler::sample(std::mt19937_64& rng) const {
  std::vector<std::uint8_t> bits(vars_.size(), 0);
  std::uniform_int_distribution<int> coin(0, 1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int node = root_, p = 0;
  while (p < static_cast<int>(vars_.size())) {
    const int q = position(node);
    for (; p < q; ++p) bits[static_cast<std::size_t>(p)] = static_cast<std::uint8_t>(coin(rng));
    if (node <= 1) break;
    const int lo = bdd_low(node), hi = bdd_high(node);
    const double wl = std::ldexp(count(lo), position(lo) - q - 1);
    const double wh = std::ldexp(count(hi), position(hi) - q - 1);
    const bool high = unit(rng) * (wl + wh) >= wl;
    bits[static_cast<std::size_t>(q)] = high ? 1 : 0;
    node = high ? hi : lo;
    p = q + 1;
  }
  return bits;
}

}  // namespace sense::detail
