#pragma once
// The explicit side of the hybrid engine: a game's arena as bits, for the
// fixed points that are faster on an explicit graph than on BDDs.
//
// The games of the shipped rules are shift registers: each state slot is fresh
// (its next value drawn from G, which reads a few slots: x1 and the applied
// action) or a copy of another slot or of the action. Exactly one slot, the
// receiver (u1), copies the action. A set of states is stored as one 64-bit
// word per value of the other slots, bit r standing for receiver value r. Then
// for a state s and a successor t the values of Z over every action a are one
// word (t with the receiver free), and the controllable predecessor is
//   pre(s) = valid(s) ∧ G(s) ≠ ∅ ∧ ⋀_{t ∈ G(s)} Z[word(t)] ≠ 0,
// a few word loads per state (and the word itself is the set of winning actions).
// The arena holds G explicitly: for each value of the slots G reads, the list
// of its successors' fresh values. Where G is a union of parts that each read
// fewer slots (rule information's windows: the input applied is one of several
// sent actions, y' ∈ F(y, w_i) for some i), it holds each part's lists apart,
// |X|·|U| keys per part instead of |X|·|U|^W, and G(s) is the union of the
// parts' successors where every part has one (empty elsewhere).
//
// The arena also holds G backwards where it fits, so that a fixed point's next iteration
// recomputes only the predecessors of what its last one changed (predecessors_of).
//
// A part of G that reads the action (an actuator delay of 0) is keyed by it as well, and each
// action is checked against its own successors (bit a of their words); such arenas keep no
// backward index. Supported when a slot copies the action, the receiver has at most 64 values, G gives
// only grid points, and the sets fit the byte budget; `make` says why not otherwise.
#include <sense/bdd.hpp>
#include <sense/export.hpp>
#include <sense/game.hpp>

