#pragma once
// The plant graph π(F) of a box abstraction as signed boxes, for A·v without
// the edges (DESIGN.md 4.0, the explicit side of the counts).
//
// A state whose boxes, in input order, move monotonically along every axis (a
// "chain") has B_i ∩ B_j ⊆ B_k for i < k < j: the boxes holding a cell are
// consecutive, so its union is Σ B_i - Σ (B_i ∩ B_i+1). Runs of consecutive
// boxes whose union is a box are merged first (a chain again, with fewer
// terms). Terms are grouped by shape (the widths). A term's sum is 2^d
// corners of the prefix sums of v, on a grid padded with a zero layer below
// every axis so that no corner needs a test; for a shape used often, d passes
// over the whole grid give the sums at every position and each term is one
// lookup. The transpose (Aᵀ p) scatters to the same corners or through the
// same passes, then takes suffix sums. States whose boxes are no chain keep
// the cells of their union.
#include <sense/export.hpp>
#include <sense/plant_graph.hpp>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

namespace sense {

struct PlantBoxes;

struct BoxTerms {
  struct Term {
    std::uint32_t state, corner;  // corner: the padded position of the box's lower corner
  };
  // Terms in chunks that grow to 4 MB (huge pages), never moved when
  // appending, and the parts that threads build are joined by moving chunks
  // (Inver: 80 MB of terms, where growing and merging vectors cost more than
  // computing them).
  struct Terms {
    static constexpr unsigned first_chunk = 12, last_chunk = 19;  // log2 of the terms per chunk
    std::vector<std::shared_ptr<Term[]>> chunks;
    std::size_t size = 0;
    static std::size_t capacity(std::size_t c) {
      return std::size_t{1} << std::min<std::size_t>(first_chunk + c, last_chunk);
    }
    void push_back(Term t) {
      if (left == 0) {
        left = capacity(chunks.size());
        chunks.emplace_back(new Term[left]);
        at = chunks.back().get();
      }
      *at++ = t;
      --left;
      ++size;
    }
    template <class Visit>
    void for_each(const Visit& visit) const {
      std::size_t rest = size;
      for (std::size_t c = 0; c < chunks.size(); ++c) {
        const Term* t = chunks[c].get();
        const std::size_t n = std::min(capacity(c), rest);
        for (std::size_t i = 0; i < n; ++i) visit(t[i]);
        rest -= n;
      }
    }

   private:
    // Where the next term goes. A copy shares the chunks: only the original appends.
    Term* at = nullptr;
    std::size_t left = 0;
  };
  struct Part {
    Terms plus, minus;  // + and - the sum over the box; each in state order
  };
  struct Group {
    std::vector<std::uint32_t> widths;
    std::vector<Part> parts;  // one per build range (the states of range p), in range order
    std::size_t size() const {
      std::size_t n = 0;
      for (const Part& p : parts) n += p.plus.size + p.minus.size;
      return n;
    }
  };
  std::vector<std::uint64_t> extent, stride;
  std::uint64_t states = 0;
  std::vector<std::uint64_t> padded_stride;  // extents + 1: cell c sits at Σ (c_i + 1) padded_stride_i
  std::uint64_t padded = 0;
  std::vector<Group> groups;
  std::vector<std::uint64_t> union_offsets;  // per state: its cells (non-chains only) in union_cells
  std::vector<std::uint32_t> union_cells;
  // A group goes through a table of every position (d passes in memory
  // order) when size > window_cost · padded; below, each term pays its 2^d
  // scattered corners. Measured on Inver, between 0.05 and 0.25 makes no
  // difference, 0.5 and above is slower; tests force either way.
  double window_cost = 0.1;
};

// The terms of `boxes`, deg(x) = Σ cells per state and |F| = Σ deg; nothing
// when the padded grid has 2^32 points or more or the non-chain states would
// need too many cells.
SENSE_API std::optional<BoxTerms> box_terms(const PlantBoxes& boxes, std::vector<std::uint64_t>& degree,
                                            Count& transitions);

// Whether forward_terms computes the group's sums at every position first.
SENSE_API bool windowed(const BoxTerms& terms, const BoxTerms::Group& group);

// out[k] = A v[k], exactly; false (out untouched) when some Σ v[k] ≥ 2^128.
// When every Σ v[k] < 2^64 the tables are 64-bit: half the memory traffic,
// and still exact, since every entry of A v[k] is at most Σ v[k].
SENSE_API bool forward_terms(const BoxTerms& terms, const std::vector<const std::vector<PlantGraph::Weight>*>& v,
                             std::vector<std::vector<PlantGraph::Weight>>& out);

// out = Aᵀ p modulo 2^64 or 2^128 (p = nullptr: all ones), out[y] = Σ_x p[x]
// [y ∈ U(x)]: exact when Σ p fits the type, which the caller checks. With
// Aᵀ the sums over chains need one vector: 1ᵀ A^k v = ((Aᵀ)^k 1)ᵀ v.
template <class T>
void backward_terms(const BoxTerms& terms, const std::vector<T>* p, std::vector<T>& out);

}  // namespace sense
