#pragma once
// Running a script to its end on a fresh RecordingHost, for the interpreter's tests: what it
// printed with textmsg, or the runtime error it stopped with.

#include "urscript_test_host.hpp"

#include <gtest/gtest.h>

#include <string>
#include <string_view>
#include <vector>

namespace urteleop::sim::test {

/// Runs `text` to its end; returns what it printed. The test fails unless the script finishes.
inline std::vector<std::string> printed(std::string_view text) {
  Program program = compile_or_fail(text);
  RecordingHost host;
  host.run(program);
  EXPECT_EQ(program.status(), StepStatus::finished)
      << text << (program.error() ? std::string(program.error()->message()) : std::string("still running"));
  return host.messages;
}

/// What `textmsg(expression)` prints after `setup` ran.
inline std::string print1(std::string_view expression, std::string_view setup = "") {
  const auto out = printed(std::string(setup) + "textmsg(" + std::string(expression) + ")\n");
  return out.size() == 1 ? out[0] : "<" + std::to_string(out.size()) + " messages>";
}

/// Runs `text`, which must stop with a runtime error (and tell the host so); returns the error.
inline ScriptError runtime_error_of(std::string_view text) {
  Program program = compile_or_fail(text);
  RecordingHost host;
  host.run(program);
  EXPECT_EQ(program.status(), StepStatus::failed) << text;
  EXPECT_EQ(host.ends, std::vector<ProgramEnd>{ProgramEnd::runtime_error}) << text;
  return program.error() != nullptr ? *program.error() : ScriptError{};
}

}  // namespace urteleop::sim::test