#include "detail/space_codec.hpp"

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace sense::detail {

class SENSE_API ExplicitArena {
 public:
  using Bits = std::vector<std::uint64_t>;
  static constexpr std::size_t max_parts = 8;  // of G stored apart; more: G as one

  // The arena of `game`, or nullptr with the reason in `why_not`.
  static std::unique_ptr<ExplicitArena> make(const Game& game, std::uint64_t max_bytes, std::string& why_not);

  std::size_t words() const noexcept { return words_; }
  std::uint64_t states() const noexcept { return states_; }  // words × receiver values
  std::size_t table_variables() const noexcept { return table_vars_.size(); }
  std::uint64_t transitions() const noexcept;
  std::size_t parts() const noexcept { return parts_.size(); }  // of G, stored apart
  bool keyed_by_action() const noexcept { return keyed_by_action_; }  // a part of G reads the action

  Bits none() const { return Bits(words_, 0); }
  const Bits& valid() const noexcept { return valid_; }
  // A set of the game's states (over its state space) as bits, and back.
  Bits from_bdd(const bdd& states) const;
  bdd to_bdd(const Bits& states) const;
  // The states of `care` (all when null) with an action all of whose successors lie in z.
  Bits pre_states(const Bits& z, const Bits* care) const;
  // The pairs of pre(z_k) ∧ layer_k over the game's pair space, for disjoint layers: the
  // controller of a fixed point as one BDD, made in chunks. Null when the pair space's
  // variables do not allow it (then Game::pre_within gives the same pairs).
  bool pairs_in_chunks() const noexcept { return pairs_in_chunks_; }
  // chunk_variables: the bottom variables of one chunk (tests make chunks small).
  std::optional<bdd> pairs(std::span<const Bits* const> z, std::span<const Bits* const> layers,
                           int chunk_variables = 24) const;
  // An attractor's layers as the order in which its states were reached, one number per state
  // (2 bytes, where keeping every layer's reached set would take a word per word and layer):
  // 0 never, 1 before the first layer, k + 1 in layer k. The pairs of pre(reached before it) ∧
  // the layer of every layer at once: a state of rank k > 1 with the actions all of whose
  // successors have a rank in 1..k−1. Null as pairs() is.
  using Ranks = std::vector<std::uint16_t>;
  static constexpr std::uint16_t max_rank = 0xffff;
  Ranks no_ranks() const { return Ranks(states_ + 16, 0); }  // padded: words are read sixteen at a time
  void set_ranks(Ranks& ranks, const Bits& states, std::uint16_t rank) const;
  std::optional<bdd> attractor_pairs(const Ranks& ranks, int chunk_variables = 24) const;
  // The states with a successor in a word where `changed` has a state: a superset of the
  // states whose pre differs between two sets that differ on `changed` only, so that a fixed
  // point recomputes only those (the frontier). Null when the arena keeps no index of
  // predecessors, or marking them would cost more than Game::frontier_share of a whole pre.
  std::optional<Bits> predecessors_of(const Bits& changed) const;
  bool indexes_predecessors() const noexcept { return reverse_.has_value(); }

 private:
  ExplicitArena() = default;
  using Keys = std::array<std::uint64_t, max_parts>;  // a state's key in each part of G
  struct Digit {
    std::uint64_t radix = 1;  // the slot's points
    Keys key_coefficients{};  // in the key of each part of G (0: the part does not read the slot)
    std::uint64_t admit_coefficient = 0;  // in the key of the admissible actions
    std::uint64_t successor_coefficient = 0;  // in the successor's word (the slot is copied)
    std::vector<std::uint64_t> table_bits;  // the slot's value -> its bits in the truth-table index
    std::uint64_t stride = 0;  // in the word (the receiver: 0)
    std::vector<std::uint64_t> pair_bits;  // the slot's value -> its bits in the pair table's index
    std::vector<std::vector<int>> pair_positions;  // per axis, bit j -> position among pair_vars_
    std::vector<std::uint64_t> axis_sizes;
  };
  // The values of a slot whose axis codes lie in the ranges [lo, hi] of its axes.
  static std::vector<std::uint64_t> values_within(const Digit& d, const std::vector<std::uint64_t>& lo,
                                                  const std::vector<std::uint64_t>& hi);
  // The actions among `among` (bits) all of whose successors from state (w, r) lie in z, G admits,
  // and that exist (0 when the state has no successor); *_w: the word's parts of the keys.
  std::uint64_t winning_actions(const Bits& z, const Keys& key_w, std::uint64_t base_w, std::uint64_t admit_w,
                                std::uint64_t r, std::uint64_t among) const;
  // The same with z given by z_word(word, among): the receivers of `among` that z holds in the word.
  template <class ZWord>
  std::uint64_t winning_actions_in(ZWord&& z_word, const Keys& key_w, std::uint64_t base_w, std::uint64_t admit_w,
                                   std::uint64_t r, std::uint64_t among) const;
  // The pairs over the pair space of the states of `candidates`, each with the actions
  // actions_of(w, r, key_w, base_w, admit_w, among) of the chunk's actions `among`.
  template <class ActionsOf>
  std::optional<bdd> pairs_of(const Bits& candidates, int chunk_variables, ActionsOf&& actions_of) const;
  template <class Visit>
  void for_each_word(std::size_t begin, std::size_t end, Visit&& visit) const;

  std::vector<Digit> digits_;  // the other slots, first fastest
  Digit receiver_;
  std::size_t words_ = 0;
  std::uint64_t states_ = 0;
  std::vector<int> table_vars_;  // the state space's variables, top to bottom
  std::vector<int> pair_vars_;  // the pair space's
  Digit action_;  // the action's pair bits and positions
  bool pairs_in_chunks_ = false;  // every axis's bits lie most significant first in pair_vars_
  struct Part {
    std::vector<std::uint64_t> offsets;  // the part's key -> its successors [offsets[k], offsets[k+1])
    std::vector<std::uint64_t> succ;  // each successor's fresh slots in the successor's word
  };
  std::vector<Part> parts_;  // G = their union (one part: G as it is)
  // G backwards: for each value of the fresh slots (and of the slots a part reads that a
  // successor also copies), the predecessors each part gives it, and how a successor's word
  // fixes its predecessors' other slots.
  struct Reverse {
    static constexpr int fresh = -1, receiver = -2;
    static constexpr std::uint64_t any_receiver = 64;  // in an entry: the part does not read it
    std::vector<int> copy_of;  // per digit of a successor's word: fresh, receiver, or the digit it copies
    std::vector<std::uint64_t> fresh_weight;  // per digit: its weight in the fresh index (fresh digits)
    std::uint64_t fresh_values = 1;
    std::vector<char> copied;  // per digit of a state: whether a successor's digit copies it
    bool receiver_copied = false;
    int receiver_digit = -1;  // the one digit that copies the receiver (-1: none, or several)
    double marks_per_word = 0;  // predecessor words marked per changed word, on average
    double pre_reads = 0;  // successors a whole pre reads
    struct PartIndex {
      std::vector<std::uint64_t> overlap_weight;  // per digit read and copied: its weight in the lookup
      std::uint64_t receiver_overlap_weight = 0;  // the receiver's, when read and copied
      std::vector<std::uint64_t> offsets;  // lookup -> [offsets[i], offsets[i+1]) in entries
      // A predecessor: its word's part from the digits the part reads and no successor copies,
      // times 128, plus its receiver when read and not copied (else any_receiver).
      std::vector<std::uint64_t> entries;
      std::vector<std::size_t> free;  // the digits this part neither reads nor sees copied
    };
    std::vector<PartIndex> parts;
  };
  std::optional<Reverse> reverse_;
  // The keys, successor base and admit key of word w (its digits decoded: for sparse sets).
  void word_keys(std::size_t w, Keys& key, std::uint64_t& base, std::uint64_t& admit) const;
  std::vector<std::uint64_t> admit_;  // the actions G admits, per value of the slots it reads for them
  Bits valid_;
  unsigned threads_ = 1;
  double frontier_share_ = 0.25;  // Game::set_frontier_share
  bool keyed_by_action_ = false;
  // When the receiver's variables are the bottom k ≤ 6 of the table's, a word of states is
  // one 2^k-bit field of a table word: per byte of it, the receiver bits it holds (gather), and
  // per byte of a word, its field bits (scatter). k = 0: not so.
  int receiver_field_bits_ = 0;
  std::array<std::array<std::uint64_t, 256>, 8> gather_{}, scatter_{};
};

// Set algebra on bits of one arena.
inline bool none_of(const ExplicitArena::Bits& a) {
  for (std::uint64_t w : a) {
    if (w) return false;
  }
  return true;
}
SENSE_API std::uint64_t count_of(const ExplicitArena::Bits& a);

}  // namespace sense::detail
