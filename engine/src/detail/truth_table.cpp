#include "detail/truth_table.hpp"

#include "detail/bdd_walk.hpp"
#include "detail/buddy_internals.hpp"

#include <sense/error.hpp>

#include <fmt/format.h>

#include <array>
#include <future>
#include <string>
#include <unordered_map>

namespace sense::detail {

TruthTable::TruthTable(std::span<const int> sorted) : sorted_vars(sorted.begin(), sorted.end()) {
  if (sorted_vars.size() > 40)
    throw Error("a truth table of more than 40 variables was asked for", ErrorCategory::internal);
  words.assign(std::max<std::uint64_t>(1, entries() / 64), 0);
}

namespace {

class Filler {
 public:
  Filler(TruthTable& t) : t_(t), n_(static_cast<int>(t.variables())), pos_(positions_by_level(t.sorted_vars)) {}

  void fill(int node, int p, std::uint64_t base) {
    if (node == 0) return;
    if (node == 1) {
      set_block(base, n_ - p);
      return;
    }
    const int q = position(node);
    if (q > p) {
      // Variables p..q-1 are don't-cares: fill the block once and copy it to the others.
      fill(node, q, base);
      const std::uint64_t combos = std::uint64_t{1} << (q - p);
      for (std::uint64_t c = 1; c < combos; ++c) copy_block(base, base | (c << (n_ - q)), n_ - q);
      return;
    }
    fill(bdd_low(node), p + 1, base);
    fill(bdd_high(node), p + 1, base | (std::uint64_t{1} << (n_ - 1 - p)));
  }

 private:
  int position(int node) const {
    const int level = bdd_var2level(bdd_var(node));
    const int p = level < static_cast<int>(pos_.size()) ? pos_[static_cast<std::size_t>(level)] : -1;
    if (p < 0) {
      throw Error(fmt::format("truth table: the BDD depends on variable {} outside the table", bdd_var(node)),
                  ErrorCategory::internal);
    }
    return p;
  }
  // Entries [base, base + 2^k), base a multiple of 2^k.
  void set_block(std::uint64_t base, int k) {
    if (k >= 6) {
      std::fill_n(t_.words.begin() + static_cast<std::ptrdiff_t>(base >> 6), std::uint64_t{1} << (k - 6), ~0ULL);
    } else {
      const std::uint64_t ones = (std::uint64_t{1} << (std::uint64_t{1} << k)) - 1;
      t_.words[base >> 6] |= ones << (base & 63);
    }
  }
  void copy_block(std::uint64_t from, std::uint64_t to, int k) {
    if (k >= 6) {
      const auto src = t_.words.begin() + static_cast<std::ptrdiff_t>(from >> 6);
      std::copy_n(src, std::uint64_t{1} << (k - 6), t_.words.begin() + static_cast<std::ptrdiff_t>(to >> 6));
    } else {
      const std::uint64_t ones = (std::uint64_t{1} << (std::uint64_t{1} << k)) - 1;
      const std::uint64_t bits = (t_.words[from >> 6] >> (from & 63)) & ones;
      t_.words[to >> 6] |= bits << (to & 63);
    }
  }

  TruthTable& t_;
  int n_;
  std::vector<int> pos_;
};

// Bottom-up construction on raw nodes. Every node held (in the memo, in a level's
// array) carries one reference of ours, so a collection that bdd_makenode starts
// keeps it; each is released when its parent is made or at the end.
class Builder {
 public:
  // The variables `sorted` (top to bottom) of a table whose entries are `words`.
  Builder(const std::vector<std::uint64_t>& words, std::span<const int> sorted)
      : words_(words), n_(static_cast<int>(sorted.size())) {
    for (int v : sorted) levels_.push_back(static_cast<unsigned>(bdd_var2level(v)));
  }
  ~Builder() {
    for (const auto& [word, node] : memo_) bdd_delref(node);
    for (int node : row_) bdd_delref(node);
    for (int node : next_) bdd_delref(node);
    for (int node : block_) bdd_delref(node);
    for (const auto& [key, node] : block_memo_) bdd_delref(node);
  }

