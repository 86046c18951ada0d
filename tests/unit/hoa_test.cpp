#include <sense/error.hpp>
#include <sense/hoa.hpp>
#include <sense/omega_automaton.hpp>

#include "test_util.hpp"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace sense {
namespace {

using test::message_of;
using ::testing::HasSubstr;

OmegaAutomaton read(std::string_view text) { return read_hoa(text, "test.hoa"); }
std::string error_of(std::string_view text) {
  return message_of([&] { read(text); });
}

// The 1-based line of the first occurrence of `needle` in `text`.
std::size_t line_of(std::string_view text, std::string_view needle) {
  const std::size_t at = text.find(needle);
  EXPECT_NE(at, std::string_view::npos) << needle;
  return 1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
}
// "test.hoa:LINE: " for the line of `needle`.
std::string at_line(std::string_view text, std::string_view needle) {
  return fmt::format("test.hoa:{}: ", line_of(text, needle));
}

bool accepts(const OmegaAutomaton& a, std::vector<Letter> prefix, std::vector<Letter> cycle) {
  return a.accepts(prefix, cycle);
}

// Both automata have the same states, names, table and acceptance.
void expect_same(const OmegaAutomaton& a, const OmegaAutomaton& b) {
  ASSERT_EQ(a.propositions(), b.propositions());
  ASSERT_EQ(a.states(), b.states());
  EXPECT_EQ(a.initial(), b.initial());
  EXPECT_EQ(a.acceptance().to_hoa(), b.acceptance().to_hoa());
  EXPECT_EQ(a.mark_count(), b.mark_count());
  for (std::size_t q = 0; q < a.states(); ++q) {
    EXPECT_EQ(a.state_name(q), b.state_name(q));
    for (Letter l = 0; l < a.letters(); ++l) {
      EXPECT_EQ(a.next(q, l), b.next(q, l)) << q << " " << l;
      EXPECT_EQ(a.marks(q, l), b.marks(q, l)) << q << " " << l;
    }
  }
}

// --- Examples -----------------------------------------------------------------------------

// The HOA specification's first example: transition-based Rabin, explicit labels,
// incomplete in state 0 (no edge on !a & !b).
const char* rabin = R"(HOA: v1
States: 2
Start: 0
acc-name: Rabin 1
Acceptance: 2 (Fin(0) & Inf(1))
AP: 2 "a" "b"
--BODY--
State: 0 "a U b"   /* An example of named state */
  [0 & !1] 0 {0}
  [1] 1 {0}
State: 1
  [t] 1 {1}
--END--
)";

TEST(Hoa, RabinWithExplicitLabelsIsCompletedWithARejectingSink) {
  const OmegaAutomaton a = read(rabin);
  ASSERT_EQ(a.states(), 3u);
  EXPECT_EQ(a.propositions(), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(a.initial(), 0u);
  EXPECT_EQ(a.acceptance().to_hoa(), "Fin(0) & Inf(1)");
  EXPECT_EQ(a.mark_count(), 2u);
  EXPECT_EQ(a.state_name(0), "a U b");
  EXPECT_EQ(a.state_name(2), "sink");
  // Letters: bit 0 is a, bit 1 is b.
  EXPECT_EQ(a.next(0, 0b01), 0u);
  EXPECT_EQ(a.marks(0, 0b01), 0b01u);
  EXPECT_EQ(a.next(0, 0b10), 1u);
  EXPECT_EQ(a.next(0, 0b11), 1u);
  EXPECT_EQ(a.next(0, 0b00), 2u);
  for (Letter l = 0; l < 4; ++l) {
    EXPECT_EQ(a.next(1, l), 1u);
    EXPECT_EQ(a.marks(1, l), 0b10u);
    EXPECT_EQ(a.next(2, l), 2u);
    EXPECT_EQ(a.marks(2, l), 0u);  // seeing nothing infinitely often violates Inf(1)
  }
  EXPECT_TRUE(accepts(a, {0b01, 0b01}, {0b10}));  // a U b
  EXPECT_TRUE(accepts(a, {}, {0b11}));
  EXPECT_FALSE(accepts(a, {}, {0b01}));  // a forever
  EXPECT_FALSE(accepts(a, {0b01}, {0b00}));  // into the sink
  EXPECT_FALSE(accepts(a, {0b00}, {0b10}));
}

TEST(Hoa, StateBasedRabinWithImplicitLabels) {
  const char* text = R"(HOA: v1
States: 3
Start: 0
acc-name: Rabin 1
Acceptance: 2 (Fin(0) & Inf(1))
AP: 2 "a" "b"
--BODY--
State: 0 "a U b" { 0 }
  2  /* !a  & !b */
  0  /*  a  & !b */
  1  /* !a  &  b */
  1  /*  a  &  b */
State: 1 { 1 }
  1 1 1 1       /* four transitions on one line */
State: 2 "sink state" { 0 }
  2 2 2 2
--END--
)";
  const OmegaAutomaton a = read(text);
  ASSERT_EQ(a.states(), 3u);  // complete: no sink added
  EXPECT_EQ(a.state_name(2), "sink state");
  EXPECT_EQ(a.next(0, 0), 2u);
  EXPECT_EQ(a.next(0, 1), 0u);
  EXPECT_EQ(a.next(0, 2), 1u);
  EXPECT_EQ(a.next(0, 3), 1u);
  for (Letter l = 0; l < 4; ++l) {
    EXPECT_EQ(a.marks(0, l), 0b01u);  // the State: line's marks on every edge
    EXPECT_EQ(a.marks(1, l), 0b10u);
    EXPECT_EQ(a.marks(2, l), 0b01u);
  }
  EXPECT_TRUE(accepts(a, {0b01}, {0b10}));
  EXPECT_FALSE(accepts(a, {}, {0b00}));
  // The same automaton with explicit labels, and its to_hoa, read the same.
  expect_same(a, read(a.to_hoa()));
}

