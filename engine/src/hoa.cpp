#include <sense/error.hpp>
#include <sense/hoa.hpp>
#include <sense/memory.hpp>

#include "detail/text_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sense {
namespace {

constexpr std::string_view not_deterministic =
    "nondeterministic/alternating automata are not supported: give a deterministic automaton";
// Parentheses nest at most this deep in labels and acceptance conditions, so that the
// recursive descent (and the evaluation after it) cannot exhaust the stack.
constexpr int max_nesting = 256;
constexpr unsigned max_marks = 64;  // MarkSet's bits
constexpr std::uint32_t no_edge = std::numeric_limits<std::uint32_t>::max();

// The numbers a declaration of `count` items allows: "none", "0", "0 and 1", "0 to 4".
std::string declared_range(std::size_t count) {
  if (count == 0) return "none";
  if (count == 1) return "0";
  if (count == 2) return "0 and 1";
  return fmt::format("0 to {}", count - 1);
}

std::string joined(const std::vector<std::uint32_t>& numbers, std::string_view separator) {
  std::string out;
  for (auto n : numbers) out += (out.empty() ? "" : std::string(separator)) + std::to_string(n);
  return out;
}

bool is_word_start(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_word_char(char c) { return is_word_start(c) || is_digit(c) || c == '-'; }

// ------------------------------------------------------------------------------------------
// Tokens (HOA's "Common Tokens"; comments and whitespace are dropped here).

enum class TokenKind { header, identifier, integer, string, alias, punctuation, body, end, abort, eof };

struct Token {
  TokenKind kind = TokenKind::eof;
  std::string text;  // header name (without its colon), identifier, alias (with its @), punctuation, string (unescaped)
  std::uint32_t value = 0;  // integer
  std::size_t line = 1;
  std::size_t begin = 0, end = 0;  // its characters in the text
};

class Lexer {
 public:
  Lexer(std::string_view text, std::string_view source) : text_(text), source_(source) {}

  std::vector<Token> tokens() {
    std::vector<Token> out;
    while (true) {
      skip_blanks();
      if (pos_ >= text_.size()) break;
      const std::size_t begin = pos_, line = line_;
      Token t = next();
      t.begin = begin;
      t.end = pos_;
      t.line = line;
      out.push_back(std::move(t));
    }
    // The end is reported on the last line that has a token.
    Token eof;
    eof.line = out.empty() ? 1 : out.back().line;
    eof.begin = eof.end = text_.size();
    out.push_back(std::move(eof));
    return out;
  }

 private:
  [[noreturn]] void fail(std::size_t line, const std::string& what) const {
    throw Error(fmt::format("{}:{}: {}", source_, line, what));
  }
  char at(std::size_t ahead) const { return pos_ + ahead < text_.size() ? text_[pos_ + ahead] : '\0'; }
  bool looking_at(std::string_view s) const { return text_.substr(pos_).starts_with(s); }

  void skip_blanks() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
      } else if (c == ' ' || c == '\t' || c == '\r') {
        ++pos_;
      } else if (looking_at("/*")) {
        skip_comment();
      } else {
        return;
      }
    }
  }

  // HOA comments nest: /* a /* b */ c */ is one comment.
  void skip_comment() {
    const std::size_t opened = line_;
    int depth = 0;
    do {
      if (pos_ >= text_.size()) fail(opened, "unterminated comment: a /* here is never closed");
      if (looking_at("/*")) {
        ++depth;
        pos_ += 2;
      } else if (looking_at("*/")) {
        --depth;
        pos_ += 2;
      } else {
        if (text_[pos_] == '\n') ++line_;
        ++pos_;
      }
    } while (depth > 0);
  }

  Token next() {
    const char c = text_[pos_];
    if (c == '"') return string_token();
    if (is_digit(c)) return integer_token();
    if (is_word_start(c)) return word_token();
    if (c == '@') return alias_token();
    if (c == '-') return marker_token();
    if (std::string_view("!&|()[]{}").find(c) != std::string_view::npos) {
      ++pos_;
      return {TokenKind::punctuation, std::string(1, c)};
    }
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0x21 && byte < 0x7f) fail(line_, fmt::format("unexpected character '{}'", c));
    fail(line_, fmt::format("unexpected byte 0x{:02x}", byte));
  }

  // A C-like string; a backslash takes the next character literally (\" and \\).
  Token string_token() {
    const std::size_t opened = line_;
    std::string out;
    ++pos_;
    while (true) {
      if (pos_ >= text_.size()) fail(opened, "unterminated string: its closing \" is missing");
      char c = text_[pos_++];
      if (c == '"') break;
      if (c == '\\') {
        if (pos_ >= text_.size()) fail(opened, "unterminated string: its closing \" is missing");
        c = text_[pos_++];
      }
      if (c == '\n') ++line_;
      out += c;
    }
    return {TokenKind::string, std::move(out)};
  }

  Token integer_token() {
    const std::size_t begin = pos_;
    std::uint64_t value = 0;
    while (pos_ < text_.size() && is_digit(text_[pos_])) {
      value = value * 10 + static_cast<std::uint64_t>(text_[pos_++] - '0');
      if (value >= (std::uint64_t{1} << 31)) {
        while (pos_ < text_.size() && is_digit(text_[pos_])) ++pos_;
        fail(line_,
             fmt::format("the number {} is too large (HOA numbers are below 2^31)",
                         text_.substr(begin, std::min<std::size_t>(pos_ - begin, 24))));
      }
    }
    Token t{TokenKind::integer, std::string(text_.substr(begin, pos_ - begin))};
    t.value = static_cast<std::uint32_t>(value);
    return t;
  }

  // An identifier, or a header name when a colon follows at once.
  Token word_token() {
    const std::size_t begin = pos_;
    while (pos_ < text_.size() && is_word_char(text_[pos_])) ++pos_;
    std::string word(text_.substr(begin, pos_ - begin));
    if (at(0) == ':') {
      ++pos_;
      return {TokenKind::header, std::move(word)};
    }
    return {TokenKind::identifier, std::move(word)};
  }

  Token alias_token() {
    const std::size_t begin = pos_++;
    while (pos_ < text_.size() && is_word_char(text_[pos_])) ++pos_;
    if (pos_ == begin + 1) fail(line_, "'@' without an alias name after it");
    return {TokenKind::alias, std::string(text_.substr(begin, pos_ - begin))};
  }

  Token marker_token() {
    for (const auto& [marker, kind] : {std::pair{std::string_view("--BODY--"), TokenKind::body},
                                       std::pair{std::string_view("--END--"), TokenKind::end},
                                       std::pair{std::string_view("--ABORT--"), TokenKind::abort}}) {
      if (looking_at(marker)) {
        pos_ += marker.size();
        return {kind, std::string(marker)};
      }
    }
    std::size_t end = pos_;
    while (end < text_.size() && end - pos_ < 24 && (is_word_char(text_[end]))) ++end;
    fail(line_, fmt::format("unexpected '{}'", text_.substr(pos_, end - pos_)));
  }

  std::string_view text_, source_;
  std::size_t pos_ = 0, line_ = 1;
};