  int build() { return build(words_); }
  int build(const std::vector<std::uint64_t>& words) {
    const int k = std::min(n_, 6);  // variables per word
    const int top = n_ - k;  // position of the word's top variable
    const std::uint64_t width = std::uint64_t{1} << k;
    const std::uint64_t mask = width == 64 ? ~0ULL : (std::uint64_t{1} << width) - 1;
    row_.clear();
    row_.reserve(words.size());
    for (std::uint64_t w : words) row_.push_back(word_node(w & mask, top, k));
    return fold(row_, top);
  }

  // The same for a chunk of at least 2^12 entries, reading only its touched blocks of 64 words.
  int build(const TableChunk& chunk) {
    const std::vector<std::uint64_t>& words = chunk.words();
    if (n_ < 12) return build(words);
    row_.clear();
    for (std::size_t b = 0; b < chunk.touched().size(); ++b) {
      if (!chunk.touched()[b]) {
        row_.push_back(0);
        continue;
      }
      // Blocks repeat (the same function of the bottom twelve variables under many
      // prefixes): one lookup instead of 63 nodes.
      const std::string key(reinterpret_cast<const char*>(words.data() + 64 * b), 64 * sizeof(std::uint64_t));
      if (const auto it = block_memo_.find(key); it != block_memo_.end()) {
        bdd_addref(it->second);
        row_.push_back(it->second);
        continue;
      }
      block_.clear();
      for (std::size_t i = 0; i < 64; ++i) block_.push_back(word_node(words[64 * b + i], n_ - 6, 6));
      const int node = fold_range(block_, n_ - 6, n_ - 12);
      bdd_addref(node);  // the memo's reference
      block_memo_.emplace(key, node);
      row_.push_back(node);
    }
    return fold(row_, n_ - 12);
  }

  // Folds `row` (referenced nodes of positions `below` and down, one per value of the
  // variables above) up to the root, referenced once for the caller.
  int fold(std::vector<int>& row, int below) { return fold_range(row, below, 0); }
  // The same for the positions [to, below) only: row becomes one node per value above `to`.
  // A level's parents are all made before its children are released, so that an exception
  // half-way (a node limit) leaves every node held exactly once, in row or next_.
  int fold_range(std::vector<int>& row, int below, int to) {
    for (int p = below - 1; p >= to; --p) {
      const unsigned level = levels_[static_cast<std::size_t>(p)];
      next_.clear();
      for (std::size_t j = 0; j < row.size() / 2; ++j) next_.push_back(make(level, row[2 * j], row[2 * j + 1]));
      for (int node : row) bdd_delref(node);
      row.swap(next_);
      next_.clear();
    }
    const int root = row.at(0);
    row.clear();
    return root;
  }

 private:
  int make(unsigned level, int low, int high) {
    const int node = low == high ? low : bdd_makenode(level, low, high);
    bdd_addref(node);
    return node;
  }
  // The node of the k variables from position `top` whose 2^k entries are the low bits of w, referenced.
  int word_node(std::uint64_t w, int top, int k) {
    if (w == 0) return 0;
    if (k == 6 && w == ~0ULL) return 1;
    if (const auto it = memo_.find(w); it != memo_.end()) {
      bdd_addref(it->second);
      return it->second;
    }
    const int node = bits_node(w, top, k);  // referenced: the memo's
    memo_.emplace(w, node);
    bdd_addref(node);
    return node;
  }
  int bits_node(std::uint64_t w, int p, int k) {
    if (k == 0) return static_cast<int>(w & 1);
    const int half = 1 << (k - 1);
    const std::uint64_t ones = (std::uint64_t{1} << half) - 1;
    const int low = bits_node(w & ones, p + 1, k - 1);
    const int high = bits_node((w >> half) & ones, p + 1, k - 1);
    const int node = make(levels_[static_cast<std::size_t>(p)], low, high);
    bdd_delref(low);
    bdd_delref(high);
    return node;
  }