TEST(Hoa, GeneralizedBuchiImplicitExplicitAndAliasedReadTheSame) {
  const char* implicit = R"(HOA: v1
name: "GFa & GFb"
States: 1
Start: 0
acc-name: generalized-Buchi 2
Acceptance: 2 (Inf(0) & Inf(1))
AP: 2 "a" "b"
--BODY--
State: 0
  0       /* !a  & !b */
  0 {0}   /*  a  & !b */
  0 {1}   /* !a  &  b */
  0 {0 1} /*  a  & b /* nested */ still a comment */
--END--
)";
  const char* explicit_labels = R"(HOA: v1
name: "GFa & GFb"
States: 1
Start: 0
acc-name: generalized-Buchi 2
Acceptance: 2 (Inf(0) & Inf(1))
AP: 2 "a" "b"
--BODY--
State: 0
[!0 & !1] 0
[0 & !1]  0 {0}
[!0 & 1]  0 {1}
[0 & 1]   0 {0 1}
--END--
)";
  const char* aliased = R"(HOA: v1
/* a comment before the first item is allowed after HOA: */
name: "GFa & GFb"
States: 1
Start: 0
Alias: @a 0
Alias: @b 1
Alias: @both @a & @b
acc-name: generalized-Buchi 2
Acceptance: 2 Inf(0)&Inf(1)
AP: 2 "a" "b"
properties: trans-labels explicit-labels
properties: trans-acc
tool: "hand" "1.0"
--BODY--
State: 0
[!@a & !@b] 0
[@a&!@b]  0 {0}
[!(@a | !@b)]  0 {1}
[@both]   0 {1 0}
--END--
)";
  const OmegaAutomaton a = read(implicit);
  EXPECT_EQ(a.acceptance().to_hoa(), "Inf(0) & Inf(1)");
  EXPECT_EQ(a.marks(0, 3), 0b11u);
  expect_same(a, read(explicit_labels));
  expect_same(a, read(aliased));
  EXPECT_TRUE(accepts(a, {}, {0b01, 0b10}));
  EXPECT_TRUE(accepts(a, {}, {0b11}));
  EXPECT_FALSE(accepts(a, {0b11}, {0b01}));
}

TEST(Hoa, AliasesMayComeBeforeTheirPropositions) {
  const OmegaAutomaton a = read(R"(HOA: v1
Alias: @x 1
Alias: @nx !@x
Start: 0
Acceptance: 1 Inf(0)
AP: 2 "p" "q"
--BODY--
State: 0
[@x] 0 {0}
[@nx] 0
--END--
)");
  EXPECT_EQ(a.states(), 1u);  // States: omitted, counted from the body
  EXPECT_EQ(a.marks(0, 0b10), 1u);
  EXPECT_EQ(a.marks(0, 0b01), 0u);
}

TEST(Hoa, CoBuchiSinkCarriesAMarkThatRejects) {
  // G a as co-Büchi: the sink must carry mark 0 so that Fin(0) fails there.
  const OmegaAutomaton a = read(R"(HOA: v1
States: 1
Start: 0
acc-name: co-Buchi
Acceptance: 1 Fin(0)
AP: 1 "a"
--BODY--
State: 0
[0] 0
--END--
)");
  ASSERT_EQ(a.states(), 2u);
  EXPECT_EQ(a.acceptance().to_hoa(), "Fin(0)");
  EXPECT_EQ(a.mark_count(), 1u);
  EXPECT_EQ(a.next(0, 0), 1u);
  EXPECT_EQ(a.marks(1, 0), 1u);
  EXPECT_EQ(a.marks(1, 1), 1u);
  EXPECT_TRUE(accepts(a, {}, {1}));
  EXPECT_FALSE(accepts(a, {1, 1}, {0, 1}));
  EXPECT_FALSE(accepts(a, {}, {0}));
}

TEST(Hoa, TrueAcceptanceGetsAFreshFinMarkForTheSink) {
  // A safety automaton (G a): no set of marks rejects t, so the sink's loop gets a new mark k
  // and the acceptance becomes t & Fin(k) = Fin(k).
  const OmegaAutomaton a = read(R"(HOA: v1
States: 1
Start: 0
acc-name: all
Acceptance: 0 t
AP: 1 "a"
--BODY--
State: 0
[0] 0
--END--
)");
  ASSERT_EQ(a.states(), 2u);
  EXPECT_EQ(a.acceptance().to_hoa(), "Fin(0)");
  EXPECT_EQ(a.mark_count(), 1u);
  EXPECT_EQ(a.marks(0, 1), 0u);
  EXPECT_EQ(a.marks(1, 0), 1u);
  EXPECT_TRUE(accepts(a, {}, {1}));
  EXPECT_FALSE(accepts(a, {1}, {0, 1}));
}

TEST(Hoa, ParityMaxEven) {
  // The largest colour seen infinitely often must be even: colour = number of the letter.
  const OmegaAutomaton a = read(R"(HOA: v1
States: 1
Start: 0
acc-name: parity max even 3
Acceptance: 3 Inf(2) | (Fin(1) & Inf(0))
AP: 2 "p" "q"
--BODY--
State: 0
[!0&!1] 0 {0}
[0&!1] 0 {1}
[!0&1] 0 {2}
--END--
)");
  ASSERT_EQ(a.states(), 2u);  // p & q goes to the sink
  EXPECT_EQ(a.marks(1, 0), 0u);  // nothing infinitely often: not even
  EXPECT_TRUE(accepts(a, {}, {0b00}));
  EXPECT_FALSE(accepts(a, {}, {0b01}));
  EXPECT_FALSE(accepts(a, {}, {0b00, 0b01}));
  EXPECT_TRUE(accepts(a, {}, {0b00, 0b01, 0b10}));
  EXPECT_FALSE(accepts(a, {0b00}, {0b11}));
}