// ------------------------------------------------------------------------------------------
// Sets of letters, one bit per letter: a label's meaning, computed with word-wide
// operations so that a label over 16 propositions costs 1024 words per operator.

class LetterSet {
 public:
  // The empty set (full = false) or every letter, over `propositions` propositions.
  LetterSet(std::size_t propositions, bool full)
      : words_(propositions >= 6 ? std::size_t{1} << (propositions - 6) : 1, full ? ~std::uint64_t{0} : 0),
        mask_(propositions >= 6 ? ~std::uint64_t{0} : (std::uint64_t{1} << (std::size_t{1} << propositions)) - 1) {
    trim();
  }

  // The letters in which proposition `index` holds.
  static LetterSet proposition(std::size_t propositions, std::size_t index) {
    // Bit b of a word is letter 64w + b; proposition i < 6 is bit i of b, a fixed pattern.
    static constexpr std::uint64_t low[6] = {0xAAAAAAAAAAAAAAAAULL, 0xCCCCCCCCCCCCCCCCULL, 0xF0F0F0F0F0F0F0F0ULL,
                                             0xFF00FF00FF00FF00ULL, 0xFFFF0000FFFF0000ULL, 0xFFFFFFFF00000000ULL};
    LetterSet s(propositions, false);
    for (std::size_t w = 0; w < s.words_.size(); ++w) {
      s.words_[w] = index < 6 ? low[index] : ((w >> (index - 6)) & 1U ? ~std::uint64_t{0} : 0);
    }
    s.trim();
    return s;
  }

  LetterSet& operator&=(const LetterSet& other) {
    for (std::size_t w = 0; w < words_.size(); ++w) words_[w] &= other.words_[w];
    return *this;
  }
  LetterSet& operator|=(const LetterSet& other) {
    for (std::size_t w = 0; w < words_.size(); ++w) words_[w] |= other.words_[w];
    return *this;
  }
  void complement() {
    for (auto& w : words_) w = ~w;
    trim();
  }
  std::size_t bytes() const { return words_.size() * sizeof(std::uint64_t); }

  // Calls f(letter) for every letter of the set, in increasing order.
  template <class F>
  void for_each(F&& f) const {
    for (std::size_t w = 0; w < words_.size(); ++w) {
      for (std::uint64_t bits = words_[w]; bits != 0; bits &= bits - 1) {
        f(static_cast<Letter>(w * 64 + static_cast<std::size_t>(std::countr_zero(bits))));
      }
    }
  }

 private:
  void trim() { words_.back() &= mask_; }
  std::vector<std::uint64_t> words_;
  std::uint64_t mask_;  // the bits of the (only) word that are letters, when there are fewer than 64
};

// A label expression, kept as a tree until the propositions are known: an alias may be
// defined before the AP: line.
struct LabelNode {
  enum class Op { constant, proposition, alias, negation, conjunction, disjunction };
  Op op = Op::constant;
  std::uint32_t value = 0;  // constant: 0 or 1; proposition: its number; alias: its index
  std::size_t line = 0;
  std::vector<std::size_t> operands;  // negation: one; conjunction, disjunction: two or more
};

