// Recursive-descent parser with Python's precedence: comparisons < (+ -) < (* /) < unary
// < ** (right-associative, binds tighter than a unary minus on its left) < call/index/attribute.

#include <set>

#include "syntax.hpp"

namespace narrate::dialect {
namespace {

using AstPtr = std::unique_ptr<Ast>;

const std::set<std::string_view>& python_keywords() {
  static const std::set<std::string_view> k = {
      "and",    "as",   "assert", "async",  "await",    "break", "class", "continue", "def",
      "del",    "elif", "else",   "except", "finally",  "for",   "from",  "global",   "if",
      "import", "in",   "is",     "lambda", "nonlocal", "not",   "or",    "pass",     "raise",
      "return", "try",  "while",  "with",   "yield",    "True",  "False", "None"};
  return k;
}

AstPtr node(Ast::Kind kind, int col) {
  auto n = std::make_unique<Ast>();
  n->kind = kind;
  n->col = col;
  return n;
}

class Parser {
 public:
  Parser(std::vector<Token> tokens, int max_depth) : t_(std::move(tokens)), max_depth_(max_depth) {}

  AstPtr parse() {
    AstPtr e = expression();
    if (peek().kind != Tok::End) {
      const Token& t = peek();
      std::string hint = "expected an operator or the end of the expression";
      if (t.kind == Tok::Name && (t.text == "if" || t.text == "else"))
        hint = "conditional expressions are written ca.if_else(condition, a, b)";
      else if (t.kind == Tok::Name && (t.text == "and" || t.text == "or"))
        hint = "logical operators are not part of the dialect";
      else if (t.kind == Tok::Assign)
        hint = "`=` assigns; compare with `==`, or write only the expression";
      else if (t.kind == Tok::RParen || t.kind == Tok::RBracket)
        hint = "unbalanced `" + std::string(t.text) + "`: nothing opened it";
      throw SyntaxError{t.col, "unexpected " + describe(t) + " after a complete expression", hint};
    }
    return e;
  }

 private:
  const Token& peek(int k = 0) const {
    return t_[std::min(pos_ + static_cast<std::size_t>(k), t_.size() - 1)];
  }
  const Token& next() { return t_[std::min(pos_++, t_.size() - 1)]; }
  bool accept(Tok k) {
    if (peek().kind != k) return false;
    ++pos_;
    return true;
  }
  const Token& expect(Tok k, const char* what, int open_col = 0) {
    const Tok found = peek().kind;
    if (found != k && open_col > 0 &&
        (found == Tok::Name || found == Tok::Number || found == Tok::LParen ||
         found == Tok::LBracket)) {
      // Two operands side by side ("x_rig[:3]ht"): the bracket is fine, the juxtaposition is not.
      throw SyntaxError{peek().col,
                        "unexpected " + describe(peek()) + " after a complete expression",
                        "expected an operator or " + std::string(what)};
    }
    if (found != k) {
      std::string msg = "expected " + std::string(what) + ", found " + describe(peek());
      std::string hint;
      if (open_col > 0) hint = "unbalanced bracket opened at col " + std::to_string(open_col);
      throw SyntaxError{peek().col, msg, hint};
    }
    return next();
  }

  struct DepthGuard {
    Parser& p;
    explicit DepthGuard(Parser& parser, int col) : p(parser) {
      if (++p.depth_ > p.max_depth_)
        throw SyntaxError{col, "nesting deeper than " + std::to_string(p.max_depth_) + " levels",
                          "simplify the expression"};
    }
    ~DepthGuard() { --p.depth_; }
  };

  AstPtr expression() {
    DepthGuard guard(*this, peek().col);
    AstPtr lhs = arith();
    if (is_comparison(peek().kind)) {
      const Token op = next();
      AstPtr rhs = arith();
      if (is_comparison(peek().kind))
        throw SyntaxError{peek().col, "chained comparisons are not part of the dialect",
                          "nest ca.if_else calls instead"};
      auto n = node(Ast::Kind::Compare, op.col);
      n->op = op.kind;
      n->kids.push_back(std::move(lhs));
      n->kids.push_back(std::move(rhs));
      return n;
    }
    return lhs;
  }

  static bool is_comparison(Tok k) {
    return k == Tok::Lt || k == Tok::Le || k == Tok::Gt || k == Tok::Ge || k == Tok::EqEq ||
           k == Tok::NotEq;
  }

  AstPtr binary_chain(AstPtr (Parser::*operand)(), Tok op1, Tok op2) {
    AstPtr lhs = (this->*operand)();
    while (peek().kind == op1 || peek().kind == op2) {
      const Token op = next();
      AstPtr rhs = (this->*operand)();
      auto n = node(Ast::Kind::Binary, op.col);
      n->op = op.kind;
      n->kids.push_back(std::move(lhs));
      n->kids.push_back(std::move(rhs));
      lhs = std::move(n);
    }
    return lhs;
  }

  AstPtr arith() { return binary_chain(&Parser::term, Tok::Plus, Tok::Minus); }
  AstPtr term() { return binary_chain(&Parser::unary, Tok::Star, Tok::Slash); }

  AstPtr unary() {
    if (peek().kind == Tok::Minus || peek().kind == Tok::Plus) {
      DepthGuard guard(*this, peek().col);
      const Token op = next();
      auto n = node(Ast::Kind::Unary, op.col);
      n->op = op.kind;
      n->kids.push_back(unary());
      return n;
    }
    return power();
  }