TEST(Hoa, ParityMinOdd) {
  const OmegaAutomaton a = read(R"(HOA: v1
States: 2
Start: 0
acc-name: parity min odd 3
Acceptance: 3 Fin(0) & (Inf(1) | Fin(2))
AP: 1 "p"
--BODY--
State: 0
[0] 1 {0}
[!0] 0 {2}
State: 1
[0] 1 {1}
--END--
)");
  ASSERT_EQ(a.states(), 3u);  // state 1 on !p goes to the sink
  // Nothing infinitely often satisfies Fin(0) & Fin(2): the sink needs mark 0.
  EXPECT_EQ(a.marks(2, 0), 1u);
  EXPECT_EQ(a.marks(2, 1), 1u);
  EXPECT_FALSE(accepts(a, {}, {0b0}));  // colour 2 forever: the least is even
  EXPECT_TRUE(accepts(a, {0b0, 0b0}, {0b1}));  // colour 0 once, then 1 forever
  EXPECT_FALSE(accepts(a, {0b1}, {0b1, 0b0}));  // into the sink
}

TEST(Hoa, NegatedMarksBecomeComplementMarks) {
  // Inf(!0): infinitely often a transition outside set 0, that is GF !a.
  const OmegaAutomaton inf = read(R"(HOA: v1
States: 1
Start: 0
Acceptance: 1 Inf(!0)
AP: 1 "a"
--BODY--
State: 0
[0] 0 {0}
[!0] 0
--END--
)");
  EXPECT_EQ(inf.acceptance().to_hoa(), "Inf(1)");
  EXPECT_EQ(inf.mark_count(), 2u);
  EXPECT_EQ(inf.marks(0, 1), 0b01u);
  EXPECT_EQ(inf.marks(0, 0), 0b10u);
  EXPECT_FALSE(accepts(inf, {0}, {1}));
  EXPECT_TRUE(accepts(inf, {1}, {1, 0}));
  // Fin(!0) & Inf(1): eventually always in set 0, and set 1 infinitely often (FG a & GF b).
  const OmegaAutomaton fin = read(R"(HOA: v1
States: 1
Start: 0
Acceptance: 2 Fin(!0) & Inf(1) & Inf(!0) | Fin(!0) & Inf(1)
AP: 2 "a" "b"
--BODY--
State: 0
[0&1] 0 {0 1}
[0&!1] 0 {0}
[!0] 0
--END--
)");
  EXPECT_EQ(fin.mark_count(), 3u);  // one complement, shared by both Fin(!0)
  EXPECT_EQ(fin.marks(0, 0b00), 0b100u);
  EXPECT_EQ(fin.marks(0, 0b11), 0b011u);
  EXPECT_TRUE(accepts(fin, {0b00}, {0b11}));
  EXPECT_TRUE(accepts(fin, {0b00}, {0b01, 0b11}));
  EXPECT_FALSE(accepts(fin, {}, {0b01}));
  EXPECT_FALSE(accepts(fin, {}, {0b11, 0b10}));
}

TEST(Hoa, StateLabelsLabelEveryOutgoingEdge) {
  const OmegaAutomaton a = read(R"(HOA: v1
States: 2
Start: 0
Acceptance: 1 Inf(0)
AP: 1 "a"
--BODY--
State: [0] 0 {0}
  1
State: [!0] 1
  0
--END--
)");
  ASSERT_EQ(a.states(), 3u);
  EXPECT_EQ(a.next(0, 1), 1u);
  EXPECT_EQ(a.marks(0, 1), 1u);
  EXPECT_EQ(a.next(0, 0), 2u);
  EXPECT_EQ(a.next(1, 0), 0u);
  EXPECT_EQ(a.next(1, 1), 2u);
  EXPECT_TRUE(accepts(a, {}, {1, 0}));
  EXPECT_FALSE(accepts(a, {}, {1}));
}

TEST(Hoa, UnlistedStatesHaveNoEdgesAndStringsUnescape) {
  const OmegaAutomaton a = read(R"(HOA: v1
States: 3
Start: 1
Acceptance: 1 Inf(0)
AP: 2 "say \"hi\"" "back\\slash"
spot-state-player: 0 1 1
controllable-AP: 1
--BODY--
State: 1 "q \"one\""
[t] 2 {0}
--END--
)");
  ASSERT_EQ(a.states(), 4u);
  EXPECT_EQ(a.initial(), 1u);
  EXPECT_EQ(a.propositions()[0], "say \"hi\"");
  EXPECT_EQ(a.propositions()[1], "back\\slash");
  EXPECT_EQ(a.state_name(1), "q \"one\"");
  for (Letter l = 0; l < 4; ++l) {
    EXPECT_EQ(a.next(0, l), 3u);
    EXPECT_EQ(a.next(2, l), 3u);
  }
  EXPECT_FALSE(accepts(a, {}, {0}));
  expect_same(a, read(a.to_hoa()));
}

TEST(Hoa, NoPropositionsAndRepeatedEdges) {
  const OmegaAutomaton a = read(R"(HOA: v1 States: 1 Start: 0 Start: 0 Acceptance: 1 Inf(0) --BODY--
State: 0 [t] 0 {0} [t] 0 {0} --END--)");
  EXPECT_EQ(a.states(), 1u);
  EXPECT_EQ(a.letters(), 1u);
  EXPECT_TRUE(accepts(a, {}, {0}));
}