// The smallest set of the condition's marks whose being seen infinitely often (and no
// other mark) rejects, searched by size among a bounded number of candidates: every set
// when the condition reads up to 16 marks, the small ones beyond.
std::optional<MarkSet> rejecting_marks(const AcceptanceCondition& condition) {
  std::vector<unsigned> used;
  for (unsigned m = 0; m < max_marks; ++m) {
    if (condition.marks() >> m & 1U) used.push_back(m);
  }
  std::size_t budget = std::size_t{1} << 16;
  for (std::size_t size = 0; size <= used.size(); ++size) {
    // The subsets of `size` marks: selections of `used`, from the largest in
    // lexicographic order down.
    std::vector<char> pick(used.size(), 0);
    std::fill(pick.begin(), pick.begin() + static_cast<std::ptrdiff_t>(size), 1);
    do {
      MarkSet candidate = 0;
      for (std::size_t i = 0; i < used.size(); ++i) {
        if (pick[i]) candidate |= MarkSet{1} << used[i];
      }
      if (!condition.holds(candidate)) return candidate;
      if (--budget == 0) return std::nullopt;
    } while (std::prev_permutation(pick.begin(), pick.end()));
  }
  return std::nullopt;
}

// What acc-name: says, where that is quick to write down: the condition, or only its number
// of sets (parity, whose canonical encodings vary, and names meaning more sets than sense
// reads); nothing for a name sense does not check (HOA allows names of one's own).
struct NamedAcceptance {
  std::optional<AcceptanceCondition> condition;
  std::uint64_t sets = 0;
};

std::optional<NamedAcceptance> named_acceptance(const std::vector<std::string>& words) {
  using C = AcceptanceCondition;
  const std::string& name = words[0];
  if (words.size() == 1) {
    if (name == "Buchi") return NamedAcceptance{C::Inf(0), 1};
    if (name == "co-Buchi") return NamedAcceptance{C::Fin(0), 1};
    if (name == "all") return NamedAcceptance{C::t(), 0};
    if (name == "none") return NamedAcceptance{C::f(), 0};
    return std::nullopt;
  }
  if (words.back().empty() || !is_digit(words.back()[0])) return std::nullopt;
  const std::uint64_t n = std::stoull(words.back());  // an HOA integer: below 2^31
  if (words.size() == 4 && name == "parity" && (words[1] == "min" || words[1] == "max") &&
      (words[2] == "even" || words[2] == "odd"))
    return NamedAcceptance{std::nullopt, n};
  const bool pairs = name == "Rabin" || name == "Streett";
  if (words.size() != 2 || (!pairs && name != "generalized-Buchi" && name != "generalized-co-Buchi"))
    return std::nullopt;
  NamedAcceptance named{std::nullopt, pairs ? 2 * n : n};
  if (named.sets > max_marks) return named;
  std::vector<C> terms;
  for (unsigned i = 0; i < n; ++i) {
    if (name == "generalized-Buchi")
      terms.push_back(C::Inf(i));
    else if (name == "generalized-co-Buchi")
      terms.push_back(C::Fin(i));
    else if (name == "Rabin")
      terms.push_back(C::conjunction({C::Fin(2 * i), C::Inf(2 * i + 1)}));
    else
      terms.push_back(C::disjunction({C::Fin(2 * i), C::Inf(2 * i + 1)}));
  }
  const bool some = name == "generalized-co-Buchi" || name == "Rabin";
  named.condition = some ? C::disjunction(std::move(terms)) : C::conjunction(std::move(terms));
  return named;
}

// ------------------------------------------------------------------------------------------
// The reader: a recursive descent over the tokens, filling a transition table as the
// body's edges come, then the automaton from it.

class HoaReader {
 public:
  HoaReader(std::string_view text, std::string_view source)
      : text_(text), source_(source), tokens_(Lexer(text, source).tokens()) {}

  OmegaAutomaton read() {
    if (!at_header("HOA")) fail(peek().line, "not an HOA automaton: the text must begin with 'HOA: v1'");
    first_lines_.emplace("HOA", take().line);
    const Token& version = peek();
    if (version.kind != TokenKind::identifier) unexpected("the format version v1");
    take();
    if (version.text != "v1")
      fail(version.line, fmt::format("unsupported HOA version '{}' (sense reads v1)", version.text));
    while (!at(TokenKind::body)) {
      if (!at(TokenKind::header)) unexpected("a header item or '--BODY--'");
      read_header_item();
    }
    begin_body(take().line);
    read_body();
    if (!at(TokenKind::eof)) {
      if (at_header("HOA")) fail(peek().line, "a second automaton after --END-- (sense reads one automaton per text)");
      unexpected("nothing after '--END--'");
    }
    return build();
  }

 private:
  // --- Tokens -----------------------------------------------------------------------------

  // The next token; --ABORT-- may come anywhere and ends the reading.
  const Token& peek() const {
    const Token& t = tokens_[pos_];
    if (t.kind == TokenKind::abort) fail(t.line, "the automaton was aborted by its writer (--ABORT--)");
    return t;
  }
  const Token& take() {
    const Token& t = peek();
    if (t.kind != TokenKind::eof) ++pos_;
    return t;
  }
  bool at(TokenKind kind) const { return peek().kind == kind; }
  bool at_punctuation(char c) const { return at(TokenKind::punctuation) && peek().text[0] == c; }
  bool at_header(std::string_view name) const { return at(TokenKind::header) && peek().text == name; }

