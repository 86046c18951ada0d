// The LTL parser and the built-in translation, against LTL's semantics on
// lasso words (evaluated here, on the parsed formula, independently of the
// translation's normal form and progression).
#include <sense/error.hpp>
#include <sense/ltl.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

namespace {

using sense::Letter;
using sense::Ltl;
using sense::LtlNode;
using Op = LtlNode::Op;

// The truth of `f` at every position of the lasso prefix·cycle^ω (positions
// 0..n-1, the last followed by the cycle's first).
std::vector<bool> truth(const Ltl& f, const std::vector<std::string>& aps, const std::vector<Letter>& word,
                        std::size_t loop_start) {
  const std::size_t n = word.size();
  const auto succ = [&](std::size_t i) { return i + 1 < n ? i + 1 : loop_start; };
  std::vector<bool> v(n);
  const auto sub = [&](std::size_t k) { return truth(f->operands[k], aps, word, loop_start); };
  // Least (until) or greatest (release) fixed point of v[i] = now[i] op (keep[i] op' v[succ i]).
  const auto until = [&](const std::vector<bool>& keep, const std::vector<bool>& now) {
    std::vector<bool> u(n, false);
    for (std::size_t round = 0; round <= n; ++round)
      for (std::size_t i = n; i-- > 0;) u[i] = now[i] || (keep[i] && u[succ(i)]);
    return u;
  };
  const auto release = [&](const std::vector<bool>& keep, const std::vector<bool>& now) {
    std::vector<bool> r(n, true);
    for (std::size_t round = 0; round <= n; ++round)
      for (std::size_t i = n; i-- > 0;) r[i] = now[i] && (keep[i] || r[succ(i)]);
    return r;
  };
  const std::vector<bool> all(n, true), none(n, false);
  switch (f->op) {
    case Op::t: return all;
    case Op::f: return none;
    case Op::proposition: {
      const auto p = std::find(aps.begin(), aps.end(), f->name) - aps.begin();
      for (std::size_t i = 0; i < n; ++i) v[i] = (word[i] >> p & 1U) != 0;
      return v;
    }
    case Op::negation: {
      auto a = sub(0);
      for (std::size_t i = 0; i < n; ++i) v[i] = !a[i];
      return v;
    }
    case Op::next: {
      auto a = sub(0);
      for (std::size_t i = 0; i < n; ++i) v[i] = a[succ(i)];
      return v;
    }
    case Op::finally: return until(all, sub(0));
    case Op::globally: return release(none, sub(0));
    default: break;
  }
  const auto a = sub(0), b = sub(1);
  switch (f->op) {
    case Op::conjunction:
      for (std::size_t i = 0; i < n; ++i) v[i] = a[i] && b[i];
      return v;
    case Op::disjunction:
      for (std::size_t i = 0; i < n; ++i) v[i] = a[i] || b[i];
      return v;
    case Op::exclusive_or:
      for (std::size_t i = 0; i < n; ++i) v[i] = a[i] != b[i];
      return v;
    case Op::implication:
      for (std::size_t i = 0; i < n; ++i) v[i] = !a[i] || b[i];
      return v;
    case Op::equivalence:
      for (std::size_t i = 0; i < n; ++i) v[i] = a[i] == b[i];
      return v;
    case Op::until: return until(a, b);
    case Op::release: return release(a, b);
    case Op::weak_until: {  // b R (a | b)
      std::vector<bool> either(n);
      for (std::size_t i = 0; i < n; ++i) either[i] = a[i] || b[i];
      return release(b, either);
    }
    case Op::strong_release: {  // b U (a & b)
      std::vector<bool> both(n);
      for (std::size_t i = 0; i < n; ++i) both[i] = a[i] && b[i];
      return until(b, both);
    }
    default: return none;
  }
}

bool satisfied(const Ltl& f, const std::vector<std::string>& aps, const std::vector<Letter>& prefix,
               const std::vector<Letter>& cycle) {
  std::vector<Letter> word = prefix;
  word.insert(word.end(), cycle.begin(), cycle.end());
  return truth(f, aps, word, prefix.size()).front();
}

// Random formulas, biased towards the translatable fragment but not confined to it.
class Formulas {
 public:
  explicit Formulas(std::uint32_t seed) : rng_(seed) {}
  std::string propositional(int depth) {
    const int pick = pick_of(depth <= 0 ? 3 : 8);
    switch (pick) {
      case 0: return name();
      case 1: return "!" + name();
      case 2: return pick_of(4) == 0 ? "true" : name();
      case 3: return "!(" + propositional(depth - 1) + ")";
      case 4: return "(" + propositional(depth - 1) + " & " + propositional(depth - 1) + ")";
      case 5: return "(" + propositional(depth - 1) + " | " + propositional(depth - 1) + ")";
      case 6: return "(" + propositional(depth - 1) + " -> " + propositional(depth - 1) + ")";
      default: return "(" + propositional(depth - 1) + " xor " + propositional(depth - 1) + ")";
    }
  }
  std::string temporal(int depth, bool strong) {
    if (depth <= 0) return propositional(1);
    const auto a = [&] { return temporal(depth - 1, strong); };
    switch (pick_of(9)) {
      case 0: return propositional(1);
      case 1: return "X " + a();
      case 2: return (strong ? "F " : "G ") + a();
      case 3: return "(" + a() + (strong ? " U " : " W ") + a() + ")";
      case 4: return "(" + a() + (strong ? " M " : " R ") + a() + ")";
      case 5: return "(" + a() + " & " + a() + ")";
      case 6: return "(" + a() + " | " + a() + ")";
      case 7: return "!(" + temporal(depth - 1, !strong) + ")";
      default: return "(" + propositional(1) + " -> " + a() + ")";
    }
  }
  std::string fragment() {
    std::vector<std::string> parts;
    const int count = 1 + pick_of(3);
    for (int i = 0; i < count; ++i) {
      switch (pick_of(6)) {
        case 0: parts.push_back(temporal(3, true)); break;
        case 1: parts.push_back(temporal(3, false)); break;
        case 2: parts.push_back("G F " + propositional(1)); break;
        case 3: parts.push_back("F G " + propositional(1)); break;
        case 4: parts.push_back("G(" + propositional(1) + " -> F " + propositional(1) + ")"); break;
        default: parts.push_back("!(" + temporal(2, pick_of(2) == 0) + ")"); break;
      }
    }
    std::string out;
    for (const auto& p : parts) out += (out.empty() ? "" : " & ") + p;
    return out;
  }
  std::vector<Letter> word(std::size_t letters, std::size_t length) {
    std::vector<Letter> w(length);
    for (auto& l : w) l = static_cast<Letter>(pick_of(static_cast<int>(letters)));
    return w;
  }
  int pick_of(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }

 private:
  std::string name() { return std::string(1, static_cast<char>('a' + pick_of(3))); }
  std::mt19937 rng_;
};

TEST(Ltl, ParsesSpotSyntaxWithItsPrecedence) {
  EXPECT_EQ(sense::to_string(sense::parse_ltl("F (T1 & F T2) & G !O")), "F (T1 & F T2) & G !O");
  EXPECT_EQ(sense::to_string(sense::parse_ltl("a U b U c")), "a U (b U c)");
  EXPECT_EQ(sense::to_string(sense::parse_ltl("a & b U c")), "a & (b U c)");
  EXPECT_EQ(sense::to_string(sense::parse_ltl("a -> b -> c")), "a -> (b -> c)");
  EXPECT_EQ(sense::to_string(sense::parse_ltl("GFa_1")), "GFa_1");  // one proposition
  EXPECT_EQ(sense::to_string(sense::parse_ltl("GF a && FG b || !c")), "(G F a & F G b) | !c");
  EXPECT_EQ(sense::to_string(sense::parse_ltl("\"F\" /\\ 1")), "\"F\" & true");
  // Printing reads back to the same formula.
  Formulas random(7);
  for (int i = 0; i < 200; ++i) {
    const Ltl f = sense::parse_ltl(random.fragment());
    EXPECT_EQ(sense::to_string(sense::parse_ltl(sense::to_string(f))), sense::to_string(f));
  }
  EXPECT_EQ(sense::propositions_of(sense::parse_ltl("F (b & X a) | G b | c")),
            (std::vector<std::string>{"b", "a", "c"}));
}

TEST(Ltl, MalformedFormulasNameTheColumn) {
  const auto message = [](const char* text) {
    try {
      sense::parse_ltl(text);
    } catch (const sense::Error& e) {
      EXPECT_EQ(e.category(), sense::ErrorCategory::usage);
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message("F (a & b"), testing::HasSubstr("column 9: missing ')'"));
  EXPECT_THAT(message("a & "), testing::HasSubstr("column 5"));
  EXPECT_THAT(message("U a"), testing::HasSubstr("column 1: 'U' needs a formula on its left"));
  EXPECT_THAT(message("a $ b"), testing::HasSubstr("column 3: unexpected character '$'"));
  EXPECT_THAT(message("a b"), testing::HasSubstr("column 3: unexpected 'b'"));
  EXPECT_THAT(message("\"a"), testing::HasSubstr("column 1: unterminated"));
  EXPECT_THAT(message("F 3x"), testing::HasSubstr("'3x' is no proposition"));
}

TEST(Ltl, TranslationsOfTheCommonShapes) {
  // F T: the pending obligation and the discharged one.
  auto reach = sense::translate_ltl(sense::parse_ltl("F T"));
  EXPECT_EQ(reach.states(), 2U);
  EXPECT_EQ(reach.acceptance().to_hoa(), "Inf(0)");
  // G !O: the safe state and a rejecting sink carrying Fin.
  auto safety = sense::translate_ltl(sense::parse_ltl("G !O"));
  EXPECT_EQ(safety.states(), 2U);
  EXPECT_EQ(safety.acceptance().to_hoa(), "Fin(0)");
  EXPECT_EQ(safety.state_name(1), "rejecting sink");
  // GF T1 & GF T2: one state, generalized Büchi.
  auto visits = sense::translate_ltl(sense::parse_ltl("G F T1 & G F T2"));
  EXPECT_EQ(visits.states(), 1U);
  EXPECT_EQ(visits.acceptance().to_hoa(), "Inf(0) & Inf(1)");
  // Sequenced visits avoiding O: F(T1 & F T2) needs T1 first, then T2.
  auto sequence = sense::translate_ltl(sense::parse_ltl("F (T1 & F T2) & G !O"));
  EXPECT_EQ(sequence.propositions(), (std::vector<std::string>{"T1", "T2", "O"}));
  EXPECT_EQ(sequence.states(), 4U);  // both pending, T2 pending, done, violated
  EXPECT_EQ(sequence.state_name(sequence.initial()), "F (T1 & F T2); G !O");
  const Letter T1 = 1, T2 = 2, O = 4;
  EXPECT_TRUE(sequence.accepts(std::vector<Letter>{T1, 0, T2}, std::vector<Letter>{0}));
  EXPECT_FALSE(sequence.accepts(std::vector<Letter>{T2, T1}, std::vector<Letter>{0}));
  EXPECT_FALSE(sequence.accepts(std::vector<Letter>{T1, T2}, std::vector<Letter>{0, O}));
}

TEST(Ltl, FormulasOutsideTheFragmentAreRefusedWithTheWayOut) {
  for (const char* text : {"G F (a U b)", "F G F a", "G (a -> X F b)", "F G a | G F b", "(F G a) U b"}) {
    try {
      sense::translate_ltl(sense::parse_ltl(text));
      ADD_FAILURE() << text << " was translated";
    } catch (const sense::Error& e) {
      EXPECT_THAT(e.what(), testing::HasSubstr("give a deterministic automaton as an HOA file")) << text;
      EXPECT_THAT(e.what(), testing::HasSubstr("ltl2tgba -D -P")) << text;
    }
  }
}

// Every translated formula accepts exactly the lasso words that satisfy it.
TEST(Ltl, TranslationsAgreeWithTheSemanticsOnRandomWords) {
  Formulas random(2026);
  int translated = 0, refused = 0;
  for (int i = 0; i < 1500; ++i) {
    // A third of them mix strong and weak operators under a binary one: often outside the fragment.
    const std::string text = i % 3 != 0
        ? random.fragment()
        : "(" + random.temporal(2, true) + (i % 2 == 0 ? " U " : " R ") + random.temporal(2, false) + ")";
    const Ltl f = sense::parse_ltl(text);
    std::optional<sense::OmegaAutomaton> automaton;
    try {
      automaton.emplace(sense::translate_ltl(f));
    } catch (const sense::Error& e) {
      ASSERT_THAT(e.what(), testing::HasSubstr("HOA file")) << text;
      ++refused;
      continue;
    }
    ++translated;
    const auto aps = sense::propositions_of(f);
    ASSERT_EQ(automaton->propositions(), aps);
    for (int w = 0; w < 40; ++w) {
      const auto prefix = random.word(automaton->letters(), static_cast<std::size_t>(random.pick_of(5)));
      const auto cycle = random.word(automaton->letters(), 1 + static_cast<std::size_t>(random.pick_of(4)));
      ASSERT_EQ(automaton->accepts(prefix, cycle), satisfied(f, aps, prefix, cycle)) << text << "\n"
                                                                                     << automaton->to_hoa();
    }
  }
  EXPECT_GT(translated, 1000);  // the generator stays mostly inside the fragment
  EXPECT_GT(refused, 0);
}

}  // namespace