TEST(Hoa, LoadsAFileAndRefusesMissingOnesAndDirectories) {
  const auto dir = std::filesystem::temp_directory_path() / fmt::format("sense-hoa-{}", std::random_device{}());
  std::filesystem::create_directories(dir);
  const auto file = dir / "robot.hoa";
  {
    std::ofstream out(file);
    out << rabin;
  }
  EXPECT_EQ(load_hoa(file).states(), 3u);
  EXPECT_THAT(message_of([&] { load_hoa(dir / "absent.hoa"); }), HasSubstr("absent.hoa' does not exist"));
  EXPECT_THAT(message_of([&] { load_hoa(dir); }), HasSubstr("is a directory, not an HOA file"));
  {
    std::ofstream out(file);
    out << "HOA: v1\nStart: 0\nAP: 1 \"a\" \"b\"\n";
  }
  EXPECT_THAT(message_of([&] { load_hoa(file); }),
              HasSubstr(file.string() + ":3: AP: 1 declares 1 proposition(s) but names 2"));
  std::filesystem::remove_all(dir);
}

// --- Random automata ----------------------------------------------------------------------

AcceptanceCondition random_condition(std::mt19937_64& rng, unsigned marks, int depth) {
  const int choice = static_cast<int>(rng() % (depth > 0 ? 7 : 4));
  if (marks == 0 || choice == 0) return rng() % 4 == 0 ? AcceptanceCondition::f() : AcceptanceCondition::t();
  const auto mark = static_cast<unsigned>(rng() % marks);
  if (choice == 1 || choice == 2) return AcceptanceCondition::Inf(mark);
  if (choice == 3) return AcceptanceCondition::Fin(mark);
  std::vector<AcceptanceCondition> operands;
  for (std::size_t i = 0, n = 2 + rng() % 2; i < n; ++i) operands.push_back(random_condition(rng, marks, depth - 1));
  return choice % 2 == 0 ? AcceptanceCondition::conjunction(std::move(operands))
                         : AcceptanceCondition::disjunction(std::move(operands));
}

OmegaAutomaton random_automaton(std::mt19937_64& rng) {
  const std::size_t props = rng() % 4, states = 1 + rng() % 6;
  const auto marks = static_cast<unsigned>(rng() % 4);
  const std::vector<std::string> names{"a", "b c", "x\"y", "z\\"};
  OmegaAutomaton a(std::vector<std::string>(names.begin(), names.begin() + static_cast<std::ptrdiff_t>(props)), states);
  a.set_initial(rng() % states);
  a.set_acceptance(random_condition(rng, marks, 2), marks);
  for (std::size_t q = 0; q < states; ++q) {
    if (rng() % 2 == 0) a.set_state_name(q, fmt::format("q{} \"{}\"", q, rng() % 10));
    for (Letter l = 0; l < a.letters(); ++l) {
      a.set_transition(q, l, rng() % states, marks == 0 ? 0 : rng() % (MarkSet{1} << marks));
    }
  }
  return a;
}

std::vector<Letter> random_word(std::mt19937_64& rng, std::size_t letters, std::size_t min_length) {
  std::vector<Letter> w(min_length + rng() % 4);
  for (auto& l : w) l = static_cast<Letter>(rng() % letters);
  return w;
}

TEST(Hoa, RoundTripOfRandomAutomata) {
  std::mt19937_64 rng(7);
  for (int round = 0; round < 300; ++round) {
    const OmegaAutomaton a = random_automaton(rng);
    const std::string text = a.to_hoa("random");
    const OmegaAutomaton b = read(text);
    expect_same(a, b);
    for (int w = 0; w < 20; ++w) {
      const auto prefix = random_word(rng, a.letters(), 0), cycle = random_word(rng, a.letters(), 1);
      ASSERT_EQ(a.accepts(prefix, cycle), b.accepts(prefix, cycle)) << text;
    }
    if (HasFailure()) FAIL() << text;
  }
}

// A condition as a test writes it, with negated marks, and its meaning straight from HOA's
// definition: over the transitions seen infinitely often.
struct RawCondition {
  enum class Kind { t, f, inf, fin, all_of, any_of } kind = Kind::t;
  unsigned mark = 0;
  bool negated = false;
  std::vector<RawCondition> operands;

  std::string text() const {
    switch (kind) {
      case Kind::t: return "t";
      case Kind::f: return "f";
      case Kind::inf:
      case Kind::fin: return fmt::format("{}({}{})", kind == Kind::inf ? "Inf" : "Fin", negated ? "!" : "", mark);
      case Kind::all_of:
      case Kind::any_of: {
        std::string out;
        for (const auto& o : operands)
          out += (out.empty() ? "" : kind == Kind::all_of ? " & " : " | ") + ("(" + o.text() + ")");
        return out;
      }
    }
    return "f";
  }

  bool holds(const std::vector<MarkSet>& infinitely) const {
    const auto in = [&](MarkSet m) { return ((m >> mark & 1U) != 0) != negated; };
    switch (kind) {
      case Kind::t: return true;
      case Kind::f: return false;
      case Kind::inf: return std::any_of(infinitely.begin(), infinitely.end(), in);
      case Kind::fin: return std::none_of(infinitely.begin(), infinitely.end(), in);
      case Kind::all_of:
        return std::all_of(operands.begin(), operands.end(), [&](const auto& o) { return o.holds(infinitely); });
      case Kind::any_of:
        return std::any_of(operands.begin(), operands.end(), [&](const auto& o) { return o.holds(infinitely); });
    }
    return false;
  }
};

