#pragma once
// A BDD over a few variables as its truth table, and back. The explicit side of
// the hybrid engine (explicit_arena.hpp) keeps sets as bits; these two
// conversions are where it meets the BDDs, so both work in bulk: the table is
// filled range by range from the BDD's paths, and the BDD is made bottom-up
// from the table, 64 entries (six variables) at a time, on raw nodes.
#include <sense/bdd.hpp>
#include <sense/export.hpp>

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace sense::detail {

// Bit i of entry `index` of the table is the value of sorted_vars[i] counted
// from the top: entry index has bit (n-1-p) equal to the variable at position p.
// At most 40 variables (a table of 2^40 bits is far beyond what the engine
// asks for; it checks sizes first).
struct SENSE_API TruthTable {
  std::vector<int> sorted_vars;  // top to bottom by level
  std::vector<std::uint64_t> words;  // 2^n bits, entry e at words[e / 64] bit e % 64

  explicit TruthTable(std::span<const int> sorted);
  std::size_t variables() const noexcept { return sorted_vars.size(); }
  std::uint64_t entries() const noexcept { return std::uint64_t{1} << sorted_vars.size(); }
  bool test(std::uint64_t e) const noexcept { return (words[e >> 6] >> (e & 63)) & 1; }
  void set(std::uint64_t e) noexcept { words[e >> 6] |= std::uint64_t{1} << (e & 63); }
};

// The table of f; f must depend on sorted_vars only (sense::Error, internal, otherwise).
SENSE_API TruthTable truth_table_of(const bdd& f, std::span<const int> sorted_vars);

// The BDD whose truth table is `table`.
SENSE_API bdd bdd_of(const TruthTable& table);

// One chunk of a table made in chunks: entries set one by one, and only the blocks
// (64 words) that were written are read and cleared again.
class SENSE_API TableChunk {
 public:
  explicit TableChunk(int variables);
  void set(std::uint64_t entry) noexcept {
    words_[entry >> 6] |= std::uint64_t{1} << (entry & 63);
    touched_[entry >> 12] = 1;
  }
  // Entries entry + i for the bits i of `bits`, within one word of the table (entry % 64 + the
  // highest bit below 64).
  void set_bits(std::uint64_t entry, std::uint64_t bits) noexcept {
    words_[entry >> 6] |= bits << (entry & 63);
    touched_[entry >> 12] = 1;
  }
  const std::vector<std::uint64_t>& words() const noexcept { return words_; }
  const std::vector<std::uint8_t>& touched() const noexcept { return touched_; }
  bool empty() const noexcept;
  void clear() noexcept;

 private:
  std::vector<std::uint64_t> words_;
  std::vector<std::uint8_t> touched_;
};

// The BDD of a table too large to hold, made chunk by chunk: the table's entries
// whose top n − c variables spell p are chunk p, 2^c entries, c = min(n,
// chunk_variables). fill(p, chunk) sets entry i of chunk p (it gets it clear). fill may run
// on another thread, while the caller's makes the last chunk's BDD: one call at a time, in
// order of p, and it must not use BDDs.
SENSE_API bdd bdd_of_chunks(std::span<const int> sorted_vars, int chunk_variables,
                            const std::function<void(std::uint64_t prefix, TableChunk& chunk)>& fill);

}  // namespace sense::detail
