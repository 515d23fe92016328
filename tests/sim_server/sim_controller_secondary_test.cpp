// Secondary programs (`sec`) in SimController, in virtual time: they run beside the main
// program, stepped in the same cycles, without aborting it, and never move the arm.

#include "urteleop/sim/server/sim_controller.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace urteleop::sim {
namespace {

std::vector<ControllerMessage> drain_secondary_messages(SimController& controller) {
  std::vector<ControllerMessage> messages;
  ControllerMessage m;
  while (controller.pop_message(m)) messages.push_back(m);
  return messages;
}

std::vector<std::string> texts(const std::vector<ControllerMessage>& messages, ControllerMessage::Kind kind) {
  std::vector<std::string> out;
  for (const auto& m : messages)
    if (m.kind == kind) out.emplace_back(m.text());
  return out;
}

constexpr const char* kMain = "def main():\n  speedj([0.1,0,0,0,0,0], 1.0, 10.0)\nend\n";

TEST(SimControllerSecondary, RunsBesideTheMainProgramWithoutAbortingIt) {
  SimController controller;
  ASSERT_TRUE(controller.submit_script(kMain));
  for (int i = 0; i < 10; ++i) controller.step();
  (void)drain_secondary_messages(controller);
  const double speed_before = controller.state().target.qd_radps[0];

  ASSERT_TRUE(
      controller.submit_script("sec counter():\n"
                               "  i = 0\n"
                               "  while i < 5:\n"
                               "    i = i + 1\n"
                               "    sync()\n"
                               "  end\n"
                               "  textmsg(\"counted \", i)\n"
                               "end\n"));
  EXPECT_EQ(controller.secondary_programs_running(), 1U);
  EXPECT_EQ(controller.program_name(), "main");
  int cycles = 0;
  while (controller.secondary_programs_running() > 0 && cycles < 100) {
    controller.step();
    ++cycles;
  }
  EXPECT_EQ(cycles, 6);  // one sync per cycle: five cycles waiting, the sixth ends it
  const auto messages = drain_secondary_messages(controller);
  EXPECT_EQ(texts(messages, ControllerMessage::Kind::text), std::vector<std::string>{"counted 5"});
  EXPECT_TRUE(texts(messages, ControllerMessage::Kind::program_stopped).empty());
  EXPECT_TRUE(texts(messages, ControllerMessage::Kind::program_started).empty());
  EXPECT_TRUE(controller.program_running());
  EXPECT_EQ(controller.state().program_state, ProgramState::running);
  EXPECT_GE(controller.state().target.qd_radps[0], speed_before);  // still accelerating, not stopping
}

TEST(SimControllerSecondary, MotionInASecProgramIsRefusedAndTheMainProgramGoesOn) {
  SimController controller;
  ASSERT_TRUE(controller.submit_script(kMain));
  controller.step();
  (void)drain_secondary_messages(controller);
  EXPECT_FALSE(controller.submit_script("sec mover():\n  movej([0,0,0,0,0,0])\nend\n"));
  const auto errors = texts(drain_secondary_messages(controller), ControllerMessage::Kind::error);
  ASSERT_EQ(errors.size(), 1U);
  EXPECT_NE(errors[0].find("moves the arm, which a secondary program ('sec') may not"), std::string::npos) << errors[0];
  EXPECT_TRUE(controller.program_running());
}

TEST(SimControllerSecondary, AcceptedWhileTheArmIsPoweredOff) {
  SimControllerConfig config{};
  config.initial_robot_mode = RobotMode::power_off;
  SimController controller{config};
  EXPECT_FALSE(controller.submit_script("textmsg(\"main\")\n"));  // a main program needs a running arm
  (void)drain_secondary_messages(controller);
  ASSERT_TRUE(controller.submit_script("sec note():\n  textmsg(\"from sec\")\nend\n"));
  controller.step();
  EXPECT_EQ(texts(drain_secondary_messages(controller), ControllerMessage::Kind::text),
            std::vector<std::string>{"from sec"});
  EXPECT_EQ(controller.secondary_programs_running(), 0U);
}

TEST(SimControllerSecondary, LeavesNothingForPlayToStart) {
  SimController controller;
  EXPECT_FALSE(controller.has_playable_program());
  ASSERT_TRUE(controller.submit_script("sec note():\n  textmsg(\"from sec\")\nend\n"));
  controller.step();
  EXPECT_FALSE(controller.has_playable_program());
  EXPECT_FALSE(controller.play());
  // A main program that ended is kept for play().
  ASSERT_TRUE(controller.submit_script("textmsg(\"main\")\n"));
  for (int i = 0; i < 5 && controller.program_loaded(); ++i) controller.step();
  ASSERT_FALSE(controller.program_loaded());
  EXPECT_TRUE(controller.has_playable_program());
  EXPECT_TRUE(controller.play());
}

TEST(SimControllerSecondary, AtMostFourAtOnceAndAnErrorEndsOnlyItsOwn) {
  SimController controller;
  ASSERT_TRUE(controller.submit_script(kMain));
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(controller.submit_script("sec wait():\n  sleep(1)\nend\n")) << i;
  }
  EXPECT_FALSE(controller.submit_script("sec fifth():\n  sleep(1)\nend\n"));
  const auto refused = texts(drain_secondary_messages(controller), ControllerMessage::Kind::error);
  ASSERT_EQ(refused.size(), 1U);
  EXPECT_EQ(refused[0], "secondary program refused: 4 already running");

  // A finished one frees its place; one that fails reports where.
  for (int i = 0; i < 200 && controller.secondary_programs_running() > 0; ++i) controller.step();
  EXPECT_EQ(controller.secondary_programs_running(), 0U);
  ASSERT_TRUE(controller.submit_script("sec broken():\n  x = [1, 2]\n  y = x[5]\nend\n"));
  controller.step();
  ControllerMessage error{};
  for (const auto& m : drain_secondary_messages(controller))
    if (m.kind == ControllerMessage::Kind::error) error = m;
  EXPECT_EQ(error.line, 3);
  EXPECT_GT(error.length, 0U);
  EXPECT_EQ(controller.secondary_programs_running(), 0U);
  EXPECT_TRUE(controller.program_running());
  EXPECT_EQ(controller.state().program_state, ProgramState::running);
}

TEST(SimControllerSecondary, ANewMainProgramLeavesRunningSecProgramsAlone) {
  SimController controller;
  ASSERT_TRUE(controller.submit_script("sec wait():\n  sleep(0.5)\n  textmsg(\"sec done\")\nend\n"));
  ASSERT_TRUE(controller.submit_script(kMain));
  ASSERT_TRUE(controller.submit_script(kMain));  // aborts the first main, not the sec
  EXPECT_EQ(controller.secondary_programs_running(), 1U);
  for (int i = 0; i < 200 && controller.secondary_programs_running() > 0; ++i) controller.step();
  const auto messages = texts(drain_secondary_messages(controller), ControllerMessage::Kind::text);
  EXPECT_EQ(messages, std::vector<std::string>{"sec done"});
}

}  // namespace
}  // namespace urteleop::sim
