// LTL formulas: the parser, printing, and the propositions a formula names.
#include <sense/error.hpp>
#include <sense/ltl.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <utility>

namespace sense {
namespace {

using Op = LtlNode::Op;

Ltl node(Op op, std::vector<Ltl> operands = {}, std::string name = {}) {
  auto n = std::make_shared<LtlNode>();
  n->op = op;
  n->operands = std::move(operands);
  n->name = std::move(name);
  return n;
}

struct Token {
  enum class Kind { end, word, quoted, symbol } kind = Kind::end;
  std::string text;
  std::size_t column = 0;  // 1-based
};

bool word_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '.'; }

// Tokens of the formula; symbols are the operators written with punctuation.
std::vector<Token> tokens_of(std::string_view text) {
  static constexpr std::string_view symbols[] = {"<->", "<=>", "->", "=>", "&&", "||", "/\\", "\\/",
                                                 "!",   "~",   "&",  "|",  "^",  "(",  ")"};
  std::vector<Token> out;
  std::size_t i = 0;
  const auto fail = [&](std::size_t at, const std::string& what) {
    throw Error(fmt::format("ltl formula, column {}: {}", at + 1, what), ErrorCategory::usage);
  };
  while (i < text.size()) {
    const char c = text[i];
    if (std::isspace(static_cast<unsigned char>(c)) != 0) {
      ++i;
      continue;
    }
    if (c == '"') {
      std::string name;
      std::size_t j = i + 1;
      for (; j < text.size() && text[j] != '"'; ++j) {
        if (text[j] == '\\' && j + 1 < text.size()) ++j;
        name += text[j];
      }
      if (j >= text.size()) fail(i, "unterminated quoted proposition");
      if (name.empty()) fail(i, "empty quoted proposition");
      out.push_back({Token::Kind::quoted, name, i + 1});
      i = j + 1;
      continue;
    }
    if (word_char(c)) {
      std::size_t j = i;
      while (j < text.size() && word_char(text[j])) ++j;
      out.push_back({Token::Kind::word, std::string(text.substr(i, j - i)), i + 1});
      i = j;
      continue;
    }
    bool matched = false;
    for (std::string_view s : symbols) {
      if (text.substr(i, s.size()) == s) {
        out.push_back({Token::Kind::symbol, std::string(s), i + 1});
        i += s.size();
        matched = true;
        break;
      }
    }
    if (!matched) fail(i, fmt::format("unexpected character '{}'", c));
  }
  out.push_back({Token::Kind::end, {}, text.size() + 1});
  return out;
}

bool unary_letters(const std::string& word) {
  return !word.empty() &&
      std::all_of(word.begin(), word.end(), [](char c) { return c == 'X' || c == 'F' || c == 'G'; });
}

class Parser {
 public:
  explicit Parser(std::string_view text) : tokens_(tokens_of(text)) {}

  Ltl formula() {
    Ltl f = equivalence();
    if (peek().kind != Token::Kind::end) fail(fmt::format("unexpected '{}' after a complete formula", peek().text));
    return f;
  }

 private:
  const Token& peek() const { return tokens_[at_]; }
  bool is(std::initializer_list<std::string_view> texts) const {
    const Token& t = peek();
    if (t.kind != Token::Kind::symbol && t.kind != Token::Kind::word) return false;
    return std::find(texts.begin(), texts.end(), t.text) != texts.end();
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(fmt::format("ltl formula, column {}: {}", peek().column, what), ErrorCategory::usage);
  }

