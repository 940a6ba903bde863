#pragma once
// Internal: tokens and syntax tree of one dialect expression.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "narrate/dialect/diagnostic.hpp"

namespace narrate::dialect {

struct Limits;

enum class Tok {
  Number,
  Name,
  LParen,
  RParen,
  LBracket,
  RBracket,
  Comma,
  Dot,
  Colon,
  Assign,  // only inside calls, for keyword arguments
  Plus,
  Minus,
  Star,
  Slash,
  StarStar,
  Lt,
  Le,
  Gt,
  Ge,
  EqEq,
  NotEq,
  End,
};

struct Token {
  Tok kind;
  std::string_view text;
  int col;  // 1-based
  double number = 0.0;
};

/// A syntax error: stops parsing of the field.
struct SyntaxError {
  int col;
  std::string message;
  std::string hint;
};

/// Splits an expression into tokens; throws SyntaxError.
std::vector<Token> tokenize(std::string_view text);

/// Syntax tree node.
struct Ast {
  enum class Kind {
    Number,
    Name,
    Attribute,
    Call,
    Index,
    Slice,
    List,
    Unary,
    Binary,
    Compare,
    Keyword
  };
  Kind kind;
  int col;
  double number = 0.0;
  std::string name;   // Name, Attribute (the attribute), Keyword (argument name)
  Tok op = Tok::End;  // Unary, Binary, Compare
  // Attribute: [base]; Call: [callee, args...]; Index: [base, subscript];
  // Slice: [start, stop, step] (null when omitted); List: elements; Unary: [operand];
  // Binary/Compare: [lhs, rhs]; Keyword: [value]
  std::vector<std::unique_ptr<Ast>> kids;
};

/// Parses a whole expression; throws SyntaxError.
std::unique_ptr<Ast> parse_expression(std::string_view text, int max_depth);

/// Printable spelling of a token kind ("`**`", "a number", "the end").
std::string describe(const Token& t);

}  // namespace narrate::dialect
