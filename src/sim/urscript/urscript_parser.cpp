#include "sim/urscript/urscript_parser.hpp"

#include <string>

namespace urteleop::sim::urscript {
namespace {

/// Brackets, blocks and operators nested deeper than this are a compile error. Programs people
/// and Polyscope write nest a few levels, a few tens at most, so 100 refuses nothing real. It
/// bounds the recursion of the parser, the compiler's walk and the tree's destructor: a
/// bracket level is the deepest kind, about 3.6 KiB of stack in the release build (measured:
/// 360 KiB at 100 levels), so 100 stays near 1 MiB even with AddressSanitizer's larger frames,
/// inside the smallest thread stack a compile may run on (2 MiB). 500 needed 1.7 MiB without
/// sanitizers. Each operator of a chain such as 1+2+3 counts as one level, since the chain
/// becomes a tree that deep.
constexpr int kMaxNesting = 100;

std::string too_deep() {
  return "script nested too deeply: more than " + std::to_string(kMaxNesting) +
         " levels of brackets, blocks or chained operators";
}

class Parser {
 public:
  explicit Parser(std::vector<Token> tokens) : tokens_(std::move(tokens)) {}

  Block script() {
    Block top;
    skip_newlines();
    while (!at(TokenKind::end_of_input)) {
      if (at(TokenKind::kw_end) || at(TokenKind::kw_elif) || at(TokenKind::kw_else)) {
        throw CompileError(peek().pos,
                           std::string(describe(peek().kind)) + " without a matching 'def', 'if' or 'while'");
      }
      top.push_back(statement());
      skip_newlines();
    }
    return top;
  }

 private:
  // --- token access
  const Token& peek() const { return tokens_[index_]; }
  const Token& peek_next() const { return tokens_[index_ + 1 < tokens_.size() ? index_ + 1 : index_]; }
  bool at(TokenKind kind) const { return peek().kind == kind; }
  const Token& take() {
    const Token& token = tokens_[index_];
    if (index_ + 1 < tokens_.size()) ++index_;
    return token;
  }
  bool accept(TokenKind kind) {
    if (!at(kind)) return false;
    take();
    return true;
  }
  const Token& expect(TokenKind kind, std::string_view context) {
    if (!at(kind)) {
      throw CompileError(peek().pos, "expected " + std::string(describe(kind)) + " " + std::string(context) +
                                         ", found " + std::string(describe(peek().kind)));
    }
    return take();
  }
  void skip_newlines() {
    while (at(TokenKind::newline)) take();
  }

  struct DepthGuard {
    explicit DepthGuard(Parser& guarded, SourcePos pos) : parser(guarded) {
      if (++parser.depth_ > kMaxNesting) throw CompileError(pos, too_deep());
    }
    ~DepthGuard() { --parser.depth_; }
    DepthGuard(const DepthGuard&) = delete;
    DepthGuard& operator=(const DepthGuard&) = delete;
    Parser& parser;
  };

  /// Tokens that begin a statement which may share a line with the one before (the drivers'
  /// templates put `a = 1 b = 2` side by side).
  static bool starts_statement(TokenKind kind) {
    switch (kind) {
      case TokenKind::identifier:
      case TokenKind::kw_if:
      case TokenKind::kw_while:
      case TokenKind::kw_return:
      case TokenKind::kw_global:
      case TokenKind::kw_local:
      case TokenKind::kw_break:
      case TokenKind::kw_continue:
      case TokenKind::kw_halt:
      case TokenKind::kw_run:
      case TokenKind::kw_join:
      case TokenKind::kw_kill:
      case TokenKind::kw_enter_critical:
      case TokenKind::kw_exit_critical:
        return true;
      default:
        return false;
    }
  }

  /// A simple statement ends at a newline or the end of the script; `end`, `elif` and `else`
  /// may follow on the same line (`if ok: f() end`), and so may another statement.
  void end_of_statement() {
    if (at(TokenKind::newline)) {
      take();
      return;
    }
    if (at(TokenKind::end_of_input) || at(TokenKind::kw_end) || at(TokenKind::kw_elif) || at(TokenKind::kw_else) ||
        starts_statement(peek().kind)) {
      return;
    }
    throw CompileError(peek().pos, "expected end of line, found " + std::string(describe(peek().kind)));
  }