RawCondition random_raw_condition(std::mt19937_64& rng, unsigned marks, int depth) {
  RawCondition c;
  const int choice = static_cast<int>(rng() % (depth > 0 ? 7 : 4));
  if (marks == 0 || choice == 0) {
    c.kind = rng() % 4 == 0 ? RawCondition::Kind::f : RawCondition::Kind::t;
    return c;
  }
  if (choice <= 3) {
    c.kind = choice == 3 ? RawCondition::Kind::fin : RawCondition::Kind::inf;
    c.mark = static_cast<unsigned>(rng() % marks);
    c.negated = rng() % 3 == 0;
    return c;
  }
  c.kind = choice % 2 == 0 ? RawCondition::Kind::all_of : RawCondition::Kind::any_of;
  for (std::size_t i = 0, n = 2 + rng() % 2; i < n; ++i)
    c.operands.push_back(random_raw_condition(rng, marks, depth - 1));
  return c;
}

// A deterministic automaton that may lack transitions, written as HOA in varied styles.
struct PartialAutomaton {
  std::size_t props = 0, states = 1, initial = 0;
  unsigned marks = 0;
  RawCondition acceptance;
  std::vector<std::optional<std::pair<std::size_t, MarkSet>>> table;  // state * letters + letter

  std::size_t letters() const { return std::size_t{1} << props; }

  std::string hoa(std::mt19937_64& rng) const {
    std::string out = "HOA: v1\n";
    if (rng() % 2 == 0) out += fmt::format("States: {}\n", states);
    out += fmt::format("Start: {}\nAP: {}", initial, props);
    for (std::size_t i = 0; i < props; ++i) out += fmt::format(" \"p{}\"", i);
    out += fmt::format("\nAcceptance: {} {}\n--BODY--\n", marks, acceptance.text());
    for (std::size_t q = 0; q < states; ++q) {
      // The marks all of the state's transitions share may go on its State: line.
      MarkSet common = ~MarkSet{0};
      bool complete = true;
      for (std::size_t l = 0; l < letters(); ++l) {
        if (const auto& t = table[q * letters() + l])
          common &= t->second;
        else
          complete = false;
      }
      if (rng() % 2 == 0) common = 0;
      out += fmt::format("State: {}{}\n", q, mark_text(common == ~MarkSet{0} ? 0 : common));
      const bool implicit = complete && rng() % 2 == 0;
      for (std::size_t l = 0; l < letters(); ++l) {
        const auto& t = table[q * letters() + l];
        if (!t) continue;
        out += implicit ? "" : "[" + letter_label(l) + "] ";
        out += fmt::format("{}{}\n", t->first, mark_text(t->second & ~(common == ~MarkSet{0} ? 0 : common)));
      }
    }
    return out + "--END--\n";
  }

  std::string letter_label(std::size_t l) const {
    if (props == 0) return "t";
    std::string out;
    for (std::size_t i = 0; i < props; ++i) out += fmt::format("{}{}{}", i ? " & " : "", (l >> i & 1U) ? "" : "!", i);
    return out;
  }
  static std::string mark_text(MarkSet m) {
    if (m == 0) return "";
    std::string out = " {";
    for (unsigned i = 0; i < 64; ++i) {
      if (m >> i & 1U) out += fmt::format(" {}", i);
    }
    return out + " }";
  }

  // HOA's meaning: no run where a transition is missing, else the condition over the
  // transitions of the lasso's repeating part.
  bool accepts(const std::vector<Letter>& prefix, const std::vector<Letter>& cycle) const {
    std::size_t q = initial;
    for (Letter l : prefix) {
      const auto& t = table[q * letters() + l];
      if (!t) return false;
      q = t->first;
    }
    std::map<std::size_t, std::size_t> seen;
    std::vector<std::vector<MarkSet>> rounds;
    while (!seen.contains(q)) {
      seen.emplace(q, rounds.size());
      rounds.emplace_back();
      for (Letter l : cycle) {
        const auto& t = table[q * letters() + l];
        if (!t) return false;
        rounds.back().push_back(t->second);
        q = t->first;
      }
    }
    std::vector<MarkSet> infinitely;
    for (std::size_t r = seen.at(q); r < rounds.size(); ++r)
      infinitely.insert(infinitely.end(), rounds[r].begin(), rounds[r].end());
    return acceptance.holds(infinitely);
  }
};

PartialAutomaton random_partial(std::mt19937_64& rng) {
  PartialAutomaton p;
  p.props = rng() % 4;
  p.states = 1 + rng() % 6;
  p.initial = rng() % p.states;
  p.marks = static_cast<unsigned>(rng() % 4);
  p.acceptance = random_raw_condition(rng, p.marks, 2);
  p.table.resize(p.states * p.letters());
  for (auto& t : p.table) {
    if (rng() % 5 == 0) continue;
    t = std::pair{static_cast<std::size_t>(rng() % p.states), p.marks == 0 ? 0 : rng() % (MarkSet{1} << p.marks)};
  }
  return p;
}

TEST(Hoa, RandomIncompleteAutomataWithNegatedMarksKeepTheirLanguage) {
  std::mt19937_64 rng(11);
  for (int round = 0; round < 400; ++round) {
    const PartialAutomaton p = random_partial(rng);
    const std::string text = p.hoa(rng);
    const OmegaAutomaton a = read(text);
    for (int w = 0; w < 30; ++w) {
      const auto prefix = random_word(rng, p.letters(), 0), cycle = random_word(rng, p.letters(), 1);
      ASSERT_EQ(a.accepts(prefix, cycle), p.accepts(prefix, cycle)) << text << a.to_hoa();
    }
  }
}