  Ltl equivalence() {
    Ltl f = implication();
    while (is({"<->", "<=>"})) {
      ++at_;
      f = node(Op::equivalence, {f, implication()});
    }
    return f;
  }
  Ltl implication() {
    Ltl f = exclusive_or();
    if (is({"->", "=>"})) {
      ++at_;
      return node(Op::implication, {f, implication()});
    }
    return f;
  }
  Ltl exclusive_or() {
    Ltl f = disjunction();
    while (is({"xor", "^"})) {
      ++at_;
      f = node(Op::exclusive_or, {f, disjunction()});
    }
    return f;
  }
  Ltl disjunction() {
    Ltl f = conjunction();
    while (is({"|", "||", "\\/"})) {
      ++at_;
      f = node(Op::disjunction, {f, conjunction()});
    }
    return f;
  }
  Ltl conjunction() {
    Ltl f = binary_temporal();
    while (is({"&", "&&", "/\\"})) {
      ++at_;
      f = node(Op::conjunction, {f, binary_temporal()});
    }
    return f;
  }
  Ltl binary_temporal() {
    Ltl f = unary();
    static const std::pair<std::string_view, Op> ops[] = {
        {"U", Op::until}, {"W", Op::weak_until}, {"R", Op::release}, {"M", Op::strong_release}};
    for (const auto& [text, op] : ops) {
      if (peek().kind == Token::Kind::word && peek().text == text) {
        ++at_;
        return node(op, {f, binary_temporal()});
      }
    }
    return f;
  }
  Ltl unary() {
    if (is({"!", "~"})) {
      ++at_;
      return node(Op::negation, {unary()});
    }
    if (peek().kind == Token::Kind::word && unary_letters(peek().text)) {
      const std::string letters = peek().text;
      ++at_;
      Ltl f = unary();
      for (auto it = letters.rbegin(); it != letters.rend(); ++it) {
        f = node(*it == 'X' ? Op::next : *it == 'F' ? Op::finally : Op::globally, {f});
      }
      return f;
    }
    return primary();
  }
  Ltl primary() {
    const Token t = peek();
    if (t.kind == Token::Kind::end) fail("the formula ends where a proposition or '(' was expected");
    if (t.kind == Token::Kind::quoted) {
      ++at_;
      return node(Op::proposition, {}, t.text);
    }
    if (t.kind == Token::Kind::symbol) {
      if (t.text != "(") fail(fmt::format("expected a proposition or '(', found '{}'", t.text));
      ++at_;
      Ltl f = equivalence();
      if (!is({")"}))
        fail(peek().kind == Token::Kind::end ? "missing ')'" : fmt::format("expected ')', found '{}'", peek().text));
      ++at_;
      return f;
    }
    ++at_;
    if (t.text == "true" || t.text == "1") return node(Op::t);
    if (t.text == "false" || t.text == "0") return node(Op::f);
    if (t.text == "U" || t.text == "W" || t.text == "R" || t.text == "M" || t.text == "xor") {
      --at_;
      fail(fmt::format("'{}' needs a formula on its left", t.text));
    }
    if (std::isdigit(static_cast<unsigned char>(t.text.front())) != 0) {
      --at_;
      fail(fmt::format("'{}' is no proposition (a name starts with a letter or '_')", t.text));
    }
    return node(Op::proposition, {}, t.text);
  }

  std::vector<Token> tokens_;
  std::size_t at_ = 0;
};

std::string_view symbol_of(Op op) {
  switch (op) {
    case Op::conjunction: return " & ";
    case Op::disjunction: return " | ";
    case Op::exclusive_or: return " xor ";
    case Op::implication: return " -> ";
    case Op::equivalence: return " <-> ";
    case Op::until: return " U ";
    case Op::weak_until: return " W ";
    case Op::release: return " R ";
    case Op::strong_release: return " M ";
    case Op::negation: return "!";
    case Op::next: return "X ";
    case Op::finally: return "F ";
    case Op::globally: return "G ";
    default: return "";
  }
}

bool plain_name(const std::string& name) {
  static constexpr std::string_view reserved[] = {"true", "false", "U", "W", "R", "M", "xor"};
  if (name.empty() || std::isdigit(static_cast<unsigned char>(name.front())) != 0) return false;
  if (unary_letters(name)) return false;
  if (std::find(std::begin(reserved), std::end(reserved), name) != std::end(reserved)) return false;
  return std::all_of(name.begin(), name.end(), word_char);
}

void collect(const Ltl& f, std::vector<std::string>& out) {
  if (f->op == Op::proposition && std::find(out.begin(), out.end(), f->name) == out.end()) out.push_back(f->name);
  for (const Ltl& o : f->operands) collect(o, out);
}

}  // namespace

Ltl parse_ltl(std::string_view text) { return Parser(text).formula(); }

std::string to_string(const Ltl& f) {
  switch (f->op) {
    case Op::t: return "true";
    case Op::f: return "false";
    case Op::proposition: {
      if (plain_name(f->name)) return f->name;
      std::string out = "\"";
      for (char c : f->name) {
        if (c == '"' || c == '\\') out += '\\';
        out += c;
      }
      return out + "\"";
    }
    case Op::negation:
    case Op::next:
    case Op::finally:
    case Op::globally: {
      const Ltl& a = f->operands.front();
      const bool atomic = a->operands.size() < 2;
      return std::string(symbol_of(f->op)) + (atomic ? to_string(a) : "(" + to_string(a) + ")");
    }
    default: {
      // Binary: operands in parentheses unless atomic or unary.
      std::string out;
      for (std::size_t i = 0; i < f->operands.size(); ++i) {
        const Ltl& a = f->operands[i];
        if (i > 0) out += symbol_of(f->op);
        out += a->operands.size() < 2 ? to_string(a) : "(" + to_string(a) + ")";
      }
      return out;
    }
  }
}

std::vector<std::string> propositions_of(const Ltl& formula) {
  std::vector<std::string> out;
  collect(formula, out);
  return out;
}

}  // namespace sense