  // --- statements
  Stmt statement() {
    DepthGuard guard(*this, peek().pos);
    switch (peek().kind) {
      case TokenKind::kw_def:
      case TokenKind::kw_sec:
        return def();
      case TokenKind::kw_thread:
        return thread_def();
      case TokenKind::kw_if:
        return if_chain();
      case TokenKind::kw_while:
        return while_loop();
      case TokenKind::kw_join:
      case TokenKind::kw_kill: {
        Stmt stmt{};
        stmt.kind = at(TokenKind::kw_join) ? StmtKind::join_thread : StmtKind::kill_thread;
        stmt.pos = take().pos;
        stmt.exprs.push_back(expression());
        end_of_statement();
        return stmt;
      }
      case TokenKind::kw_enter_critical:
      case TokenKind::kw_exit_critical: {
        Stmt stmt{};
        stmt.kind = at(TokenKind::kw_enter_critical) ? StmtKind::enter_critical : StmtKind::exit_critical;
        stmt.pos = take().pos;
        end_of_statement();
        return stmt;
      }
      case TokenKind::kw_return: {
        Stmt stmt{};
        stmt.kind = StmtKind::return_value;
        stmt.pos = take().pos;
        if (!at(TokenKind::newline) && !at(TokenKind::end_of_input) && !at(TokenKind::kw_end) &&
            !at(TokenKind::kw_elif) && !at(TokenKind::kw_else)) {
          stmt.exprs.push_back(expression());
        }
        end_of_statement();
        return stmt;
      }
      case TokenKind::kw_break:
      case TokenKind::kw_continue:
      case TokenKind::kw_halt: {
        Stmt stmt{};
        stmt.kind = at(TokenKind::kw_break)      ? StmtKind::break_loop
                    : at(TokenKind::kw_continue) ? StmtKind::continue_loop
                                                 : StmtKind::halt;
        stmt.pos = take().pos;
        end_of_statement();
        return stmt;
      }
      case TokenKind::kw_global:
      case TokenKind::kw_local: {
        const Qualifier qualifier = at(TokenKind::kw_global) ? Qualifier::global : Qualifier::local;
        const SourcePos pos = take().pos;
        const Token& name = expect(TokenKind::identifier, "after the qualifier");
        expect(TokenKind::assign, "(a declared variable needs a value)");
        Stmt stmt{};
        stmt.kind = StmtKind::assign;
        stmt.pos = pos;
        stmt.qualifier = qualifier;
        stmt.name = name.text;
        stmt.name_pos = name.pos;
        stmt.exprs.push_back(expression());
        end_of_statement();
        return stmt;
      }
      default:
        return simple_statement();
    }
  }

  Stmt simple_statement() {
    const SourcePos pos = peek().pos;
    Expr target = expression();
    if (!accept(TokenKind::assign)) {
      Stmt stmt{};
      stmt.kind = StmtKind::expression;
      stmt.pos = pos;
      stmt.exprs.push_back(std::move(target));
      end_of_statement();
      return stmt;
    }
    Stmt stmt{};
    stmt.pos = pos;
    if (target.kind == ExprKind::variable) {
      stmt.kind = StmtKind::assign;
      stmt.name = target.text;
      stmt.name_pos = target.pos;
    } else if (target.kind == ExprKind::pose && target.maybe_index && target.items.size() == 1) {
      // `p[i] = v`: an element of a variable named p (a pose literal cannot be assigned to).
      stmt.kind = StmtKind::assign_index;
      stmt.name = "p";
      stmt.name_pos = target.pos;
      stmt.exprs.push_back(std::move(target.items[0]));
    } else if (target.kind == ExprKind::index && target.items[0].kind == ExprKind::variable) {
      stmt.kind = StmtKind::assign_index;
      stmt.name = target.items[0].text;
      stmt.name_pos = target.items[0].pos;
      stmt.exprs.push_back(std::move(target.items[1]));
    } else {
      throw CompileError(target.pos, "cannot assign to this expression (only to a variable or an element of one)");
    }
    stmt.exprs.push_back(expression());
    end_of_statement();
    return stmt;
  }