// --- Errors -------------------------------------------------------------------------------

const char* header = R"(HOA: v1
States: 2
Start: 0
AP: 2 "a" "b"
Acceptance: 1 Inf(0)
--BODY--
)";

std::string with_body(std::string_view body) { return std::string(header) + std::string(body); }

TEST(Hoa, NondeterminismIsRefusedWithTheLetter) {
  const std::string text = with_body("State: 0\n[0] 0\n[!1] 1\nState: 1\n[t] 1\n--END--\n");
  EXPECT_THAT(error_of(text),
              HasSubstr(at_line(text, "[!1] 1") +
                        "state 0 has two transitions on the letter a & !b (to 0 and to 1): the "
                        "automaton is not deterministic"));
  // The same target with other marks is a choice too.
  const std::string marks = with_body("State: 1\n[t] 1\n[0 & 1] 1 {0}\n--END--\n");
  EXPECT_THAT(error_of(marks),
              HasSubstr(at_line(marks, "[0 & 1]") +
                        "state 1 has two transitions on the letter "
                        "a & b (to 1 and to 1 {0})"));
  // Names that are not identifiers are quoted in the letter.
  EXPECT_THAT(error_of("HOA: v1 Start: 0 AP: 2 \"T1\" \"x > 2\" Acceptance: 0 t --BODY-- State: 0 [0] 0 [t] 0 {}"
                       " [!0 | 1] 0 /* same */ [t] 0 {} [1] 0 {0} --END--"),
              HasSubstr("acceptance set 0 is not declared (Acceptance: 0 declares none)"));
  EXPECT_THAT(error_of("HOA: v1 Start: 0 AP: 2 \"T1\" \"x > 2\" Acceptance: 0 t --BODY-- State: 0 [0] 0 [!1] 1"
                       " --END--"),
              HasSubstr("test.hoa:1: state 0 has two transitions on the letter T1 & !\"x > 2\" (to 0 and to 1)"));
}

TEST(Hoa, AlternationAndSeveralInitialStatesAreRefused) {
  const std::string start = "HOA: v1\nStates: 2\nStart: 0 & 1\nAcceptance: 0 t\n--BODY--\n--END--\n";
  EXPECT_THAT(error_of(start), HasSubstr("test.hoa:3: unsupported: Start: 0 & 1 (alternating)"));
  EXPECT_THAT(error_of(start),
              HasSubstr("nondeterministic/alternating automata are not supported: give a "
                        "deterministic automaton"));
  const std::string two = "HOA: v1\nStates: 2\nStart: 0\nStart: 1\nAcceptance: 0 t\n--BODY--\n--END--\n";
  EXPECT_THAT(error_of(two), HasSubstr("test.hoa:4: unsupported: a second initial state"));
  EXPECT_THAT(error_of(two), HasSubstr("give a deterministic automaton"));
  const std::string edge = with_body("State: 0\n[t] 0&1\n--END--\n");
  EXPECT_THAT(error_of(edge),
              HasSubstr(at_line(edge, "0&1") +
                        "unsupported: an edge to 0 & 1 (alternating); "
                        "nondeterministic/alternating automata"));
}

TEST(Hoa, LabelErrorsNameTheLine) {
  const std::string ap = with_body("State: 0\n[0 & 2] 1\n--END--\n");
  EXPECT_THAT(error_of(ap), HasSubstr(at_line(ap, "[0 & 2]") + "AP 2 names no proposition (AP: 2 declares 0 and 1)"));
  const std::string alias = "HOA: v1\nStart: 0\nAlias: @x 5\nAP: 1 \"a\"\nAcceptance: 0 t\n--BODY--\n--END--\n";
  EXPECT_THAT(error_of(alias), HasSubstr("test.hoa:3: AP 5 names no proposition (AP: 1 declares 0)"));
  EXPECT_THAT(error_of(with_body("State: 0\n[@y] 1\n--END--\n")),
              HasSubstr("test.hoa:8: alias @y is not defined (an alias must be defined before it is used)"));
  EXPECT_THAT(error_of("HOA: v1\nAlias: @a 0\nAlias: @a 1\n"),
              HasSubstr("test.hoa:3: alias @a is defined twice (first on line 2)"));
  const std::string word = with_body("State: 0\n[0 & foo] 1\n--END--\n");
  EXPECT_THAT(error_of(word), HasSubstr(at_line(word, "foo") + "unexpected 'foo' (expected a label"));
  EXPECT_THAT(error_of(with_body("State: 0\n[0 & (1 | !0] 1\n--END--\n")),
              HasSubstr("test.hoa:8: unexpected ']' (expected ')' or an operator)"));
  EXPECT_THAT(error_of(with_body("State: 0\n[0 # 1] 1\n--END--\n")), HasSubstr("test.hoa:8: unexpected character '#'"));
  EXPECT_THAT(
      error_of(with_body("State: 0\n[" + std::string(300, '(') + "0" + std::string(300, ')') + "] 1\n--END--\n")),
      HasSubstr("test.hoa:8: a label nested deeper than 256 parentheses"));
}