  [[noreturn]] void fail(std::size_t line, const std::string& what) const {
    throw Error(fmt::format("{}:{}: {}", source_, line, what));
  }
  // The token as the text has it, quoted, for messages.
  std::string shown(const Token& t) const {
    if (t.kind == TokenKind::eof) return "the end of the text";
    const std::string_view s = text_.substr(t.begin, t.end - t.begin);
    return s.size() > 40 ? fmt::format("'{}...'", s.substr(0, 40)) : fmt::format("'{}'", s);
  }
  [[noreturn]] void unexpected(std::string_view expected) const {
    const Token& t = peek();
    if (t.kind == TokenKind::eof) fail(t.line, fmt::format("unexpected end of the text (expected {})", expected));
    fail(t.line, fmt::format("unexpected {} (expected {})", shown(t), expected));
  }
  std::uint32_t take_integer(std::string_view expected) {
    if (!at(TokenKind::integer)) unexpected(expected);
    return take().value;
  }
  void take_punctuation(char c, std::string_view expected) {
    if (!at_punctuation(c)) unexpected(expected);
    take();
  }

  // --- The header ---------------------------------------------------------------------------

  void read_header_item() {
    const Token& item = take();
    const std::string& name = item.text;
    if (name == "HOA" || name == "States" || name == "AP" || name == "Acceptance") {
      // HOA allows each header item once, except Start:, Alias: and properties:.
      if (const auto [it, fresh] = first_lines_.emplace(name, item.line); !fresh)
        fail(item.line, fmt::format("a second '{}:' (the first is on line {})", name, it->second));
    }
    if (name == "States") {
      states_declared_ = take_integer("the number of states");
      states_line_ = item.line;
    } else if (name == "Start") {
      read_start(item);
    } else if (name == "AP") {
      read_propositions(item);
    } else if (name == "Alias") {
      read_alias();
    } else if (name == "Acceptance") {
      read_acceptance(item);
    } else if (name == "acc-name") {
      acc_name_.clear();
      acc_name_line_ = item.line;
      while (!at(TokenKind::header) && !at(TokenKind::body) && !at(TokenKind::eof)) acc_name_.push_back(take().text);
    } else if (name == "State") {
      fail(item.line, "'State:' in the header (the states come after '--BODY--')");
    } else if (name[0] >= 'A' && name[0] <= 'Z') {
      fail(item.line,
           fmt::format("unknown header item '{}:' (its upper-case initial says it changes the "
                       "automaton's meaning, and sense does not know it)",
                       name));
    } else {
      // tool:, name:, properties: and unknown lower-case items: HOA lets a reader ignore them.
      while (!at(TokenKind::header) && !at(TokenKind::body) && !at(TokenKind::eof)) take();
    }
  }

  void read_start(const Token& item) {
    std::vector<std::uint32_t> conjunction{take_integer("an initial state")};
    while (at_punctuation('&')) {
      take();
      conjunction.push_back(take_integer("a state after '&'"));
    }
    if (conjunction.size() > 1)
      fail(item.line,
           fmt::format("unsupported: Start: {} (alternating); {}", joined(conjunction, " & "), not_deterministic));
    if (start_ && *start_ != conjunction[0])
      fail(item.line,
           fmt::format("unsupported: a second initial state (Start: {}, after Start: {} on line {}); {}",
                       conjunction[0], *start_, start_line_, not_deterministic));
    if (!start_) start_line_ = item.line;
    start_ = conjunction[0];
  }

