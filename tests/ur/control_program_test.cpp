// The control program's contract: the embedded text, its rendering with the configured register
// base and limits, the RTDE names of the layout, config validation, and Command -> set-point.

#include "urteleop/ur/control_program.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>

namespace urteleop::ur {
namespace {

TEST(ControlProgram, TheEmbeddedTemplateIsTheResourceWithPlaceholders) {
  const std::string_view text = control_program_template();
  EXPECT_EQ(text.substr(0, 23), "def urteleop_control():");
  EXPECT_NE(text.find("{{sequence}}"), std::string_view::npos);
  EXPECT_NE(text.find("rtde_set_watchdog"), std::string_view::npos);
  EXPECT_NE(text.find("get_steptime()"), std::string_view::npos);
}

TEST(ControlProgram, RenderingFillsEveryPlaceholderFromTheConfig) {
  ControlProgramConfig config;
  config.register_base = 30;
  config.extrapolate_cycles = 7;
  config.stop_linear_m_s2 = 1.5;
  config.stop_joint_rad_s2 = 3.25;
  config.watchdog_min_hz = 20;
  const std::string program = render_control_program(config);
  EXPECT_EQ(program.find("{{"), std::string::npos);
  EXPECT_NE(program.find("read_input_integer_register(31)"), std::string::npos);  // sequence
  EXPECT_NE(program.find("read_input_integer_register(30)"), std::string::npos);  // mode
  EXPECT_NE(program.find("read_input_float_register(39)"), std::string::npos);    // gain
  EXPECT_NE(program.find("write_output_integer_register(31, status)"), std::string::npos);
  EXPECT_NE(program.find("rtde_set_watchdog(\"input_int_register_31\", 20, \"stop\")"), std::string::npos);
  EXPECT_NE(program.find("if stale > 7:"), std::string::npos);
  EXPECT_NE(program.find("stopl(1.5)"), std::string::npos);
  EXPECT_NE(program.find("stopj(3.25)"), std::string::npos);
  EXPECT_EQ(program.substr(program.size() - 4), "end\n");
}

TEST(ControlProgram, TheLayoutNamesOneRegisterPerRoleWithoutOverlap) {
  const ControlProgramConfig config;  // base 24
  EXPECT_EQ(program_input_names(config),
            "input_int_register_24,input_int_register_25,input_double_register_24,input_double_register_25,"
            "input_double_register_26,input_double_register_27,input_double_register_28,input_double_register_29,"
            "input_double_register_30,input_double_register_31,input_double_register_32,input_double_register_33");
  EXPECT_EQ(program_output_names(config), "output_int_register_24,output_int_register_25");
  std::set<std::string> seen;
  for (const ProgramRegister& r : kProgramRegisters) {
    const std::string key = std::to_string(static_cast<int>(r.type)) + std::to_string(static_cast<int>(r.direction)) +
                            "/" + std::to_string(r.offset);
    EXPECT_TRUE(seen.insert(key).second) << r.role;
    EXPECT_TRUE(seen.insert(std::string(r.role)).second) << r.role;
  }
  std::size_t inputs = 0;
  for (const ProgramRegister& r : kProgramRegisters) inputs += r.direction == RegisterDirection::input ? 1 : 0;
  EXPECT_EQ(inputs, kProgramInputCount);
}

TEST(ControlProgram, ConfigValidationNamesTheField) {
  auto message = [](auto change) {
    ControlProgramConfig config;
    change(config);
    try {
      config.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message([](ControlProgramConfig&) {}), "accepted");
  EXPECT_EQ(message([](ControlProgramConfig& c) { c.register_base = 38; }), "accepted");
  EXPECT_NE(message([](ControlProgramConfig& c) { c.register_base = 39; }).find("register_base"), std::string::npos);
  EXPECT_NE(message([](ControlProgramConfig& c) { c.register_base = -1; }).find("register_base"), std::string::npos);
  EXPECT_NE(message([](ControlProgramConfig& c) { c.extrapolate_cycles = -1; }).find("extrapolate_cycles"),
            std::string::npos);
  EXPECT_NE(message([](ControlProgramConfig& c) { c.stop_linear_m_s2 = std::nan(""); }).find("stop_linear_m_s2"),
            std::string::npos);
  EXPECT_NE(message([](ControlProgramConfig& c) { c.stop_joint_rad_s2 = 0; }).find("stop_joint_rad_s2"),
            std::string::npos);
  EXPECT_NE(message([](ControlProgramConfig& c) { c.watchdog_min_hz = -5; }).find("watchdog_min_hz"),
            std::string::npos);
  ControlProgramConfig bad;
  bad.register_base = 45;
  EXPECT_THROW((void)render_control_program(bad), std::invalid_argument);
}

TEST(ControlProgram, CommandsBecomeSetpointsInRegisterOrder) {
  ProgramSetpoint s;
  ASSERT_FALSE(to_setpoint(Command::speedl({0.1, -0.2, 0.3, 0, 0, 0.4}, 0.5, 0.016), 7, s));
  EXPECT_EQ(s.mode, static_cast<std::int32_t>(ProgramMode::speedl));
  EXPECT_EQ(s.sequence, 7);
  EXPECT_DOUBLE_EQ(s.values[1], -0.2);
  EXPECT_DOUBLE_EQ(s.values[5], 0.4);
  EXPECT_DOUBLE_EQ(s.values[6], 0.5);
  EXPECT_DOUBLE_EQ(s.values[7], 0.016);

  ASSERT_FALSE(to_setpoint(Command::servoj({1, 2, 3, 4, 5, 6}, 0.002, 0.05, 900), 8, s));
  EXPECT_EQ(s.mode, static_cast<std::int32_t>(ProgramMode::servoj));
  EXPECT_DOUBLE_EQ(s.values[0], 1);
  EXPECT_DOUBLE_EQ(s.values[7], 0.002);
  EXPECT_DOUBLE_EQ(s.values[8], 0.05);
  EXPECT_DOUBLE_EQ(s.values[9], 900);

  ASSERT_FALSE(to_setpoint(Command::speedj({0.1, 0, 0, 0, 0, 0}, 1.0), 9, s));
  EXPECT_EQ(s.mode, static_cast<std::int32_t>(ProgramMode::speedj));
  EXPECT_DOUBLE_EQ(s.values[7], 0.0);  // no time given
  ASSERT_FALSE(to_setpoint(Command::stopl(2.0), 10, s));
  EXPECT_EQ(s.mode, static_cast<std::int32_t>(ProgramMode::stopl));
  EXPECT_DOUBLE_EQ(s.values[6], 2.0);
  ASSERT_FALSE(to_setpoint(Command::stopj(3.0), 11, s));
  EXPECT_EQ(s.mode, static_cast<std::int32_t>(ProgramMode::stopj));

  EXPECT_EQ(exit_setpoint(12).mode, static_cast<std::int32_t>(ProgramMode::exit));
}

TEST(ControlProgram, BadCommandsAreRefusedAndLeaveTheSetpointAlone) {
  ProgramSetpoint s;
  s.sequence = 99;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto error = to_setpoint(Command::speedl({nan, 0, 0, 0, 0, 0}, 0.5), 1, s);
  ASSERT_TRUE(error);
  EXPECT_FALSE(error->argument.empty());
  EXPECT_EQ(s.sequence, 99);
  const auto move = to_setpoint(Command::movej({0, 0, 0, 0, 0, 0}), 1, s);
  ASSERT_TRUE(move);
  EXPECT_EQ(move->argument, "kind");
  EXPECT_TRUE(to_setpoint(Command::servoj({0, 0, 0, 0, 0, 0}, 0.008, 0.01, 300), 1, s));  // lookahead too short
}

}  // namespace
}  // namespace urteleop::ur