  /// Statements up to (not including) one of the block's closing keywords.
  Block block() {
    Block body;
    skip_newlines();
    while (!at(TokenKind::kw_end) && !at(TokenKind::kw_elif) && !at(TokenKind::kw_else)) {
      if (at(TokenKind::end_of_input)) return body;  // the caller reports the missing 'end'
      body.push_back(statement());
      skip_newlines();
    }
    return body;
  }

  void expect_end(const char* what, SourcePos opened) {
    if (at(TokenKind::end_of_input)) {
      throw CompileError(peek().pos,
                         std::string("missing 'end' for the ") + what + " at line " + std::to_string(opened.line));
    }
    if (!at(TokenKind::kw_end)) {
      throw CompileError(peek().pos, "expected 'end' to close the " + std::string(what) + ", found " +
                                         std::string(describe(peek().kind)));
    }
    take();
  }

  void colon(const char* after) {
    expect(TokenKind::colon, after);
    accept(TokenKind::newline);
  }

  Stmt thread_def() {
    Stmt stmt{};
    stmt.kind = StmtKind::thread_def;
    stmt.pos = take().pos;
    const Token& name = expect(TokenKind::identifier, "after 'thread'");
    stmt.name = name.text;
    stmt.name_pos = name.pos;
    expect(TokenKind::lparen, "after the thread name");
    if (!at(TokenKind::rparen)) throw CompileError(peek().pos, "a thread takes no parameters");
    take();
    colon("after the thread's '()'");
    stmt.blocks.push_back(block());
    stmt.end_pos = peek().pos;
    expect_end("thread", stmt.pos);
    end_of_statement();
    return stmt;
  }

  Stmt def() {
    Stmt stmt{};
    stmt.kind = StmtKind::def;
    stmt.secondary = at(TokenKind::kw_sec);
    stmt.pos = take().pos;
    const Token& name = expect(TokenKind::identifier, stmt.secondary ? "after 'sec'" : "after 'def'");
    stmt.name = name.text;
    stmt.name_pos = name.pos;
    expect(TokenKind::lparen, "after the function name");
    bool seen_default = false;
    if (!at(TokenKind::rparen)) {
      do {
        const Token& param_name = expect(TokenKind::identifier, "as a parameter name");
        Param param{param_name.text, param_name.pos, std::nullopt};
        for (const Param& earlier : stmt.params) {
          if (earlier.name == param.name) {
            throw CompileError(param.pos, "parameter '" + std::string(param.name) + "' appears twice");
          }
        }
        if (accept(TokenKind::assign)) {
          param.default_value = expression();
          seen_default = true;
        } else if (seen_default) {
          throw CompileError(
              param.pos, "parameter '" + std::string(param.name) + "' without a default follows one with a default");
        }
        stmt.params.push_back(std::move(param));
      } while (accept(TokenKind::comma));
    }
    expect(TokenKind::rparen, "to close the parameter list");
    colon("after the function's parameter list");
    stmt.blocks.push_back(block());
    stmt.end_pos = peek().pos;
    expect_end("def", stmt.pos);
    end_of_statement();
    return stmt;
  }

  Stmt if_chain() {
    Stmt stmt{};
    stmt.kind = StmtKind::if_chain;
    stmt.pos = take().pos;
    stmt.exprs.push_back(expression());
    colon("after the 'if' condition");
    stmt.blocks.push_back(block());
    while (at(TokenKind::kw_elif)) {
      take();
      stmt.exprs.push_back(expression());
      colon("after the 'elif' condition");
      stmt.blocks.push_back(block());
    }
    if (accept(TokenKind::kw_else)) {
      colon("after 'else'");
      stmt.blocks.push_back(block());
      if (at(TokenKind::kw_elif) || at(TokenKind::kw_else)) {
        throw CompileError(peek().pos, std::string(describe(peek().kind)) + " after 'else'");
      }
    }
    expect_end("if", stmt.pos);
    end_of_statement();
    return stmt;
  }