  void read_propositions(const Token& item) {
    const std::uint32_t count = take_integer("the number of atomic propositions");
    std::vector<std::string> names;
    while (at(TokenKind::string)) names.push_back(take().text);
    if (names.size() != count)
      fail(item.line, fmt::format("AP: {} declares {} proposition(s) but names {}", count, count, names.size()));
    if (count > OmegaAutomaton::max_propositions)
      fail(item.line,
           fmt::format("AP: {}: an automaton over {} atomic propositions is more than the {} sense supports", count,
                       count, OmegaAutomaton::max_propositions));
    for (std::size_t i = 0; i < names.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        if (names[i] == names[j])
          fail(item.line,
               fmt::format("AP: propositions {} and {} are both named \"{}\" (names must differ)", j, i, names[i]));
      }
    }
    propositions_ = std::move(names);
  }

  void read_alias() {
    if (!at(TokenKind::alias)) unexpected("an alias name such as @a");
    const Token& name = take();
    if (const auto it = alias_index_.find(name.text); it != alias_index_.end())
      fail(name.line,
           fmt::format("alias {} is defined twice (first on line {})", name.text, aliases_[it->second].line));
    const std::size_t root = parse_label(0);
    alias_index_.emplace(name.text, aliases_.size());
    aliases_.push_back({root, name.line});
  }

  void read_acceptance(const Token& item) {
    declared_marks_ = take_integer("the number of acceptance sets");
    if (declared_marks_ > max_marks)
      fail(item.line,
           fmt::format("Acceptance: {} declares more than the {} acceptance sets sense supports", declared_marks_,
                       max_marks));
    acceptance_line_ = item.line;
    const std::size_t first = pos_;
    acceptance_ = parse_condition(0);
    // Its text, spaces collapsed, for a message about acc-name:.
    acceptance_text_.clear();
    for (char c : text_.substr(tokens_[first].begin, tokens_[pos_ - 1].end - tokens_[first].begin)) {
      const bool space = c == ' ' || c == '\t' || c == '\n' || c == '\r';
      if (!space)
        acceptance_text_ += c;
      else if (!acceptance_text_.empty() && acceptance_text_.back() != ' ')
        acceptance_text_ += ' ';
    }
  }

  // acc-name: is informative; where its meaning is quick to write down, a contradiction
  // with Acceptance: is likely a writer's mistake, so it is reported.
  void check_acc_name() const {
    if (acc_name_.empty()) return;
    const auto named = named_acceptance(acc_name_);
    if (!named) return;
    std::string words;
    for (const auto& w : acc_name_) words += (words.empty() ? "" : " ") + w;
    if (named->condition) {
      if (negated_.empty() && named->condition->to_hoa() == acceptance_->to_hoa()) return;
      fail(acc_name_line_,
           fmt::format("'acc-name: {}' means 'Acceptance: {}', but the automaton has 'Acceptance: {} {}'", words,
                       named->condition->to_hoa(), declared_marks_, acceptance_text_));
    }
    if (named->sets != declared_marks_)
      fail(acc_name_line_,
           fmt::format("'acc-name: {}' means {} acceptance sets, but 'Acceptance: {}' declares {}", words, named->sets,
                       declared_marks_, declared_marks_));
  }

  // --- Labels: ! before & before | --------------------------------------------------------

  std::size_t add_node(LabelNode node) {
    nodes_.push_back(std::move(node));
    return nodes_.size() - 1;
  }

  std::size_t parse_label(int depth) {
    const std::size_t line = peek().line;
    std::vector<std::size_t> terms{parse_label_conjunction(depth)};
    while (at_punctuation('|')) {
      take();
      terms.push_back(parse_label_conjunction(depth));
    }
    return terms.size() == 1 ? terms[0] : add_node({LabelNode::Op::disjunction, 0, line, std::move(terms)});
  }

  std::size_t parse_label_conjunction(int depth) {
    const std::size_t line = peek().line;
    std::vector<std::size_t> factors{parse_label_literal(depth)};
    while (at_punctuation('&')) {
      take();
      factors.push_back(parse_label_literal(depth));
    }
    return factors.size() == 1 ? factors[0] : add_node({LabelNode::Op::conjunction, 0, line, std::move(factors)});
  }

  std::size_t parse_label_literal(int depth) {
    bool negated = false;
    while (at_punctuation('!')) {
      take();
      negated = !negated;
    }
    const Token& t = peek();
    std::size_t node = 0;
    if (at_punctuation('(')) {
      if (depth >= max_nesting) fail(t.line, fmt::format("a label nested deeper than {} parentheses", max_nesting));
      take();
      node = parse_label(depth + 1);
      take_punctuation(')', "')' or an operator");
    } else if (t.kind == TokenKind::identifier && (t.text == "t" || t.text == "f")) {
      take();
      node = add_node({LabelNode::Op::constant, t.text == "t" ? 1U : 0U, t.line, {}});
    } else if (t.kind == TokenKind::integer) {
      take();
      node = add_node({LabelNode::Op::proposition, t.value, t.line, {}});
    } else if (t.kind == TokenKind::alias) {
      const auto it = alias_index_.find(t.text);
      if (it == alias_index_.end())
        fail(t.line, fmt::format("alias {} is not defined (an alias must be defined before it is used)", t.text));
      take();
      node = add_node({LabelNode::Op::alias, static_cast<std::uint32_t>(it->second), t.line, {}});
    } else {
      unexpected("a label: a proposition number, an alias, t, f, '!' or '('");
    }
    return negated ? add_node({LabelNode::Op::negation, 0, t.line, {node}}) : node;
  }

  LetterSet evaluate(std::size_t index) const {
    const LabelNode& node = nodes_[index];
    const std::size_t n = propositions_.size();
    switch (node.op) {
      case LabelNode::Op::constant: return LetterSet(n, node.value != 0);
      case LabelNode::Op::proposition:
        if (node.value >= n)
          fail(node.line,
               fmt::format("AP {} names no proposition (AP: {} declares {})", node.value, n, declared_range(n)));
        return LetterSet::proposition(n, node.value);
      case LabelNode::Op::alias: return alias_values_[node.value];
      case LabelNode::Op::negation: {
        LetterSet s = evaluate(node.operands[0]);
        s.complement();
        return s;
      }
      case LabelNode::Op::conjunction:
      case LabelNode::Op::disjunction: {
        LetterSet s = evaluate(node.operands[0]);
        for (std::size_t i = 1; i < node.operands.size(); ++i) {
          if (node.op == LabelNode::Op::conjunction)
            s &= evaluate(node.operands[i]);
          else
            s |= evaluate(node.operands[i]);
        }
        return s;
      }
    }
    return LetterSet(n, false);
  }

  // A bracketed label's letters; its tree is dropped (only aliases' trees are kept).
  LetterSet read_bracketed_label() {
    take_punctuation('[', "'['");
    const std::size_t root = parse_label(0);
    take_punctuation(']', "']' or an operator");
    LetterSet letters = evaluate(root);
    nodes_.resize(alias_nodes_);
    return letters;
  }

  // --- Acceptance conditions: & before | ----------------------------------------------------

  AcceptanceCondition parse_condition(int depth) {
    std::vector<AcceptanceCondition> terms{parse_condition_conjunction(depth)};
    while (at_punctuation('|')) {
      take();
      terms.push_back(parse_condition_conjunction(depth));
    }
    return terms.size() == 1 ? std::move(terms[0]) : AcceptanceCondition::disjunction(std::move(terms));
  }

  AcceptanceCondition parse_condition_conjunction(int depth) {
    std::vector<AcceptanceCondition> factors{parse_condition_atom(depth)};
    while (at_punctuation('&')) {
      take();
      factors.push_back(parse_condition_atom(depth));
    }
    return factors.size() == 1 ? std::move(factors[0]) : AcceptanceCondition::conjunction(std::move(factors));
  }

  AcceptanceCondition parse_condition_atom(int depth) {
    const Token& t = peek();
    if (at_punctuation('(')) {
      if (depth >= max_nesting)
        fail(t.line, fmt::format("an acceptance condition nested deeper than {} parentheses", max_nesting));
      take();
      AcceptanceCondition inner = parse_condition(depth + 1);
      take_punctuation(')', "')' or an operator");
      return inner;
    }
    if (t.kind != TokenKind::identifier) unexpected("an acceptance condition: Inf(n), Fin(n), t, f or '('");
    take();
    if (t.text == "t") return AcceptanceCondition::t();
    if (t.text == "f") return AcceptanceCondition::f();
    if (t.text != "Inf" && t.text != "Fin")
      fail(t.line, fmt::format("unknown acceptance primitive '{}' (HOA v1 has Inf and Fin)", t.text));
    take_punctuation('(', fmt::format("'(' after {}", t.text));
    const bool negated = at_punctuation('!');
    if (negated) take();
    const std::size_t line = peek().line;
    unsigned mark = take_integer("an acceptance set number");
    if (mark >= declared_marks_)
      fail(line,
           fmt::format("{}({}{}) names no acceptance set (Acceptance: {} declares {})", t.text, negated ? "!" : "",
                       mark, declared_marks_, declared_range(declared_marks_)));
    take_punctuation(')', "')'");
    if (negated) mark = complement_mark(mark, line);
    return t.text == "Inf" ? AcceptanceCondition::Inf(mark) : AcceptanceCondition::Fin(mark);
  }

  // The fresh mark that will stand for the complement of `mark` (Inf(!m) is Inf(m')):
  // the sets after the declared ones, in the order of first use.
  unsigned complement_mark(unsigned mark, std::size_t line) {
    for (const auto& [m, complement] : negated_) {
      if (m == mark) return complement;
    }
    const unsigned complement = declared_marks_ + static_cast<unsigned>(negated_.size());
    if (complement >= max_marks)
      fail(
          line,
          fmt::format("the complement of acceptance set {} needs a set beyond the {} sense supports", mark, max_marks));
    negated_.emplace_back(mark, complement);
    return complement;
  }

  // --- The body -----------------------------------------------------------------------------

  // What the header must have given, checked once it ends; the table for the States: it declares.
  void begin_body(std::size_t line) {
    body_line_ = line;
    if (!acceptance_) fail(line, "no 'Acceptance:' in the header (HOA requires one)");
    if (!start_) fail(line, "no 'Start:' in the header: the automaton has no initial state (sense needs one)");
    letters_ = std::size_t{1} << propositions_.size();
    // The aliases' letters, each once (an alias only names earlier ones).
    require_memory(
        static_cast<double>(aliases_.size()) * static_cast<double>(LetterSet(propositions_.size(), false).bytes()),
        fmt::format("the letters of {} aliases", aliases_.size()));
    for (const auto& alias : aliases_) alias_values_.push_back(evaluate(alias.root));
    alias_nodes_ = nodes_.size();
    check_acc_name();
    if (states_declared_) {
      if (*states_declared_ > OmegaAutomaton::max_table_entries / letters_)
        fail(states_line_,
             fmt::format("an automaton of {} states over {} propositions is too large (at most {} transitions)",
                         *states_declared_, propositions_.size(), OmegaAutomaton::max_table_entries));
      grow_table(*states_declared_);
    }
    need_state(*start_, start_line_);
  }

  void grow_table(std::size_t states) {
    if (states <= states_) return;
    const std::size_t entries = states * letters_;
    if (entries > targets_.capacity()) {
      require_memory(static_cast<double>(entries) * (sizeof(std::uint32_t) + sizeof(MarkSet)),
                     fmt::format("the transition table of {} states", states));
    }
    targets_.resize(entries, no_edge);
    marks_.resize(entries, 0);
    listed_.resize(states, 0);
    names_.resize(states);
    states_ = states;
  }

  // A state the text names on `line`: declared, or (without States:) one more for the table.
  void need_state(std::uint32_t state, std::size_t line) {
    if (states_declared_) {
      if (state >= *states_declared_)
        fail(line,
             fmt::format("state {} does not exist (States: {} declares {})", state, *states_declared_,
                         declared_range(*states_declared_)));
      return;
    }
    if (state >= OmegaAutomaton::max_table_entries / letters_)
      fail(line,
           fmt::format("state {}: an automaton over {} propositions has at most {} states in sense", state,
                       propositions_.size(), OmegaAutomaton::max_table_entries / letters_));
    grow_table(std::size_t{state} + 1);
  }

  void read_body() {
    while (true) {
      if (at(TokenKind::end)) {
        finish_state();
        take();
        return;
      }
      if (at_header("State")) {
        finish_state();
        read_state_line();
      } else if (!current_ || at(TokenKind::eof)) {
        unexpected(current_ ? "an edge, 'State:' or '--END--'" : "'State:' or '--END--'");
      } else {
        read_edge();
      }
    }
  }

  void read_state_line() {
    const std::size_t line = take().line;
    CurrentState c;
    c.line = line;
    if (at_punctuation('[')) c.label = read_bracketed_label();
    const std::size_t number_line = peek().line;
    c.state = take_integer("a state number");
    need_state(c.state, number_line);
    if (listed_[c.state] != 0)
      fail(line, fmt::format("state {} is listed twice (first on line {})", c.state, listed_[c.state]));
    listed_[c.state] = line;
    if (at(TokenKind::string)) names_[c.state] = take().text;
    c.marks = read_marks();
    current_ = std::move(c);
  }

  // An optional {m ...}, each set declared by Acceptance:.
  MarkSet read_marks() {
    if (!at_punctuation('{')) return 0;
    take();
    MarkSet marks = 0;
    while (!at_punctuation('}')) {
      const std::size_t line = peek().line;
      const std::uint32_t m = take_integer("an acceptance set number or '}'");
      if (m >= declared_marks_)
        fail(line,
             fmt::format("acceptance set {} is not declared (Acceptance: {} declares {})", m, declared_marks_,
                         declared_range(declared_marks_)));
      marks |= MarkSet{1} << m;
    }
    take();
    return marks;
  }

  void read_edge() {
    CurrentState& c = *current_;
    const std::size_t line = peek().line;
    if (!at_punctuation('[') && !at(TokenKind::integer)) unexpected("an edge, 'State:' or '--END--'");
    std::optional<LetterSet> label;
    if (at_punctuation('[')) label = read_bracketed_label();
    std::vector<std::uint32_t> targets{take_integer("the edge's target state")};
    while (at_punctuation('&')) {
      take();
      targets.push_back(take_integer("a state after '&'"));
    }
    if (targets.size() > 1)
      fail(line,
           fmt::format("unsupported: an edge to {} (alternating); {}", joined(targets, " & "), not_deterministic));
    const std::uint32_t target = targets[0];
    need_state(target, line);
    // Marks on the State: line belong to every edge leaving the state.
    const MarkSet marks = read_marks() | c.marks;
    if (label) {
      // HOA: with a state label, edges have none; if one edge has a label, all have.
      if (c.label) fail(line, fmt::format("state {} has a state label, so its edges may not have labels", c.state));
      if (c.implicit > 0)
        fail(line, fmt::format("state {} mixes edges with and without labels (HOA: all or none)", c.state));
      ++c.labelled;
      label->for_each([&](Letter l) { add_transition(line, l, target, marks); });
    } else if (c.label) {
      // A state label is HOA's shorthand for that label on every outgoing edge.
      c.label->for_each([&](Letter l) { add_transition(line, l, target, marks); });
    } else {
      if (c.labelled > 0)
        fail(line, fmt::format("state {} mixes edges with and without labels (HOA: all or none)", c.state));
      // Implicit labels: the k-th edge is the letter k.
      if (c.implicit >= letters_)
        fail(line,
             fmt::format("state {} has more than {} edges without labels (implicit labels: one per letter)", c.state,
                         letters_));
      add_transition(line, static_cast<Letter>(c.implicit++), target, marks);
    }
  }

  void finish_state() {
    if (current_ && current_->implicit > 0 && current_->implicit < letters_)
      fail(current_->line,
           fmt::format("state {} has {} edges without labels, but implicit labels need one per letter ({})",
                       current_->state, current_->implicit, letters_));
    current_.reset();
  }

  void add_transition(std::size_t line, Letter letter, std::uint32_t target, MarkSet marks) {
    const std::size_t state = current_->state;
    const std::size_t i = state * letters_ + letter;
    if (targets_[i] == no_edge) {
      targets_[i] = target;
      marks_[i] = marks;
    } else if (targets_[i] != target || marks_[i] != marks) {
      fail(line,
           fmt::format("state {} has two transitions on the letter {} (to {} and to {}): the automaton is not "
                       "deterministic",
                       state, letter_text(letter), edge_text(targets_[i], marks_[i]), edge_text(target, marks)));
    }
    // The same transition twice is no choice: HOA's semantics reads it once.
  }

  // A letter with the propositions' names: "a & !b", a name not an identifier quoted.
  std::string letter_text(Letter letter) const {
    if (propositions_.empty()) return "t";
    std::string out;
    for (std::size_t i = 0; i < propositions_.size(); ++i) {
      const std::string& name = propositions_[i];
      const bool plain = !name.empty() && is_word_start(name[0]) &&
          std::all_of(name.begin(), name.end(), [](char c) { return is_word_char(c) && c != '-'; });
      out += fmt::format("{}{}{}", i == 0 ? "" : " & ", (letter >> i & 1U) ? "" : "!",
                         plain ? name : fmt::format("\"{}\"", name));
    }
    return out;
  }

  static std::string edge_text(std::uint32_t target, MarkSet marks) {
    std::string out = std::to_string(target);
    if (marks == 0) return out;
    out += " {";
    for (unsigned m = 0; m < max_marks; ++m) {
      if (marks >> m & 1U) out += fmt::format("{}{}", out.back() == '{' ? "" : " ", m);
    }
    return out + "}";
  }

  // --- The automaton ------------------------------------------------------------------------

  OmegaAutomaton build() {
    add_complement_marks();
    AcceptanceCondition acceptance = *acceptance_;
    unsigned mark_count = declared_marks_ + static_cast<unsigned>(negated_.size());
    const bool incomplete = std::find(targets_.begin(), targets_.end(), no_edge) != targets_.end();
    const MarkSet sink_marks = incomplete ? rejecting_sink_marks(acceptance, mark_count) : 0;
    try {
      OmegaAutomaton a(propositions_, states_ + (incomplete ? 1 : 0));
      a.set_initial(*start_);
      a.set_acceptance(std::move(acceptance), mark_count);
      const std::size_t sink = states_;
      for (std::size_t q = 0; q < states_; ++q) {
        a.set_state_name(q, names_[q]);
        for (std::size_t l = 0; l < letters_; ++l) {
          const std::size_t i = q * letters_ + l;
          if (targets_[i] == no_edge)
            a.set_transition(q, static_cast<Letter>(l), sink, 0);
          else
            a.set_transition(q, static_cast<Letter>(l), targets_[i], marks_[i]);
        }
      }
      if (incomplete) {
        a.set_state_name(sink, "sink");
        for (std::size_t l = 0; l < letters_; ++l) a.set_transition(sink, static_cast<Letter>(l), sink, sink_marks);
      }
      return a;
    } catch (const Error& e) {
      throw Error(fmt::format("{}:{}: {}", source_, states_line_ != 0 ? states_line_ : body_line_, e.what()),
                  e.category());
    }
  }

  // Each complement mark is carried by exactly the transitions without its mark (Inf(!m) is Inf(m')).
  void add_complement_marks() {
    for (std::size_t i = 0; i < targets_.size(); ++i) {
      if (targets_[i] == no_edge) continue;
      for (const auto& [mark, complement] : negated_) {
        if (!(marks_[i] >> mark & 1U)) marks_[i] |= MarkSet{1} << complement;
      }
    }
  }

  // The marks of the sink's self-loop: a rejecting set of the condition's marks or, when
  // there is none (the condition t, say), a fresh mark k, the condition becoming acc & Fin(k).
  MarkSet rejecting_sink_marks(AcceptanceCondition& acceptance, unsigned& mark_count) const {
    if (const auto rejecting = rejecting_marks(acceptance)) return *rejecting;
    if (mark_count >= max_marks)
      fail(acceptance_line_,
           fmt::format("a rejecting sink for the missing transitions needs acceptance set {}, "
                       "more than the {} sense supports",
                       max_marks, max_marks));
    acceptance = AcceptanceCondition::conjunction({std::move(acceptance), AcceptanceCondition::Fin(mark_count)});
    return MarkSet{1} << mark_count++;
  }

  struct Alias {
    std::size_t root;  // in nodes_
    std::size_t line;
  };
  // The State: being read and what its edges must agree with.
  struct CurrentState {
    std::uint32_t state = 0;
    std::size_t line = 0;
    std::optional<LetterSet> label;  // a state label
    MarkSet marks = 0;  // state-based marks
    std::size_t labelled = 0, implicit = 0;  // its edges with and without labels so far
  };

  std::string_view text_, source_;
  std::vector<Token> tokens_;
  std::size_t pos_ = 0;

  // The header.
  std::map<std::string, std::size_t> first_lines_;  // the items allowed once, at their line
  std::optional<std::uint32_t> states_declared_;
  std::size_t states_line_ = 0;
  std::optional<std::uint32_t> start_;
  std::size_t start_line_ = 0;
  std::vector<std::string> propositions_;
  std::optional<AcceptanceCondition> acceptance_;  // negated marks already replaced
  unsigned declared_marks_ = 0;
  std::size_t acceptance_line_ = 0;
  std::string acceptance_text_;
  std::vector<std::pair<unsigned, unsigned>> negated_;  // a mark and the fresh mark of its complement
  std::vector<std::string> acc_name_;
  std::size_t acc_name_line_ = 0;
  std::vector<LabelNode> nodes_;
  std::vector<Alias> aliases_;
  std::map<std::string, std::size_t> alias_index_;
  std::vector<LetterSet> alias_values_;
  std::size_t alias_nodes_ = 0;  // nodes_ up to here are aliases' trees

  // The body: a state × letter table filled as edges come.
  std::size_t body_line_ = 0;
  std::size_t letters_ = 1;
  std::size_t states_ = 0;
  std::vector<std::uint32_t> targets_;  // no_edge where no edge was given
  std::vector<MarkSet> marks_;
  std::vector<std::size_t> listed_;  // the line of a state's State:, 0 if none yet
  std::vector<std::string> names_;
  std::optional<CurrentState> current_;
};

}  // namespace

OmegaAutomaton read_hoa(std::string_view text, std::string_view source) { return HoaReader(text, source).read(); }

OmegaAutomaton load_hoa(const std::filesystem::path& file) {
  return read_hoa(detail::read_bounded_text(file, 16u << 20, "an HOA file"), file.string());
}

}  // namespace sense
