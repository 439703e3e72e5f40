// compare_generated(): is a committed generated header still what the generator gives, up to
// rounding? Tokens must match one for one; numbers are compared numerically. A braced list that
// holds numbers only (a matrix's data) is compared relative to its largest entry, because the
// small entries of a matrix carry the rounding of its large ones; a number elsewhere is compared
// relative to itself, except integer literals (sizes, node indices), which must be equal.
#include <cctype>
#include <charconv>
#include <cmath>
#include <sstream>
#include <vector>

#include "proprio/codegen/emit.hpp"

namespace proprio::codegen {
namespace {

struct Token {
  enum Kind { number, other } kind = other;
  std::string_view text;
  int line = 1;
  double value = 0.0;
  bool integer = false;
};

std::vector<Token> tokenize(std::string_view s) {
  std::vector<Token> out;
  int line = 1;
  std::size_t i = 0;
  while (i < s.size()) {
    const char c = s[i];
    if (c == '\n') { ++line; ++i; continue; }
    if (std::isspace(static_cast<unsigned char>(c))) { ++i; continue; }
    const bool starts_number = std::isdigit(static_cast<unsigned char>(c)) ||
                               ((c == '-' || c == '.') && i + 1 < s.size() &&
                                (std::isdigit(static_cast<unsigned char>(s[i + 1])) || s[i + 1] == '.'));
    if (starts_number) {
      std::size_t j = i + 1;
      while (j < s.size()) {
        const char d = s[j];
        if (std::isdigit(static_cast<unsigned char>(d)) || d == '.' || d == 'e' || d == 'E') { ++j; continue; }
        if ((d == '+' || d == '-') && (s[j - 1] == 'e' || s[j - 1] == 'E')) { ++j; continue; }
        break;
      }
      Token t{Token::number, s.substr(i, j - i), line};
      const auto res = std::from_chars(t.text.data(), t.text.data() + t.text.size(), t.value);
      if (res.ec != std::errc() || res.ptr != t.text.data() + t.text.size()) t.kind = Token::other;
      t.integer = t.text.find_first_of(".eE") == std::string_view::npos;
      out.push_back(t);
      i = j;
      continue;
    }
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      std::size_t j = i + 1;
      while (j < s.size() && (std::isalnum(static_cast<unsigned char>(s[j])) || s[j] == '_')) ++j;
      out.push_back({Token::other, s.substr(i, j - i), line});
      i = j;
      continue;
    }
    out.push_back({Token::other, s.substr(i, 1), line});
    ++i;
  }
  return out;
}

struct Group {
  std::vector<std::pair<const Token*, const Token*>> numbers;
  bool pure = true;  // numbers and commas only
};

}  // namespace

TextComparison compare_generated(std::string_view a, std::string_view b, double relative_tolerance, double absolute_floor) {
  const std::vector<Token> ta = tokenize(a), tb = tokenize(b);
  TextComparison res;
  auto differ = [&](const Token& x, const Token& y, const std::string& why) {
    if (res.same) {
      std::ostringstream s;
      s << "line " << x.line << ": '" << x.text << "' vs line " << y.line << ": '" << y.text << "'" << why;
      res.first_difference = s.str();
    }
    res.same = false;
  };
  auto check = [&](const Token& x, const Token& y, double scale) {
    const double d = std::abs(x.value - y.value);
    const double rel = d / std::max({scale, absolute_floor, 1e-300});
    if (d > 0) res.max_relative_difference = std::max(res.max_relative_difference, rel);
    if (rel > relative_tolerance) differ(x, y, " (relative difference " + std::to_string(rel) + ")");
  };
  auto resolve = [&](const Group& g) {
    double scale = 0.0;
    if (g.pure)
      for (const auto& [x, y] : g.numbers) scale = std::max({scale, std::abs(x->value), std::abs(y->value)});
    for (const auto& [x, y] : g.numbers) {
      if (!g.pure && x->integer && y->integer) {
        if (x->text != y->text) differ(*x, *y, " (integers differ)");
        continue;
      }
      check(*x, *y, g.pure ? scale : std::max(std::abs(x->value), std::abs(y->value)));
    }
  };
  if (ta.size() != tb.size()) {
    std::ostringstream s;
    s << "different token counts: " << ta.size() << " vs " << tb.size();
    res.first_difference = s.str();
    res.same = false;
  }
  std::vector<Group> stack(1);
  const std::size_t n = std::min(ta.size(), tb.size());
  for (std::size_t k = 0; k < n && res.same; ++k) {
    const Token &x = ta[k], &y = tb[k];
    if (x.kind != y.kind) { differ(x, y, ""); break; }
    if (x.kind == Token::number) { stack.back().numbers.push_back({&x, &y}); continue; }
    if (x.text != y.text) { differ(x, y, ""); break; }
    if (x.text == "{") { stack.emplace_back(); continue; }
    if (x.text == "}" && stack.size() > 1) {
      resolve(stack.back());
      stack.pop_back();
      stack.back().pure = false;
      continue;
    }
    if (x.text != ",") stack.back().pure = false;
  }
  while (!stack.empty() && res.same) {
    stack.back().pure = false;
    resolve(stack.back());
    stack.pop_back();
  }
  return res;
}

}  // namespace proprio::codegen