  AstPtr power() {
    AstPtr base = postfix();
    if (peek().kind == Tok::StarStar) {
      DepthGuard guard(*this, peek().col);
      const Token op = next();
      auto n = node(Ast::Kind::Binary, op.col);
      n->op = Tok::StarStar;
      n->kids.push_back(std::move(base));
      n->kids.push_back(unary());  // 2 ** -1, and a ** b ** c == a ** (b ** c)
      return n;
    }
    return base;
  }

  AstPtr postfix() {
    AstPtr e = atom();
    for (;;) {
      if (peek().kind == Tok::LParen) {
        DepthGuard guard(*this, peek().col);
        const Token open = next();
        auto call = node(Ast::Kind::Call, open.col);
        call->kids.push_back(std::move(e));
        if (!accept(Tok::RParen)) {
          for (;;) {
            if (peek().kind == Tok::Name && peek(1).kind == Tok::Assign) {
              const Token name = next();
              next();
              auto kw = node(Ast::Kind::Keyword, name.col);
              kw->name = std::string(name.text);
              kw->kids.push_back(expression());
              call->kids.push_back(std::move(kw));
            } else {
              call->kids.push_back(expression());
            }
            if (accept(Tok::Comma)) {
              if (accept(Tok::RParen)) break;
              continue;
            }
            expect(Tok::RParen, "`,` or `)`", open.col);
            break;
          }
        }
        e = std::move(call);
      } else if (peek().kind == Tok::LBracket) {
        DepthGuard guard(*this, peek().col);
        const Token open = next();
        auto index = node(Ast::Kind::Index, open.col);
        index->kids.push_back(std::move(e));
        index->kids.push_back(subscript(open.col));
        expect(Tok::RBracket, "`]`", open.col);
        e = std::move(index);
      } else if (peek().kind == Tok::Dot) {
        const Token dot = next();
        const Token& name = expect(Tok::Name, "an attribute name after `.`");
        auto attr = node(Ast::Kind::Attribute, name.col);
        attr->name = std::string(name.text);
        attr->kids.push_back(std::move(e));
        e = std::move(attr);
        (void)dot;
      } else {
        return e;
      }
    }
  }

  AstPtr subscript(int open_col) {
    AstPtr start, stop, step;
    const int col = peek().col;
    if (peek().kind != Tok::Colon) {
      start = expression();
      if (peek().kind == Tok::Comma)
        throw SyntaxError{peek().col, "multi-dimensional indexing is not part of the dialect",
                          "vectors take one index or slice"};
      if (peek().kind != Tok::Colon) return start;
    }
    auto slice = node(Ast::Kind::Slice, col);
    expect(Tok::Colon, "`:`", open_col);
    if (peek().kind != Tok::RBracket && peek().kind != Tok::Colon) stop = expression();
    if (accept(Tok::Colon) && peek().kind != Tok::RBracket) step = expression();
    slice->kids.push_back(std::move(start));
    slice->kids.push_back(std::move(stop));
    slice->kids.push_back(std::move(step));
    return slice;
  }

  AstPtr atom() {
    const Token& t = peek();
    switch (t.kind) {
      case Tok::Number: {
        next();
        auto n = node(Ast::Kind::Number, t.col);
        n->number = t.number;
        return n;
      }
      case Tok::Name: {
        if (python_keywords().count(t.text)) {
          std::string hint = "it is a Python keyword, not part of the dialect";
          if (t.text == "if")
            hint = "conditional expressions are written ca.if_else(condition, a, b)";
          if (t.text == "import" || t.text == "lambda")
            hint = "an answer holds math only; nothing is executed";
          throw SyntaxError{t.col, "unexpected `" + std::string(t.text) + "`", hint};
        }
        next();
        auto n = node(Ast::Kind::Name, t.col);
        n->name = std::string(t.text);
        return n;
      }
      case Tok::LParen: {
        DepthGuard guard(*this, t.col);
        const Token open = next();
        AstPtr inner = expression();
        if (peek().kind == Tok::Comma)
          throw SyntaxError{peek().col, "tuples are not part of the dialect",
                            "write vectors as [a, b, c]"};
        expect(Tok::RParen, "`)`", open.col);
        return inner;
      }
      case Tok::LBracket: {
        DepthGuard guard(*this, t.col);
        const Token open = next();
        auto list = node(Ast::Kind::List, open.col);
        if (!accept(Tok::RBracket)) {
          for (;;) {
            list->kids.push_back(expression());
            if (accept(Tok::Comma)) {
              if (accept(Tok::RBracket)) break;
              continue;
            }
            expect(Tok::RBracket, "`,` or `]`", open.col);
            break;
          }
        }
        return list;
      }
      case Tok::End:
        throw SyntaxError{t.col, "unexpected end of the expression",
                          "expected a number, a name, `(` or `[`"};
      default:
        throw SyntaxError{t.col, "unexpected " + describe(t),
                          "expected a number, a name, `(` or `[`"};
    }
  }

  std::vector<Token> t_;
  std::size_t pos_ = 0;
  int depth_ = 0;
  int max_depth_;
};

}  // namespace

std::unique_ptr<Ast> parse_expression(std::string_view text, int max_depth) {
  Parser parser(tokenize(text), max_depth);
  return parser.parse();
}

}  // namespace narrate::dialect