  Stmt while_loop() {
    Stmt stmt{};
    stmt.kind = StmtKind::while_loop;
    stmt.pos = take().pos;
    stmt.exprs.push_back(expression());
    colon("after the 'while' condition");
    stmt.blocks.push_back(block());
    if (at(TokenKind::kw_elif) || at(TokenKind::kw_else)) {
      throw CompileError(peek().pos, std::string(describe(peek().kind)) + " inside 'while' without an 'if'");
    }
    expect_end("while", stmt.pos);
    end_of_statement();
    return stmt;
  }

  // --- expressions, lowest precedence first
  Expr expression() {
    DepthGuard guard(*this, peek().pos);
    return or_expression();
  }

  Expr logical(TokenKind op, Expr left, Expr right, SourcePos pos) {
    Expr e{};
    e.kind = ExprKind::logical;
    e.op = op;
    e.pos = pos;
    e.items.push_back(std::move(left));
    e.items.push_back(std::move(right));
    return e;
  }

  Expr binary(TokenKind op, Expr left, Expr right, SourcePos pos) {
    Expr e = logical(op, std::move(left), std::move(right), pos);
    e.kind = ExprKind::binary;
    return e;
  }

  Expr or_expression() {
    Expr left = and_expression();
    const int depth_before = depth_;
    while (at(TokenKind::kw_or)) {
      const SourcePos pos = take().pos;
      if (++depth_ > kMaxNesting) throw CompileError(pos, too_deep());
      left = logical(TokenKind::kw_or, std::move(left), and_expression(), pos);
    }
    depth_ = depth_before;
    return left;
  }

  Expr and_expression() {
    Expr left = not_expression();
    const int depth_before = depth_;
    while (at(TokenKind::kw_and)) {
      const SourcePos pos = take().pos;
      if (++depth_ > kMaxNesting) throw CompileError(pos, too_deep());
      left = logical(TokenKind::kw_and, std::move(left), not_expression(), pos);
    }
    depth_ = depth_before;
    return left;
  }

  Expr not_expression() {
    if (!at(TokenKind::kw_not)) return comparison();
    DepthGuard guard(*this, peek().pos);
    Expr e{};
    e.kind = ExprKind::unary;
    e.op = TokenKind::kw_not;
    e.pos = take().pos;
    e.items.push_back(not_expression());
    return e;
  }

  static bool is_comparison(TokenKind kind) {
    return kind == TokenKind::equal || kind == TokenKind::not_equal || kind == TokenKind::less ||
           kind == TokenKind::less_equal || kind == TokenKind::greater || kind == TokenKind::greater_equal;
  }
  static bool is_additive(TokenKind kind) { return kind == TokenKind::plus || kind == TokenKind::minus; }
  static bool is_multiplicative(TokenKind kind) {
    return kind == TokenKind::star || kind == TokenKind::slash || kind == TokenKind::percent;
  }

  /// One left-associative precedence level: operand {op operand}.
  Expr binary_level(bool (*is_op)(TokenKind), Expr (Parser::*operand)()) {
    Expr left = (this->*operand)();
    const int depth_before = depth_;
    while (is_op(peek().kind)) {
      const Token& op = take();
      if (++depth_ > kMaxNesting) throw CompileError(op.pos, too_deep());
      left = binary(op.kind, std::move(left), (this->*operand)(), op.pos);
    }
    depth_ = depth_before;
    return left;
  }

  Expr comparison() { return binary_level(is_comparison, &Parser::additive); }
  Expr additive() { return binary_level(is_additive, &Parser::term); }
  Expr term() { return binary_level(is_multiplicative, &Parser::unary); }

  Expr unary() {
    if (!at(TokenKind::minus) && !at(TokenKind::plus)) return postfix();
    DepthGuard guard(*this, peek().pos);
    const Token& op = take();
    Expr operand = unary();
    if (op.kind == TokenKind::plus) return operand;
    // Fold the sign into a literal so that p[-0.1, ...] and defaults like a=-1 are constants.
    if (operand.kind == ExprKind::integer) {
      operand.integer = -operand.integer;
      operand.pos = op.pos;
      return operand;
    }
    if (operand.kind == ExprKind::floating) {
      operand.number = -operand.number;
      operand.pos = op.pos;
      return operand;
    }
    Expr e{};
    e.kind = ExprKind::unary;
    e.op = TokenKind::minus;
    e.pos = op.pos;
    e.items.push_back(std::move(operand));
    return e;
  }

