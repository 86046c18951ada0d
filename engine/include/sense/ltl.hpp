#pragma once
// LTL formulas over named sets, and sense's built-in translation of the
// fragment users write most into a deterministic ω-automaton (docs/specs.md,
// "LTL and automata").
//
// Syntax (Spot's, as far as it goes): true false 1 0, propositions
// ([A-Za-z_][A-Za-z0-9_.]* other than the operator letters, or "double
// quoted"), ! ~, & && /\, | || \/, xor ^, -> =>, <-> <=>, X F G, U W R M,
// parentheses. Precedence from loosest: <->, ->, xor, |, &, U W R M
// (right-associative), then the unary operators.
#include <sense/export.hpp>
#include <sense/omega_automaton.hpp>

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace sense {

struct LtlNode;
using Ltl = std::shared_ptr<const LtlNode>;

struct LtlNode {
  enum class Op {
    t,
    f,
    proposition,
    negation,
    conjunction,
    disjunction,
    exclusive_or,
    implication,
    equivalence,
    next,
    finally,
    globally,
    until,
    weak_until,
    release,
    strong_release,
  };
  Op op = Op::t;
  std::string name;  // proposition
  std::vector<Ltl> operands;  // one for unary operators, two for binary ones
};

// Throws sense::Error "ltl formula, column C: what is wrong" (usage category:
// it comes from a command line or a problem file's string).
SENSE_API Ltl parse_ltl(std::string_view text);
// Fully parenthesised where precedence would be unclear; parse_ltl reads it back.
SENSE_API std::string to_string(const Ltl& formula);
// The propositions in order of first appearance (the automaton's AP order).
SENSE_API std::vector<std::string> propositions_of(const Ltl& formula);

// The deterministic automaton of a formula of the translatable fragment: a
// conjunction (at the top level, after pushing negations inwards) of
//   syntactically co-safe formulas (X F U M and literals under & |),
//   syntactically safe formulas (X G R W and literals under & |),
//   GF p, FG p and G(p -> F q) for propositional p, q.
// The co-safe and safe parts become automata by formula progression (states
// are the residual obligations, named by them), the others one or two states
// each; the automaton is their product. Acceptance: Inf(c) for the co-safe
// part (its discharged state), Fin(s) for the safe part (its violation),
// Inf / Fin marks for the rest, all conjoined. Anything else is refused with a
// line that says to give an HOA file instead. Throws sense::Error.
SENSE_API OmegaAutomaton translate_ltl(const Ltl& formula);

}  // namespace sense
