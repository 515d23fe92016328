// Evaluation of URScript expressions, control flow, variables and functions.

#include "urscript_test_run.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace urteleop::sim {
namespace {

using test::RecordingHost;

TEST(UrscriptEval, IntAndFloatArithmetic) {
  EXPECT_EQ(test::print1("1 + 2 * 3"), "7");
  EXPECT_EQ(test::print1("(1 + 2) * 3"), "9");
  EXPECT_EQ(test::print1("7 - 10"), "-3");
  EXPECT_EQ(test::print1("-(2 + 3)"), "-5");
  EXPECT_EQ(test::print1("7 % 3"), "1");
  EXPECT_EQ(test::print1("-7 % 3"), "-1");  // sign of the dividend
  EXPECT_EQ(test::print1("1 / 2"), "0.5");  // `/` divides as floats
  EXPECT_EQ(test::print1("6 / 3"), "2");
  EXPECT_EQ(test::print1("1.5 * 2"), "3");
  EXPECT_EQ(test::print1("0.1 + 0.2"), "0.30000000000000004");  // shortest round-trip text
  EXPECT_EQ(test::print1("2.5e-3"), "0.0025");
  EXPECT_EQ(test::print1("7.5 % 2"), "1.5");
  EXPECT_EQ(test::print1("2147483647"), "2147483647");
  EXPECT_EQ(test::print1("-2147483647 - 1"), "-2147483648");
}

TEST(UrscriptEval, ComparisonAndBooleans) {
  EXPECT_EQ(test::print1("1 < 2"), "True");
  EXPECT_EQ(test::print1("2 <= 1.5"), "False");
  EXPECT_EQ(test::print1("1 == 1.0"), "True");
  EXPECT_EQ(test::print1("3 != 3"), "False");
  EXPECT_EQ(test::print1("\"ab\" == \"ab\""), "True");
  EXPECT_EQ(test::print1("[1, 2] == [1, 2]"), "True");
  EXPECT_EQ(test::print1("p[1,2,3,0,0,0] == p[1,2,3,0,0,1]"), "False");
  EXPECT_EQ(test::print1("not True or False"), "False");
  EXPECT_EQ(test::print1("True and not False"), "True");
  EXPECT_EQ(test::print1("1 < 2 and 2 < 3"), "True");
}

TEST(UrscriptEval, AndOrShortCircuit) {
  const auto out = test::printed(
      "def loud(v):\n  textmsg(\"called\")\n  return v\nend\n"
      "a = False and loud(True)\n"
      "b = True or loud(False)\n"
      "c = True and loud(False)\n"
      "textmsg(a, b)\n"
      "textmsg(c)\n");
  EXPECT_EQ(out, (std::vector<std::string>{"called", "FalseTrue", "False"}));
}

TEST(UrscriptEval, ListsPosesAndIndexing) {
  EXPECT_EQ(test::print1("[1, 2.5, True]"), "[1, 2.5, True]");
  EXPECT_EQ(test::print1("p[0.1, 0, -0.2, 0, 3.14, 0]"), "p[0.1, 0, -0.2, 0, 3.14, 0]");
  EXPECT_EQ(test::print1("[4, 5, 6][2]"), "6");
  EXPECT_EQ(test::print1("p[1, 2, 3, 4, 5, 6][0]"), "1");
  EXPECT_EQ(test::printed("q = [0, 0, 0]\nq[1] = 2.5\nq[2] = q[1] * 2\ntextmsg(q)\n"),
            std::vector<std::string>{"[0, 2.5, 5]"});
  EXPECT_EQ(test::printed("x = p[0, 0, 0, 0, 0, 0]\nx[2] = 1\ntextmsg(x)\n"),
            std::vector<std::string>{"p[0, 0, 1, 0, 0, 0]"});
  EXPECT_EQ(test::print1("length([1, 2, 3])"), "3");
  // A list is a value: assigning copies it.
  EXPECT_EQ(test::printed("a = [1, 2]\nb = a\nb[0] = 9\ntextmsg(a, b)\n"), std::vector<std::string>{"[1, 2][9, 2]"});
}

TEST(UrscriptEval, IfElifElseAndWhile) {
  const char* script =
      "def prog():\n"
      "  i = 0\n"
      "  total = 0\n"
      "  while i < 10:\n"
      "    i = i + 1\n"
      "    if i % 2 == 0:\n"
      "      continue\n"
      "    elif i > 7:\n"
      "      break\n"
      "    else:\n"
      "      total = total + i\n"
      "    end\n"
      "  end\n"
      "  textmsg(\"total=\", total)\n"
      "  textmsg(\"i=\", i)\n"
      "end\n";
  EXPECT_EQ(test::printed(script), (std::vector<std::string>{"total=16", "i=9"}));  // 1+3+5+7
  EXPECT_EQ(test::printed("if False:\n textmsg(1)\nelif False:\n textmsg(2)\nelse:\n textmsg(3)\nend\n"),
            std::vector<std::string>{"3"});
  EXPECT_EQ(test::printed("x = 5\nif x > 1: textmsg(\"one line\") end\n"), std::vector<std::string>{"one line"});
}

TEST(UrscriptEval, FunctionsDefaultsKeywordsAndRecursion) {
  const char* script =
      "def prog():\n"
      "  def scaled(x, factor=2, offset=0):\n"
      "    return x * factor + offset\n"
      "  end\n"
      "  def fact(n):\n"
      "    if n <= 1:\n"
      "      return 1\n"
      "    end\n"
      "    return n * fact(n - 1)\n"
      "  end\n"
      "  def fib(n):\n"
      "    if n < 2:\n"
      "      return n\n"
      "    end\n"
      "    return fib(n - 1) + fib(n - 2)\n"
      "  end\n"
      "  textmsg(scaled(3))\n"
      "  textmsg(scaled(3, 10))\n"
      "  textmsg(scaled(3, offset=1))\n"
      "  textmsg(scaled(offset=0.5, x=1, factor=3))\n"
      "  textmsg(fact(10))\n"
      "  textmsg(fib(15))\n"
      "end\n";
  EXPECT_EQ(test::printed(script), (std::vector<std::string>{"6", "30", "7", "3.5", "3628800", "610"}));
}

TEST(UrscriptEval, ScopingFollowsUrscriptRules) {
  // First-level variables of the program are global, even when declared `local`.
  EXPECT_EQ(test::printed("def prog():\n  local a = 0\n  def f():\n    a = 1\n  end\n  f()\n  textmsg(a)\nend\n"),
            std::vector<std::string>{"1"});
  // `local` inside a function masks the global.
  EXPECT_EQ(test::printed("def prog():\n  global a = 0\n  def f():\n    local a = 1\n    return a\n  end\n"
                          "  textmsg(f(), a)\nend\n"),
            std::vector<std::string>{"10"});
  // `global` inside a function creates a global visible to the program.
  EXPECT_EQ(test::printed("def prog():\n  def f():\n    global made = 7\n  end\n  f()\n  textmsg(made)\nend\n"),
            std::vector<std::string>{"7"});
  // A free variable that is not a global is local to its function.
  EXPECT_EQ(test::printed("def prog():\n  def f():\n    tmp = 3\n    return tmp\n  end\n  textmsg(f())\nend\n"),
            std::vector<std::string>{"3"});
  // Each call has its own locals.
  EXPECT_EQ(test::printed("def prog():\n  def down(n):\n    local here = n\n    if n > 0:\n      down(n - 1)\n"
                          "    end\n    textmsg(here)\n  end\n  down(2)\nend\n"),
            (std::vector<std::string>{"0", "1", "2"}));
}

TEST(UrscriptEval, MathFunctions) {
  EXPECT_EQ(test::print1("sqrt(16)"), "4");
  EXPECT_EQ(test::print1("norm(-3)"), "3");
  EXPECT_EQ(test::print1("norm(-2.5)"), "2.5");
  EXPECT_EQ(test::print1("norm([3, 4])"), "5");
  EXPECT_EQ(test::print1("sin(0)"), "0");
  EXPECT_EQ(test::print1("cos(0)"), "1");
  EXPECT_EQ(test::print1("atan2(1, 1) * 4"), "3.141592653589793");
  EXPECT_EQ(test::print1("pow(2, 10)"), "1024");
  EXPECT_EQ(test::print1("floor(2.7)"), "2");
  EXPECT_EQ(test::print1("ceil(2.1)"), "3");
  EXPECT_EQ(test::print1("r2d(d2r(90))"), "90");
}

TEST(UrscriptEval, PoseFunctionsHaveUrscriptSemantics) {
  // pose_add: positions added, rotations composed.
  EXPECT_EQ(test::print1("pose_add(p[.2,.5,.1,1.57,0,0], p[.2,.5,.6,1.57,0,0])"), "p[0.4, 1, 0.7, 3.14, 0, 0]");
  const auto pose_of = [](std::string_view expression) {
    Program program = test::compile_or_fail("x = " + std::string(expression) +
                                            "\ntextmsg(x[0], \" \")\ntextmsg(x[1])\ntextmsg(x[2])\ntextmsg(x[3])\n");
    RecordingHost host;
    host.run(program);
    std::array<double, 4> v{};
    for (std::size_t i = 0; i < 4; ++i) v[i] = std::stod(host.messages.at(i));
    return v;
  };
  // pose_trans: the second pose expressed in the first's frame.
  const auto t = pose_of("pose_trans(p[.2,.5,.1,1.57,0,0], p[.2,.5,.6,1.57,0,0])");
  EXPECT_NEAR(t[0], 0.4, 1e-12);
  EXPECT_NEAR(t[1], 0.5 * std::cos(1.57) - 0.6 * std::sin(1.57) + 0.5, 1e-12);
  EXPECT_NEAR(t[2], 0.5 * std::sin(1.57) + 0.6 * std::cos(1.57) + 0.1, 1e-12);
  EXPECT_NEAR(t[3], 3.14, 1e-12);
  // pose_sub undoes pose_add; pose_trans with pose_inv gives the identity.
  const auto s =
      pose_of("pose_sub(pose_add(p[.1,.2,.3,0.2,-0.4,0.3], p[-.3,.1,.5,1,0.5,-0.2]), p[-.3,.1,.5,1,0.5,-0.2])");
  EXPECT_NEAR(s[0], 0.1, 1e-12);
  EXPECT_NEAR(s[1], 0.2, 1e-12);
  EXPECT_NEAR(s[2], 0.3, 1e-12);
  EXPECT_NEAR(s[3], 0.2, 1e-12);
  const auto i = pose_of("pose_trans(pose_inv(p[.1,.2,.3,0.2,-0.4,0.3]), p[.1,.2,.3,0.2,-0.4,0.3])");
  for (const double v : i) EXPECT_NEAR(v, 0.0, 1e-12);
}

TEST(UrscriptEval, KinematicsRoundTrip) {
  const auto out = test::printed(
      "q = [0.3, -1.1, 1.4, -1.8, -1.4, 0.5]\n"
      "x = get_forward_kin(q)\n"
      "back = get_inverse_kin(x, qnear=q)\n"
      "err = norm([back[0]-q[0], back[1]-q[1], back[2]-q[2], back[3]-q[3], back[4]-q[4], back[5]-q[5]])\n"
      "textmsg(err < 1e-9)\n"
      "textmsg(norm(pose_sub(get_actual_tcp_pose(), get_forward_kin())) < 1e-12)\n"
      "textmsg(get_actual_joint_positions())\n");
  EXPECT_EQ(out, (std::vector<std::string>{"True", "True", "[0.1, -1.2, 1.3, -1.6, -1.5, 0.2]"}));
}

TEST(UrscriptEval, RuntimeErrorsStopTheProgramWithAPlace) {
  ScriptError e = test::runtime_error_of("x = [1, 2, 3]\ntextmsg(x[3])\n");
  EXPECT_EQ(e.line, 2);
  EXPECT_EQ(e.column, 10);
  EXPECT_EQ(e.message(), "index 3 out of range for a list of 3");
  EXPECT_EQ(test::runtime_error_of("x = 1 + True\n").message(), "operator '+' is not defined for int and bool");
  EXPECT_EQ(test::runtime_error_of("x = \"a\" + \"b\"\n").message(),
            "operator '+' is not defined for string and string");
  EXPECT_EQ(test::runtime_error_of("if 1:\n  sync()\nend\n").message(), "a condition must be a bool, not int");
  EXPECT_EQ(test::runtime_error_of("x = 2147483647 + 1\n").message(), "integer overflow (URScript ints are 32-bit)");
  EXPECT_EQ(test::runtime_error_of("x = 1 / 0\n").message(), "division by zero");
  EXPECT_EQ(test::runtime_error_of("x = 1 % 0\n").message(), "integer modulo by zero");
  EXPECT_EQ(test::runtime_error_of("x = [1, 2][1.0]\n").message(), "an index must be an int, not float");
  EXPECT_EQ(test::runtime_error_of("x = sqrt(-1)\n").message(), "sqrt: argument -1 is negative");
  EXPECT_EQ(test::runtime_error_of("def f():\n  return\nend\nx = f()\n").message(),
            "cannot assign to 'x': the expression has no value");
  EXPECT_EQ(test::runtime_error_of("def f(n):\n  return f(n + 1)\nend\nf(0)\n").message(),
            "recursion too deep: more than 64 nested calls");
  EXPECT_EQ(test::runtime_error_of("def prog():\n  if False:\n    y = 1\n  end\n  textmsg(y)\nend\n").message(),
            "variable 'y' has no value (not assigned yet, or assigned from a call that returns nothing)");
  EXPECT_EQ(test::runtime_error_of("x = [\"a\"]\n").message(), "list item 0 is a string; lists hold numbers or bools");
  EXPECT_EQ(test::runtime_error_of("x = get_inverse_kin(p[5, 5, 5, 0, 0, 0])\n").message(),
            "get_inverse_kin: the pose is out of reach (no inverse kinematics solution)");
}

TEST(UrscriptEval, HaltEndsTheProgram) {
  const auto out = test::printed("textmsg(1)\nhalt\ntextmsg(2)\n");
  EXPECT_EQ(out, std::vector<std::string>{"1"});
}

}  // namespace
}  // namespace urteleop::sim