  Expr postfix() {
    Expr e = primary();
    while (true) {
      if (at(TokenKind::lparen)) {
        if (e.kind != ExprKind::variable) {
          throw CompileError(peek().pos, "only a named function can be called");
        }
        e = call(e);
      } else if (at(TokenKind::lbracket)) {
        const SourcePos pos = take().pos;
        Expr index{};
        index.kind = ExprKind::index;
        index.pos = pos;
        index.items.push_back(std::move(e));
        index.items.push_back(expression());
        expect(TokenKind::rbracket, "to close the index");
        e = std::move(index);
      } else {
        return e;
      }
    }
  }

  Expr call(const Expr& callee) {
    Expr e{};
    e.kind = ExprKind::call;
    e.pos = callee.pos;
    e.text = callee.text;
    take();  // (
    bool seen_keyword = false;
    if (!at(TokenKind::rparen)) {
      do {
        std::string_view keyword{};
        if (at(TokenKind::identifier) && peek_next().kind == TokenKind::assign) {
          const Token& name = take();
          keyword = name.text;
          take();  // =
          for (const std::string_view earlier : e.keywords) {
            if (earlier == keyword) {
              throw CompileError(name.pos, "keyword argument '" + std::string(keyword) + "' given twice");
            }
          }
          seen_keyword = true;
        } else if (seen_keyword) {
          throw CompileError(peek().pos, "positional argument after a keyword argument");
        }
        e.items.push_back(expression());
        e.keywords.push_back(keyword);
      } while (accept(TokenKind::comma));
    }
    expect(TokenKind::rparen, "to close the argument list");
    return e;
  }

  Expr primary() {
    const Token& token = peek();
    Expr e{};
    e.pos = token.pos;
    switch (token.kind) {
      case TokenKind::integer:
        e.kind = ExprKind::integer;
        e.integer = take().integer;
        return e;
      case TokenKind::floating:
        e.kind = ExprKind::floating;
        e.number = take().number;
        return e;
      case TokenKind::kw_true:
      case TokenKind::kw_false:
        e.kind = ExprKind::boolean;
        e.boolean = take().kind == TokenKind::kw_true;
        return e;
      case TokenKind::string:
        e.kind = ExprKind::string;
        e.text = take().text;
        return e;
      case TokenKind::identifier: {
        const Token& name = take();
        // `p[` written together is a pose literal, as in every UR program.
        // A variable named p may be indexed the same way: the compiler tells the two apart.
        if (name.text == "p" && at(TokenKind::lbracket) && peek().pos.line == name.pos.line &&
            peek().pos.column == name.pos.column + 1) {
          e = list_literal(ExprKind::pose);
          e.pos = name.pos;
          e.maybe_index = true;
          return e;
        }
        e.kind = ExprKind::variable;
        e.text = name.text;
        return e;
      }
      case TokenKind::lparen: {
        take();
        Expr inner = expression();
        expect(TokenKind::rparen, "to close the parenthesis");
        return inner;
      }
      case TokenKind::lbracket:
        return list_literal(ExprKind::list);
      case TokenKind::kw_run: {
        take();
        const Token& name = expect(TokenKind::identifier, "after 'run' (the thread to start)");
        expect(TokenKind::lparen, "after the thread name");
        expect(TokenKind::rparen, "(a thread takes no arguments)");
        e.kind = ExprKind::run_thread;
        e.text = name.text;
        return e;
      }
      default:
        throw CompileError(token.pos, "expected an expression, found " + std::string(describe(token.kind)));
    }
  }

  Expr list_literal(ExprKind kind) {
    Expr e{};
    e.kind = kind;
    e.pos = take().pos;  // [
    if (!at(TokenKind::rbracket)) {
      do {
        e.items.push_back(expression());
      } while (accept(TokenKind::comma));
    }
    expect(TokenKind::rbracket, kind == ExprKind::pose ? "to close the pose" : "to close the list");
    return e;
  }

  std::vector<Token> tokens_;
  std::size_t index_{0};
  int depth_{0};
};

}  // namespace

Block parse_script(std::string_view text) { return Parser(tokenize(text)).script(); }

}  // namespace urteleop::sim::urscript
