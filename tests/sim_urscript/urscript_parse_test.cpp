// Lexer, parser and compile-time checks of the URScript interpreter.

#include "sim/urscript/urscript_lexer.hpp"
#include "sim/urscript/urscript_parser.hpp"
#include "urteleop/sim/urscript/urscript.hpp"

#include <gtest/gtest.h>

#include <string>

namespace urteleop::sim {
namespace {

using urscript::CompileError;
using urscript::TokenKind;

std::vector<TokenKind> kinds(std::string_view text) {
  std::vector<TokenKind> out;
  for (const auto& token : urscript::tokenize(text)) out.push_back(token.kind);
  return out;
}

/// The compile error of a script that must not compile.
ScriptError compile_error(std::string_view text) {
  const CompileResult result = compile_script(text);
  EXPECT_FALSE(result.ok()) << "compiled: " << text;
  return result.error;
}

TEST(UrscriptLexer, TokensCarryLineAndColumn) {
  const auto tokens = urscript::tokenize("x = 1.5e-3 # comment\n  if x >= 2:\n");
  ASSERT_EQ(tokens.size(), 11u);
  EXPECT_EQ(tokens[0].kind, TokenKind::identifier);
  EXPECT_EQ(tokens[0].text, "x");
  EXPECT_EQ(tokens[2].kind, TokenKind::floating);
  EXPECT_DOUBLE_EQ(tokens[2].number, 1.5e-3);
  EXPECT_EQ(tokens[2].pos.column, 5);
  EXPECT_EQ(tokens[3].kind, TokenKind::newline);
  EXPECT_EQ(tokens[4].kind, TokenKind::kw_if);
  EXPECT_EQ(tokens[4].pos.line, 2);
  EXPECT_EQ(tokens[4].pos.column, 3);
  EXPECT_EQ(tokens[6].kind, TokenKind::greater_equal);
  EXPECT_EQ(tokens[7].kind, TokenKind::integer);
  EXPECT_EQ(tokens[7].integer, 2);
  EXPECT_EQ(tokens[8].kind, TokenKind::colon);
  EXPECT_EQ(tokens[9].kind, TokenKind::newline);
  EXPECT_EQ(tokens[10].kind, TokenKind::end_of_input);
}

TEST(UrscriptLexer, NumbersAreIntOrFloatAsWritten) {
  EXPECT_EQ(kinds("1")[0], TokenKind::integer);
  EXPECT_EQ(kinds("1.")[0], TokenKind::floating);
  EXPECT_EQ(kinds(".5")[0], TokenKind::floating);
  EXPECT_EQ(kinds("2e3")[0], TokenKind::floating);
  EXPECT_EQ(kinds("2E+3")[0], TokenKind::floating);
  EXPECT_EQ(urscript::tokenize("2147483647")[0].integer, 2147483647);
  EXPECT_THROW(urscript::tokenize("2147483648"), CompileError);
  EXPECT_THROW(urscript::tokenize("1e"), CompileError);
  EXPECT_THROW(urscript::tokenize("12abc"), CompileError);
  EXPECT_THROW(urscript::tokenize("1.2.3"), CompileError);
}

TEST(UrscriptLexer, KeywordsBooleansStringsAndBrackets) {
  EXPECT_EQ(kinds("True False and or not elif"),
            (std::vector{TokenKind::kw_true, TokenKind::kw_false, TokenKind::kw_and, TokenKind::kw_or,
                         TokenKind::kw_not, TokenKind::kw_elif, TokenKind::end_of_input}));
  // A newline inside brackets does not end the statement.
  EXPECT_EQ(kinds("f(1,\n 2)\n"),
            (std::vector{TokenKind::identifier, TokenKind::lparen, TokenKind::integer, TokenKind::comma,
                         TokenKind::integer, TokenKind::rparen, TokenKind::newline, TokenKind::end_of_input}));
  const auto tokens = urscript::tokenize(R"("a \"b\"\n" 'c')");
  EXPECT_EQ(urscript::unescape(tokens[0].text), "a \"b\"\n");
  EXPECT_EQ(tokens[1].text, "c");
}

TEST(UrscriptLexer, ErrorsNameWhatAndWhere) {
  try {
    urscript::tokenize("x = 1\ny = \"open\n");
    FAIL();
  } catch (const CompileError& e) {
    EXPECT_EQ(e.pos().line, 2);
    EXPECT_EQ(e.pos().column, 5);
    EXPECT_STREQ(e.what(), "unterminated string");
  }
  try {
    urscript::tokenize("x = 1 $ 2");
    FAIL();
  } catch (const CompileError& e) {
    EXPECT_EQ(e.pos().column, 7);
    EXPECT_STREQ(e.what(), "unexpected character '$'");
  }
  try {
    urscript::tokenize("x = \x01");
    FAIL();
  } catch (const CompileError& e) {
    EXPECT_STREQ(e.what(), "unexpected character byte 0x01");
  }
  EXPECT_THROW(urscript::tokenize("f(1, 2"), CompileError);
  EXPECT_THROW(urscript::tokenize("f(1))"), CompileError);
}

TEST(UrscriptParser, ProgramWithEveryStatementKind) {
  const urscript::Block script = urscript::parse_script(
      "def prog():\n"
      "  global g = 1\n"
      "  local l = [1, 2]\n"
      "  l[0] = 3\n"
      "  if g > 0:\n"
      "    textmsg(\"pos\")\n"
      "  elif g < 0:\n"
      "    textmsg(\"neg\")\n"
      "  else:\n"
      "    halt\n"
      "  end\n"
      "  while g < 3:\n"
      "    g = g + 1\n"
      "  end\n"
      "  def helper(a, b=2):\n"
      "    return a + b\n"
      "  end\n"
      "  movel(p[0.1, 0.2, 0.3, 0, 3.14, 0], a=1.2, v=0.25)\n"
      "end\n");
  ASSERT_EQ(script.size(), 1u);
  const urscript::Stmt& def = script[0];
  EXPECT_EQ(def.kind, urscript::StmtKind::def);
  EXPECT_EQ(def.name, "prog");
  const urscript::Block& body = def.blocks[0];
  ASSERT_EQ(body.size(), 7u);
  EXPECT_EQ(body[0].qualifier, urscript::Qualifier::global);
  EXPECT_EQ(body[1].qualifier, urscript::Qualifier::local);
  EXPECT_EQ(body[2].kind, urscript::StmtKind::assign_index);
  EXPECT_EQ(body[3].kind, urscript::StmtKind::if_chain);
  EXPECT_EQ(body[3].exprs.size(), 2u);
  EXPECT_EQ(body[3].blocks.size(), 3u);
  EXPECT_EQ(body[4].kind, urscript::StmtKind::while_loop);
  EXPECT_EQ(body[5].kind, urscript::StmtKind::def);
  ASSERT_EQ(body[5].params.size(), 2u);
  EXPECT_TRUE(body[5].params[1].default_value.has_value());
  const urscript::Expr& movel = body[6].exprs[0];
  EXPECT_EQ(movel.kind, urscript::ExprKind::call);
  ASSERT_EQ(movel.items.size(), 3u);
  EXPECT_EQ(movel.items[0].kind, urscript::ExprKind::pose);
  EXPECT_EQ(movel.keywords[1], "a");
  EXPECT_EQ(movel.keywords[2], "v");
}

TEST(UrscriptParser, PrecedenceFollowsArithmeticThenComparisonThenLogic) {
  const urscript::Block script = urscript::parse_script("x = not 1 + 2 * 3 < 4 or True and False\n");
  const urscript::Expr& e = script[0].exprs[0];
  ASSERT_EQ(e.kind, urscript::ExprKind::logical);
  EXPECT_EQ(e.op, TokenKind::kw_or);
  EXPECT_EQ(e.items[0].kind, urscript::ExprKind::unary);  // not (...)
  const urscript::Expr& less = e.items[0].items[0];
  EXPECT_EQ(less.op, TokenKind::less);
  EXPECT_EQ(less.items[0].op, TokenKind::plus);
  EXPECT_EQ(less.items[0].items[1].op, TokenKind::star);
  EXPECT_EQ(e.items[1].op, TokenKind::kw_and);
}

TEST(UrscriptParser, SyntaxErrorsHaveLineColumnAndMessage) {
  ScriptError e = compile_error("def prog():\n  movel(p[0,0,0,0,0,0]\nend\n");
  EXPECT_EQ(e.line, 2);
  EXPECT_EQ(e.column, 8);  // the unclosed '('
  EXPECT_EQ(e.message(), "this bracket is never closed");

  e = compile_error("def prog():\n  if x > 1\n    sync()\n  end\nend\n");
  EXPECT_EQ(e.line, 2);
  EXPECT_EQ(e.column, 11);
  EXPECT_EQ(e.message(), "expected ':' after the 'if' condition, found end of line");

  e = compile_error("def prog():\n  sync()\n");
  EXPECT_EQ(e.line, 3);
  EXPECT_EQ(e.message(), "missing 'end' for the def at line 1");

  e = compile_error("sync()\nend\n");
  EXPECT_EQ(e.line, 2);
  EXPECT_EQ(e.column, 1);

  e = compile_error("f(a=1, 2)\n");
  EXPECT_EQ(e.message(), "positional argument after a keyword argument");

  e = compile_error("x = = 2\n");
  EXPECT_EQ(e.column, 5);
  EXPECT_EQ(e.message(), "expected an expression, found '='");

  e = compile_error("1 = x\n");
  EXPECT_EQ(e.message(), "cannot assign to this expression (only to a variable or an element of one)");

  e = compile_error("thread t(a):\n  sync()\nend\n");
  EXPECT_EQ(e.message(), "a thread takes no parameters");

  // Two statements may share a line (UR's drivers write them so), but an expression may not
  // follow one.
  e = compile_error("x = 1 2\n");
  EXPECT_EQ(e.column, 7);
  EXPECT_EQ(e.message(), "expected end of line, found an integer");
}

TEST(UrscriptParser, DeepNestingIsAnErrorNotAStackOverflow) {
  const std::string too_deep =
      "script nested too deeply: more than 100 levels of brackets, blocks or chained operators";
  const auto parens = [](int n) { return "x = " + std::string(n, '(') + "1" + std::string(n, ')') + "\n"; };
  const ScriptError e = compile_error(parens(1000));
  EXPECT_EQ(e.message(), too_deep);
  EXPECT_EQ(e.line, 1);
  EXPECT_GT(e.column, 1);
  // Far past the limit (a hostile script) the answer is the same error, not a crash.
  EXPECT_EQ(compile_error(parens(200000)).message(), too_deep);
  std::string deep_ifs;
  for (int i = 0; i < 600; ++i) deep_ifs += "if True:\n";
  const ScriptError e2 = compile_error(deep_ifs);
  EXPECT_EQ(e2.message(), too_deep);
  EXPECT_EQ(e2.line, 100);  // the 100th if: one level below the script's own
  // A long operator chain is a deep tree too.
  std::string chain = "x = 1";
  for (int i = 0; i < 1000; ++i) chain += "+1";
  EXPECT_EQ(compile_error(chain + "\n").message(), too_deep);
  // Up to the limit every kind compiles: brackets, blocks and chains 90 deep.
  std::string fine = "x = 1";
  for (int i = 0; i < 90; ++i) fine += " + 1";
  CompileResult ok = compile_script(fine + "\ntextmsg(x)\n");
  EXPECT_TRUE(ok.ok()) << ok.error.message();
  EXPECT_TRUE(compile_script(parens(90)).ok());
  std::string ifs;
  for (int i = 0; i < 90; ++i) ifs += "if True:\n";
  ifs += "x = 1\n";
  for (int i = 0; i < 90; ++i) ifs += "end\n";
  EXPECT_TRUE(compile_script(ifs).ok()) << compile_script(ifs).error.message();
}

TEST(UrscriptCompiler, UnknownFunctionsAreCompileErrors) {
  ScriptError e = compile_error("def prog():\n  speedk([0,0,0,0,0,0], 0.5)\nend\n");
  EXPECT_EQ(e.line, 2);
  EXPECT_EQ(e.column, 3);
  EXPECT_EQ(e.message(), "unknown function 'speedk'");
  // Even in a branch that would never run.
  e = compile_error("if False:\n  set_digital_out(1, True)\nend\n");
  EXPECT_EQ(e.message(), "unknown function 'set_digital_out'");
}

TEST(UrscriptCompiler, ArgumentsAreCheckedAgainstTheSignature) {
  EXPECT_EQ(compile_error("speedl([0,0,0,0,0,0])\n").message(), "'speedl' needs argument 'a'");
  EXPECT_EQ(compile_error("stopl(1, 2, 3)\n").message(), "'stopl' takes at most 2 arguments, got 3");
  EXPECT_EQ(compile_error("movel(p[0,0,0,0,0,0], acc=1)\n").message(), "'movel' has no parameter named 'acc'");
  EXPECT_EQ(compile_error("movel(p[0,0,0,0,0,0], 1, a=1)\n").message(), "argument 'a' of 'movel' is given twice");
  EXPECT_EQ(compile_error("def f(a):\n return a\nend\nx = f()\n").message(), "'f' needs argument 'a'");
  EXPECT_EQ(compile_error("def f(a, b=x):\n return a\nend\nx = 1\n").message(), "a default value must be a constant");
  EXPECT_EQ(compile_error("def f(a=1, b):\n return a\nend\n").message(),
            "parameter 'b' without a default follows one with a default");
}

TEST(UrscriptCompiler, NamesAreResolvedAtCompileTime) {
  ScriptError e = compile_error("def prog():\n  x = y + 1\nend\n");
  EXPECT_EQ(e.line, 2);
  EXPECT_EQ(e.column, 7);
  EXPECT_EQ(e.message(), "unknown variable 'y'");
  EXPECT_EQ(compile_error("x = p[1, 2, 3]\n").message(), "a pose has 6 values (x, y, z, rx, ry, rz), this one has 3");
  EXPECT_EQ(compile_error("break\n").message(), "'break' outside a loop");
  EXPECT_EQ(compile_error("def f():\nend\nf = 1\n").message(), "'f' is a function and cannot be assigned to");
  EXPECT_EQ(compile_error("def sleep():\nend\n").message(), "'sleep' is a built-in function and cannot be redefined");
  EXPECT_EQ(compile_error("def f():\nend\ndef f():\nend\n").message(), "function 'f' is defined twice");
  EXPECT_EQ(compile_error("def prog(a):\nend\n").message(),
            "the program 'prog' is run without arguments and must not take parameters");
  EXPECT_EQ(compile_error("x = sync\n").message(), "'sync' is a function: call it as sync(...)");
  EXPECT_EQ(compile_error("if True:\n  def f():\n  end\nend\n").message(),
            "a def must be at the top level of a program or function, not inside 'if' or 'while'");
}

TEST(UrscriptCompiler, ProgramSelection) {
  CompileResult single = compile_script("def my_prog():\n  sync()\nend\n");
  ASSERT_TRUE(single.ok());
  EXPECT_EQ(single.program->name(), "my_prog");
  CompileResult helper_then_main = compile_script("def helper():\n  sync()\nend\ndef main():\n  helper()\nend\n");
  ASSERT_TRUE(helper_then_main.ok());
  EXPECT_EQ(helper_then_main.program->name(), "main");
  CompileResult main_then_helper = compile_script("def main():\n  helper()\nend\ndef helper():\n  sync()\nend\n");
  ASSERT_TRUE(main_then_helper.ok());
  EXPECT_EQ(main_then_helper.program->name(), "main");
  CompileResult bare = compile_script("sync()\n");
  ASSERT_TRUE(bare.ok());
  EXPECT_EQ(bare.program->name(), "");
}

TEST(UrscriptCompiler, EmptyScriptIsAnEmptyProgram) {
  for (const char* text : {"", "\n\n", "# only a comment\n"}) {
    CompileResult result = compile_script(text);
    ASSERT_TRUE(result.ok()) << text;
  }
}

}  // namespace
}  // namespace urteleop::sim