  const std::vector<std::uint64_t>& words_;
  int n_;
  std::vector<unsigned> levels_;
  std::unordered_map<std::uint64_t, int> memo_;
  std::unordered_map<std::string, int> block_memo_;
  std::vector<int> row_, next_, block_;
};

// Referenced raw nodes released on the way out (an exception half-way included).
struct HeldNodes {
  std::vector<int> nodes;
  ~HeldNodes() {
    for (int n : nodes) bdd_delref(n);
  }
};

}  // namespace

TruthTable truth_table_of(const bdd& f, std::span<const int> sorted_vars) {
  TruthTable t(sorted_vars);
  Filler(t).fill(f.id(), 0, 0);
  return t;
}

bdd bdd_of(const TruthTable& table) {
  Builder b(table.words, table.sorted_vars);
  const int root = b.build();
  bdd out = adopt(root);
  bdd_delref(root);
  return out;
}

TableChunk::TableChunk(int variables)
    : words_(std::max<std::uint64_t>(1, (std::uint64_t{1} << variables) / 64), 0),
      touched_(std::max<std::uint64_t>(1, (std::uint64_t{1} << variables) / 4096), 0) {}

bool TableChunk::empty() const noexcept {
  for (std::uint8_t t : touched_) {
    if (t) return false;
  }
  return true;
}

void TableChunk::clear() noexcept {
  for (std::size_t b = 0; b < touched_.size(); ++b) {
    if (!touched_[b]) continue;
    touched_[b] = 0;
    const std::size_t end = std::min(words_.size(), 64 * (b + 1));
    std::fill(words_.begin() + static_cast<std::ptrdiff_t>(64 * b), words_.begin() + static_cast<std::ptrdiff_t>(end),
              0);
  }
}

bdd bdd_of_chunks(std::span<const int> sorted_vars, int chunk_variables,
                  const std::function<void(std::uint64_t prefix, TableChunk& chunk)>& fill) {
  const int n = static_cast<int>(sorted_vars.size());
  const int c = std::min(n, chunk_variables);
  const int top = n - c;
  if (top > 30) throw Error("a chunked truth table of more than 2^30 chunks was asked for", ErrorCategory::internal);
  const std::uint64_t count = std::uint64_t{1} << top;
  // Two chunks: the next one is filled on another thread while this one becomes a BDD (the
  // fill reads no BDD; BuDDy stays on this thread). Small chunks are not worth a thread.
  const bool ahead = count > 1 && c >= 16;
  std::array<TableChunk, 2> chunks{TableChunk(c), TableChunk(ahead ? c : 0)};
  const std::vector<std::uint64_t> none;
  Builder builder(none, sorted_vars.subspan(static_cast<std::size_t>(top)));
  HeldNodes roots;
  roots.nodes.reserve(count);
  fill(0, chunks[0]);
  for (std::uint64_t p = 0; p < count; ++p) {
    TableChunk& chunk = chunks[ahead ? p & 1 : 0];
    std::future<void> next;  // waited for on the way out, an exception included
    if (ahead && p + 1 < count) {
      TableChunk& later = chunks[(p + 1) & 1];
      next = std::async(std::launch::async, [&fill, &later, p] { fill(p + 1, later); });
    }
    if (chunk.empty()) {
      roots.nodes.push_back(0);
    } else {
      roots.nodes.push_back(builder.build(chunk));
      chunk.clear();
    }
    if (next.valid()) {
      next.get();
    } else if (!ahead && p + 1 < count) {
      fill(p + 1, chunk);
    }
  }
  Builder upper(none, sorted_vars.first(static_cast<std::size_t>(top)));
  const int root = upper.fold(roots.nodes, top);
  bdd out = adopt(root);
  bdd_delref(root);
  return out;
}

}  // namespace sense::detail