TEST(Hoa, HeaderErrors) {
  EXPECT_THAT(error_of(""), HasSubstr("test.hoa:1: not an HOA automaton: the text must begin with 'HOA: v1'"));
  EXPECT_THAT(error_of("States: 1\nHOA: v1\n"), HasSubstr("test.hoa:1: not an HOA automaton"));
  EXPECT_THAT(error_of("HOA: v2\n"), HasSubstr("test.hoa:1: unsupported HOA version 'v2' (sense reads v1)"));
  EXPECT_THAT(error_of("HOA: v1\nStates: 1\nFancy: 3\n"),
              HasSubstr("test.hoa:3: unknown header item 'Fancy:' (its upper-case initial says it changes"));
  EXPECT_THAT(error_of("HOA: v1\nStates: 1\nStates: 2\n"),
              HasSubstr("test.hoa:3: a second 'States:' (the first is on line 2)"));
  EXPECT_THAT(error_of("HOA: v1\nStates: 1 2\n"),
              HasSubstr("test.hoa:2: unexpected '2' (expected a header item or '--BODY--')"));
  EXPECT_THAT(error_of("HOA: v1\nAP: 3 \"a\" \"b\"\n"),
              HasSubstr("test.hoa:2: AP: 3 declares 3 proposition(s) but names 2"));
  EXPECT_THAT(error_of("HOA: v1\nAP: 2 \"a\" \"a\"\n"),
              HasSubstr("test.hoa:2: AP: propositions 0 and 1 are both named \"a\" (names must differ)"));
  std::string many = "HOA: v1\nAP: 17";
  for (int i = 0; i < 17; ++i) many += fmt::format(" \"p{}\"", i);
  EXPECT_THAT(
      error_of(many + "\n"),
      HasSubstr("test.hoa:2: AP: 17: an automaton over 17 atomic propositions is more than the 16 sense supports"));
  std::string wide = "HOA: v1\nStates: 1025\nStart: 0\nAcceptance: 0 t\nAP: 16";
  for (int i = 0; i < 16; ++i) wide += fmt::format(" \"p{}\"", i);
  EXPECT_THAT(error_of(wide + "\n--BODY--\n--END--\n"),
              HasSubstr("test.hoa:2: an automaton of 1025 states over 16 propositions is too large (at most 67108864 "
                        "transitions)"));
  EXPECT_THAT(error_of("HOA: v1\nAcceptance: 65 t\n"),
              HasSubstr("test.hoa:2: Acceptance: 65 declares more than the 64 acceptance sets sense supports"));
  EXPECT_THAT(error_of("HOA: v1\nAcceptance: 2 Inf(0) & Fin(!2)\n"),
              HasSubstr("test.hoa:2: Fin(!2) names no acceptance set (Acceptance: 2 declares 0 and 1)"));
  EXPECT_THAT(error_of("HOA: v1\nAcceptance: 2 Inf(0) & Often(1)\n"),
              HasSubstr("test.hoa:2: unknown acceptance primitive 'Often' (HOA v1 has Inf and Fin)"));
  EXPECT_THAT(error_of("HOA: v1\nAcceptance: 2 Inf(0) &\n"),
              HasSubstr("test.hoa:2: unexpected end of the text (expected an acceptance condition"));
  EXPECT_THAT(error_of("HOA: v1\nStart: 0\n--BODY--\n--END--\n"),
              HasSubstr("test.hoa:3: no 'Acceptance:' in the header (HOA requires one)"));
  EXPECT_THAT(error_of("HOA: v1\nAcceptance: 0 t\n--BODY--\n--END--\n"),
              HasSubstr("test.hoa:3: no 'Start:' in the header"));
  EXPECT_THAT(error_of("HOA: v1\nStates: 2\nStart: 2\nAcceptance: 0 t\n--BODY--\n--END--\n"),
              HasSubstr("test.hoa:3: state 2 does not exist (States: 2 declares 0 and 1)"));
  EXPECT_THAT(error_of("HOA: v1\nStart: 99999999999\n"), HasSubstr("test.hoa:2: the number 99999999999 is too large"));
  EXPECT_THAT(error_of("HOA: v1\nname: \"unterminated\n\n"), HasSubstr("test.hoa:2: unterminated string"));
  EXPECT_THAT(error_of("HOA: v1\n/* /* */\nStart: 0\n"), HasSubstr("test.hoa:2: unterminated comment"));
  EXPECT_THAT(error_of("HOA: v1\nStart: 0\n --ABORT--\n"), HasSubstr("test.hoa:3: the automaton was aborted"));
  EXPECT_THAT(error_of("HOA: v1\nState: 0\n"), HasSubstr("test.hoa:2: 'State:' in the header"));
  EXPECT_THAT(error_of("HOA: v1\nStart: 0\nHOA: v1\n"),
              HasSubstr("test.hoa:3: a second 'HOA:' (the first is on line 1)"));
}

