#include <cctype>
#include <cmath>
#include <cstdlib>

#include "syntax.hpp"

namespace narrate::dialect {

std::string describe(const Token& t) {
  switch (t.kind) {
    case Tok::End:
      return "the end of the expression";
    case Tok::Number:
      return "number `" + std::string(t.text) + "`";
    case Tok::Name:
      return "name `" + std::string(t.text) + "`";
    default:
      return "`" + std::string(t.text) + "`";
  }
}

std::vector<Token> tokenize(std::string_view s) {
  std::vector<Token> out;
  std::size_t i = 0;
  auto col = [&](std::size_t p) { return static_cast<int>(p) + 1; };
  while (i < s.size()) {
    const char c = s[i];
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
      ++i;
      continue;
    }
    const std::size_t start = i;
    if (std::isdigit(static_cast<unsigned char>(c)) ||
        (c == '.' && i + 1 < s.size() && std::isdigit(static_cast<unsigned char>(s[i + 1])))) {
      while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
      if (i < s.size() && s[i] == '.') {
        ++i;
        while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
      }
      if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
        std::size_t j = i + 1;
        if (j < s.size() && (s[j] == '+' || s[j] == '-')) ++j;
        if (j < s.size() && std::isdigit(static_cast<unsigned char>(s[j]))) {
          i = j;
          while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
        } else {
          throw SyntaxError{
              col(i),
              "malformed exponent in number `" + std::string(s.substr(start, j - start)) + "`",
              "expected digits after `e`, as in 1e-3"};
        }
      }
      if (i < s.size() && (std::isalpha(static_cast<unsigned char>(s[i])) || s[i] == '_'))
        throw SyntaxError{col(i), "unexpected `" + std::string(1, s[i]) + "` right after a number",
                          s[i] == 'j' ? "complex numbers are not part of the dialect" : ""};
      const std::string text(s.substr(start, i - start));
      const double v = std::strtod(text.c_str(), nullptr);
      if (!std::isfinite(v))
        throw SyntaxError{col(start), "the number `" + text + "` is out of range", ""};
      out.push_back({Tok::Number, s.substr(start, i - start), col(start), v});
      continue;
    }
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      while (i < s.size() && (std::isalnum(static_cast<unsigned char>(s[i])) || s[i] == '_')) ++i;
      const std::string_view name = s.substr(start, i - start);
      if (name.substr(0, 2) == "__")
        throw SyntaxError{col(start), "`" + std::string(name) + "` is not allowed",
                          "names starting with `__` are never part of the dialect"};
      out.push_back({Tok::Name, name, col(start)});
      continue;
    }
    auto two = [&](char next) { return i + 1 < s.size() && s[i + 1] == next; };
    auto push = [&](Tok k, std::size_t len) {
      out.push_back({k, s.substr(start, len), col(start)});
      i += len;
    };
    switch (c) {
      case '(':
        push(Tok::LParen, 1);
        continue;
      case ')':
        push(Tok::RParen, 1);
        continue;
      case '[':
        push(Tok::LBracket, 1);
        continue;
      case ']':
        push(Tok::RBracket, 1);
        continue;
      case ',':
        push(Tok::Comma, 1);
        continue;
      case '.':
        push(Tok::Dot, 1);
        continue;
      case ':':
        push(Tok::Colon, 1);
        continue;
      case '+':
        push(Tok::Plus, 1);
        continue;
      case '-':
        push(Tok::Minus, 1);
        continue;
      case '*':
        if (two('*'))
          push(Tok::StarStar, 2);
        else
          push(Tok::Star, 1);
        continue;
      case '/':
        if (two('/'))
          throw SyntaxError{col(start), "floor division `//` is not part of the dialect",
                            "use `/`"};
        push(Tok::Slash, 1);
        continue;
      case '<':
        if (two('='))
          push(Tok::Le, 2);
        else
          push(Tok::Lt, 1);
        continue;
      case '>':
        if (two('='))
          push(Tok::Ge, 2);
        else
          push(Tok::Gt, 1);
        continue;
      case '=':
        if (two('='))
          push(Tok::EqEq, 2);
        else
          push(Tok::Assign, 1);
        continue;
      case '!':
        if (two('=')) {
          push(Tok::NotEq, 2);
          continue;
        }
        break;
      default:
        break;
    }
    std::string hint;
    switch (c) {
      case '\'':
      case '"':
        hint = "the dialect has no strings; expected a number, a name or a bracket";
        break;
      case '^':
        hint = "use `**` for powers";
        break;
      case '@':
        hint = "matrix products are not part of the dialect; use ca.dot(a, b)";
        break;
      case '%':
        hint = "the modulo operator is not part of the dialect";
        break;
      case ';':
        hint = "an answer field holds one expression, not statements";
        break;
      case '{':
      case '}':
        hint = "dictionaries and sets are not part of the dialect";
        break;
      case '&':
      case '|':
      case '~':
        hint = "logical operators are not part of the dialect; use ca.if_else";
        break;
      case '#':
        hint = "comments are not allowed inside an expression";
        break;
      default:
        break;
    }
    const bool printable =
        static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f;
    throw SyntaxError{col(start),
                      printable ? "unexpected character `" + std::string(1, c) + "`"
                                : "unexpected byte 0x" +
                                      std::string(1, "0123456789abcdef"[(c >> 4) & 0xf]) +
                                      std::string(1, "0123456789abcdef"[c & 0xf]),
                      hint};
  }
  out.push_back({Tok::End, std::string_view(), col(s.size())});
  return out;
}

}  // namespace narrate::dialect
