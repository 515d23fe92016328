// The syntax UR's client libraries' control programs use (docs/URSCRIPT.md, "Syntax the drivers
// use"): each construct once parsed (its tokens or tree) and once evaluated.

#include "sim/urscript/urscript_lexer.hpp"
#include "sim/urscript/urscript_parser.hpp"
#include "urscript_test_host.hpp"

#include <gtest/gtest.h>

namespace urteleop::sim {
namespace {

using test::RecordingHost;
using urscript::ExprKind;
using urscript::StmtKind;
using urscript::TokenKind;

std::vector<std::string> syntax_printed(std::string_view text) {
  Program program = test::compile_or_fail(text);
  RecordingHost host;
  host.run(program);
  EXPECT_EQ(program.status(), StepStatus::finished)
      << (program.error() ? std::string(program.error()->message()) : std::string("still running"));
  return host.messages;
}

ScriptError syntax_runtime_error(std::string_view text) {
  Program program = test::compile_or_fail(text);
  RecordingHost host;
  host.run(program);
  EXPECT_EQ(program.status(), StepStatus::failed);
  return program.error() != nullptr ? *program.error() : ScriptError{};
}

int newlines(std::string_view text) {
  int n = 0;
  for (const auto& token : urscript::tokenize(text)) n += token.kind == TokenKind::newline ? 1 : 0;
  return n;
}

TEST(UrscriptDriverSyntax, ParsesContinuationAfterABinaryOperatorAndAfterAssign) {
  EXPECT_EQ(newlines("ok = a or\n  b\n"), 1);
  EXPECT_EQ(newlines("x = 1 +\n 2 *\n 3\n"), 1);
  EXPECT_EQ(newlines("x = # the value follows\n  5\n"), 1);
  EXPECT_EQ(newlines("x = 1\ny = 2\n"), 2);  // an ordinary line end still ends the statement
  const urscript::Block tree = urscript::parse_script("ok = a or\n  b and\n  not\n  c\n");
  ASSERT_EQ(tree.size(), 1u);
  EXPECT_EQ(tree[0].kind, StmtKind::assign);
  EXPECT_EQ(tree[0].exprs[0].kind, ExprKind::logical);
  EXPECT_EQ(tree[0].exprs[0].op, TokenKind::kw_or);
}

TEST(UrscriptDriverSyntax, EvaluatesContinuedExpressions) {
  EXPECT_EQ(syntax_printed("a = False\nb = True\nok = a or\n  b\ntextmsg(ok)\n"), std::vector<std::string>{"True"});
  EXPECT_EQ(syntax_printed("x = # comment after the '='\n  2 *\n  3\ntextmsg(x)\n"), std::vector<std::string>{"6"});
}

TEST(UrscriptDriverSyntax, ParsesSeveralStatementsOnOneLine) {
  const urscript::Block tree = urscript::parse_script("a = 1 b = 2 textmsg(a) if a == 1: c = 3 end\n");
  ASSERT_EQ(tree.size(), 4u);
  EXPECT_EQ(tree[0].kind, StmtKind::assign);
  EXPECT_EQ(tree[1].kind, StmtKind::assign);
  EXPECT_EQ(tree[2].kind, StmtKind::expression);
  EXPECT_EQ(tree[3].kind, StmtKind::if_chain);
}

TEST(UrscriptDriverSyntax, EvaluatesSeveralStatementsOnOneLine) {
  EXPECT_EQ(syntax_printed("a = 1 b = a + 1 textmsg(a, b)\n"), std::vector<std::string>{"12"});
  EXPECT_EQ(syntax_printed("def prog():\n  x = 2 y = 3 global z = x * y\n  textmsg(z)\nend\n"),
            std::vector<std::string>{"6"});
}

TEST(UrscriptDriverSyntax, ParsesAVariableNamedP) {
  const urscript::Block tree = urscript::parse_script("p = [1, 2, 3]\np[0] = p[0] * 2\n");
  ASSERT_EQ(tree.size(), 2u);
  EXPECT_EQ(tree[1].kind, StmtKind::assign_index);
  EXPECT_EQ(tree[1].name, "p");
  // `p[0]` on the right is a pose-or-index the compiler resolves against the scope.
  const urscript::Expr& product = tree[1].exprs[1];
  ASSERT_EQ(product.kind, ExprKind::binary);
  EXPECT_EQ(product.items[0].kind, ExprKind::pose);
  EXPECT_TRUE(product.items[0].maybe_index);
}

TEST(UrscriptDriverSyntax, EvaluatesAVariableNamedP) {
  EXPECT_EQ(syntax_printed("p = [1.5, 2, 3]\np[0] = p[0] * 2\ntextmsg(p)\n"), std::vector<std::string>{"[3, 2, 3]"});
  // In a function with a parameter p.
  EXPECT_EQ(syntax_printed("def scale(p, k):\n  p[1] = p[1] * k\n  return p\nend\ntextmsg(scale([1, 2], 5))\n"),
            std::vector<std::string>{"[1, 10]"});
  // Without a variable p in scope, p[ with six numbers is a pose literal.
  EXPECT_EQ(syntax_printed("textmsg(p[0.1, 0, 0, 0, 0, 0])\n"), std::vector<std::string>{"p[0.1, 0, 0, 0, 0, 0]"});
  // With one, a six-item p[...] is still a pose.
  EXPECT_EQ(syntax_printed("p = [1]\nx = p[1, 2, 3, 4, 5, 6]\ntextmsg(x[5], p[0])\n"), std::vector<std::string>{"61"});
  const CompileResult no_p = compile_script("x = p[0]\n");
  ASSERT_FALSE(no_p.ok());
  EXPECT_EQ(no_p.error.message(), "a pose has 6 values (x, y, z, rx, ry, rz), this one has 1");
}

TEST(UrscriptDriverSyntax, ParsesALocalShadowingABuiltin) {
  const urscript::Block tree = urscript::parse_script("def f():\n  local length = 3\n  return length\nend\n");
  ASSERT_EQ(tree.size(), 1u);
  const urscript::Stmt& local = tree[0].blocks[0][0];
  EXPECT_EQ(local.kind, StmtKind::assign);
  EXPECT_EQ(local.qualifier, urscript::Qualifier::local);
  EXPECT_EQ(local.name, "length");
  EXPECT_TRUE(compile_script("def f():\n  local length = 3\n  return length\nend\n").ok());
}

TEST(UrscriptDriverSyntax, EvaluatesALocalShadowingABuiltin) {
  // The variable is read as a variable; a call of the same name still reaches the built-in.
  EXPECT_EQ(syntax_printed("def f():\n  local length = 3\n  return length + length([1, 2])\nend\ntextmsg(f())\n"),
            std::vector<std::string>{"5"});
  EXPECT_EQ(syntax_printed("sqrt = 9\ntextmsg(sqrt(sqrt))\n"), std::vector<std::string>{"3"});
}

TEST(UrscriptDriverSyntax, ParsesListArithmetic) {
  const urscript::Block tree = urscript::parse_script("q = q + qd * t\n");
  ASSERT_EQ(tree.size(), 1u);
  const urscript::Expr& sum = tree[0].exprs[0];
  ASSERT_EQ(sum.kind, ExprKind::binary);
  EXPECT_EQ(sum.op, TokenKind::plus);
  EXPECT_EQ(sum.items[1].op, TokenKind::star);
}

TEST(UrscriptDriverSyntax, EvaluatesElementWiseListArithmetic) {
  EXPECT_EQ(syntax_printed("textmsg([1, 2, 3] + [10, 20, 30])\n"), std::vector<std::string>{"[11, 22, 33]"});
  EXPECT_EQ(syntax_printed("textmsg([1, 2] - [0.5, 4])\n"), std::vector<std::string>{"[0.5, -2]"});
  EXPECT_EQ(syntax_printed("textmsg([1, 2.5] * 2)\n"), std::vector<std::string>{"[2, 5]"});
  EXPECT_EQ(syntax_printed("textmsg(2 * [1, 2.5])\n"), std::vector<std::string>{"[2, 5]"});
  EXPECT_EQ(syntax_printed("textmsg([1, 3] / 2)\n"), std::vector<std::string>{"[0.5, 1.5]"});
  EXPECT_EQ(syntax_printed("q = [0, 0, 0, 0, 0, 1]\nqd = [1, 0, 0, 0, 0, 2]\ntextmsg(q + qd * 0.002)\n"),
            std::vector<std::string>{"[0.002, 0, 0, 0, 0, 1.004]"});
  EXPECT_EQ(syntax_printed("textmsg(p[1, 0, 0, 0, 0, 0] * 2)\n"), std::vector<std::string>{"p[2, 0, 0, 0, 0, 0]"});

  ScriptError e = syntax_runtime_error("x = [1, 2, 3] + [1, 2]\n");
  EXPECT_EQ(e.message(), "operator '+' on a list of 3 and a list of 2: the lengths differ");
  EXPECT_EQ(syntax_runtime_error("x = 2 / [1, 2]\n").message(), "operator '/' is not defined for int and list");
  EXPECT_EQ(syntax_runtime_error("x = [1, 2] + 1\n").message(), "operator '+' is not defined for list and int");
  EXPECT_EQ(syntax_runtime_error("x = [1, 2] / 0\n").message(), "division by zero");
  EXPECT_EQ(syntax_runtime_error("x = [True] * 2\n").message(), "operator '*' on a list that holds bools");
  EXPECT_EQ(syntax_runtime_error("x = [2147483647] + [1]\n").message(), "integer overflow (URScript ints are 32-bit)");
}

}  // namespace
}  // namespace urteleop::sim