TEST(Hoa, AccNameMustAgreeWithAcceptanceWhereChecked) {
  const auto with = [](std::string_view name, std::string_view acceptance) {
    return fmt::format("HOA: v1\nStart: 0\nacc-name: {}\nAcceptance: {}\n--BODY--\nState: 0 [t] 0 {{}}\n--END--\n",
                       name, acceptance);
  };
  EXPECT_THAT(error_of(with("Buchi", "1 Fin(0)")),
              HasSubstr("test.hoa:3: 'acc-name: Buchi' means 'Acceptance: Inf(0)', but the automaton has 'Acceptance: "
                        "1 Fin(0)'"));
  EXPECT_THAT(error_of(with("Buchi", "1 Inf(!0)")), HasSubstr("'acc-name: Buchi' means 'Acceptance: Inf(0)'"));
  EXPECT_THAT(error_of(with("parity max even 3", "2 Inf(1) | Fin(0)")),
              HasSubstr("test.hoa:3: 'acc-name: parity max even 3' means 3 acceptance sets, but 'Acceptance: 2' "
                        "declares 2"));
  EXPECT_THAT(error_of(with("Rabin 40", "2 Fin(0) & Inf(1)")),
              HasSubstr("'acc-name: Rabin 40' means 80 acceptance sets"));
  EXPECT_THAT(error_of(with("Streett 2", "4 (Fin(0) | Inf(1)) & (Fin(2) | Inf(1))")),
              HasSubstr("means 'Acceptance: (Fin(0) | Inf(1)) & (Fin(2) | Inf(3))'"));
  // Consistent ones, and names sense does not check, read.
  for (const auto& [name, acceptance] : std::vector<std::pair<std::string, std::string>>{
           {"Buchi", "1 Inf(0)"},
           {"co-Buchi", "1 Fin(0)"},
           {"all", "0 t"},
           {"none", "0 f"},
           {"generalized-Buchi 3", "3 Inf(0)&Inf(1)&Inf(2)"},
           {"generalized-Buchi 0", "0 t"},
           {"generalized-co-Buchi 2", "2 Fin(0)|Fin(1)"},
           {"Streett 2", "4 (Fin(0)|Inf(1))&(Fin(2)|Inf(3))"},
           {"Rabin 2", "4 (Fin(0)&Inf(1))|(Fin(2)&Inf(3))"},
           {"Rabin 0", "0 f"},
           {"parity min odd 3", "3 Fin(0) & (Inf(1) | Fin(2))"},
           {"generalized-Rabin 2 3 2", "7 (Fin(0)&Inf(1)&Inf(2)&Inf(3))|(Fin(4)&Inf(5)&Inf(6))"},
           {"my-own 1 x", "1 Inf(0)"}}) {
    EXPECT_EQ(error_of(with(name, acceptance)), "no error") << name;
  }
}

TEST(Hoa, BodyErrors) {
  const std::string state = with_body("State: 2\n--END--\n");
  EXPECT_THAT(error_of(state), HasSubstr("test.hoa:7: state 2 does not exist (States: 2 declares 0 and 1)"));
  EXPECT_THAT(error_of(with_body("State: 0\n[t] 5\n--END--\n")),
              HasSubstr("test.hoa:8: state 5 does not exist (States: 2 declares 0 and 1)"));
  EXPECT_THAT(error_of(with_body("State: 0\n[t] 1\nState: 1\n[t] 1\nState: 0\n--END--\n")),
              HasSubstr("test.hoa:11: state 0 is listed twice (first on line 7)"));
  EXPECT_THAT(error_of(with_body("State: 0\n[t] 1 {1}\n--END--\n")),
              HasSubstr("test.hoa:8: acceptance set 1 is not declared (Acceptance: 1 declares 0)"));
  EXPECT_THAT(error_of(with_body("State: 0\n0 1 1\nState: 1\n1 1 1 1\n--END--\n")),
              HasSubstr("test.hoa:7: state 0 has 3 edges without labels, but implicit labels need one per letter (4)"));
  EXPECT_THAT(error_of(with_body("State: 0\n0 1 1 1 0\n--END--\n")),
              HasSubstr("test.hoa:8: state 0 has more than 4 edges without labels"));
  EXPECT_THAT(error_of(with_body("State: 0\n[0] 0\n1\n--END--\n")),
              HasSubstr("test.hoa:9: state 0 mixes edges with and without labels"));
  EXPECT_THAT(error_of(with_body("State: 0\n0\n[0] 1\n--END--\n")),
              HasSubstr("test.hoa:9: state 0 mixes edges with and without labels"));
  EXPECT_THAT(error_of(with_body("State: [0] 0\n[1] 1\n--END--\n")),
              HasSubstr("test.hoa:8: state 0 has a state label, so its edges may not have labels"));
  EXPECT_THAT(error_of(with_body("[t] 1\n--END--\n")),
              HasSubstr("test.hoa:7: unexpected '[' (expected 'State:' or '--END--')"));
  EXPECT_THAT(error_of(with_body("State: 0\n[t] 1\nStart: 1\n--END--\n")),
              HasSubstr("test.hoa:9: unexpected 'Start:' (expected an edge, 'State:' or '--END--')"));
  EXPECT_THAT(error_of(with_body("State: 0\n[t] 1\n")),
              HasSubstr("test.hoa:8: unexpected end of the text (expected an edge, 'State:' or '--END--')"));
  EXPECT_THAT(error_of(with_body("State: 0\n[t] 1\n--END--\nHOA: v1\n")),
              HasSubstr("test.hoa:10: a second automaton after --END-- (sense reads one automaton per text)"));
  EXPECT_THAT(error_of(with_body("State: 0\n[t] 1 --ABORT--\n")),
              HasSubstr("test.hoa:8: the automaton was aborted by its writer (--ABORT--)"));
}

TEST(Hoa, TooManyMarksAfterCompletion) {
  // 64 declared sets and t: completing would need a 65th.
  EXPECT_THAT(
      error_of("HOA: v1\nStart: 0\nAP: 1 \"a\"\nAcceptance: 64 t\n--BODY--\nState: 0 [0] 0\n--END--\n"),
      HasSubstr("test.hoa:4: a rejecting sink for the missing transitions needs acceptance set 64, more than the 64"));
  // 64 sets, complete: fine.
  const OmegaAutomaton a = read("HOA: v1\nStart: 0\nAcceptance: 64 Inf(63)\n--BODY--\nState: 0 [t] 0 {63}\n--END--\n");
  EXPECT_EQ(a.mark_count(), 64u);
  EXPECT_TRUE(accepts(a, {}, {0}));
  EXPECT_THAT(error_of("HOA: v1\nStart: 0\nAcceptance: 64 Inf(!0)\n"),
              HasSubstr("test.hoa:3: the complement of acceptance set 0 needs a set beyond the 64 sense supports"));
}

}  // namespace
}  // namespace sense
