// RTDE registers end to end, and the recipe and variable rules around them: input recipes
// numbered from 1 apart from output recipes, the outputs the UR Client Library asks for, outputs
// by controller version, a program reading input registers in the cycle they arrive and writing
// output registers that clients read back, and rtde_set_watchdog pausing or stopping a program.

#include "rtde_test_client.hpp"
#include "server_test_client.hpp"

#include "urteleop/sim/server/rtde_server.hpp"
#include "urteleop/sim/server/sim_controller.hpp"
#include "urteleop/ur/rtde.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace urteleop::sim {
namespace {

using testing::Connection;
using testing::loopback_config;
using testing::recipe_of;
using testing::RtdeTestClient;
using testing::wait_until;

bool send_program(std::uint16_t primary_port, std::string_view program) {
  Connection primary{primary_port};
  return primary.ok() && primary.send(program);
}

// ---- recipe ids ----------------------------------------------------------------------------------

TEST(ServerRtdeRecipes, InputRecipesAreNumberedFromOneApartFromOutputRecipes) {
  SimServer server{loopback_config(ControllerSeries::e_series)};
  server.start();
  RtdeTestClient client{server.port(ServerPort::rtde)};
  EXPECT_EQ(client.setup_outputs("timestamp,actual_q").recipe_id, 1);
  EXPECT_EQ(client.setup_outputs("robot_mode").recipe_id, 2);
  // ur_rtde sets up its output recipe first, then counts its input recipes from 1.
  EXPECT_EQ(client.setup_inputs("input_int_register_0,input_int_register_1").recipe_id, 1);
  EXPECT_EQ(client.setup_inputs("input_double_register_0").recipe_id, 2);
  // A setup that fails answers id 0 and uses up no number.
  const auto failed = client.setup_inputs("input_double_register_1,no_such_input");
  EXPECT_EQ(failed.recipe_id, 0);
  EXPECT_EQ(failed.types, "DOUBLE,NOT_FOUND");
  EXPECT_EQ(client.setup_outputs("no_such_output").recipe_id, 0);
  EXPECT_EQ(client.setup_inputs("input_bit_register_64").recipe_id, 3);
  EXPECT_EQ(client.setup_outputs("timestamp").recipe_id, 3);
}

// ---- outputs by version ----------------------------------------------------------------------------

// The UR Client Library's default output recipe (resources/rtde_output_recipe.txt in its tests,
// plus the names its spline recipe adds): every one must be found on both simulated versions.
constexpr std::string_view kClientLibraryDefaultRecipe =
    "timestamp,actual_q,actual_qd,speed_scaling,target_speed_fraction,runtime_state,actual_TCP_force,"
    "actual_TCP_pose,actual_digital_input_bits,actual_digital_output_bits,standard_analog_input0,"
    "standard_analog_input1,standard_analog_output0,standard_analog_output1,analog_io_types,tool_mode,"
    "tool_analog_input_types,tool_analog_input0,tool_analog_input1,tool_output_voltage,tool_output_current,"
    "tool_temperature,robot_mode,safety_mode,robot_status_bits,safety_status_bits,actual_current,tcp_offset,"
    "output_double_register_1,target_q,target_qd";

TEST(ServerRtdeOutputs, EveryNameOfTheClientLibraryDefaultRecipeIsFoundOnBothSeries) {
  for (const ControllerSeries series : {ControllerSeries::cb3, ControllerSeries::e_series}) {
    ServerConfig config = loopback_config(series);
    config.controller.tcp_offset = math::from_ur_pose({0.0, 0.0, 0.15, 0.0, 0.0, 0.0});
    SimServer server{config};
    server.start();
    RtdeTestClient client{server.port(ServerPort::rtde)};
    const auto reply = client.setup_outputs(kClientLibraryDefaultRecipe, 125.0);
    EXPECT_NE(reply.recipe_id, 0) << reply.types;
    EXPECT_EQ(reply.types.find("NOT_FOUND"), std::string::npos) << reply.types;
    // tcp_offset carries the configured TCP.
    const ur::RtdeRecipe recipe = recipe_of(reply);
    client.start();
    const auto data = client.next_data(recipe);
    ASSERT_TRUE(data);
    EXPECT_NEAR(data->values[27].as_double(2), 0.15, 1e-12);
  }
}

// The names of the Client Library's exhaustive recipe besides the numbered registers.
constexpr std::array<std::string_view, 82> kExhaustiveNames{"input_bit_registers0_to_31",
                                                            "input_bit_registers32_to_63",
                                                            "timestamp",
                                                            "target_q",
                                                            "target_qd",
                                                            "target_qdd",
                                                            "target_current",
                                                            "target_moment",
                                                            "actual_q",
                                                            "actual_qd",
                                                            "actual_current",
                                                            "actual_current_window",
                                                            "actual_current_as_torque",
                                                            "joint_control_output",
                                                            "actual_TCP_pose",
                                                            "actual_TCP_speed",
                                                            "actual_TCP_force",
                                                            "target_TCP_pose",
                                                            "target_TCP_speed",
                                                            "tcp_offset",
                                                            "actual_TCP_acceleration",
                                                            "target_TCP_acceleration",
                                                            "actual_digital_input_bits",
                                                            "actual_configurable_digital_input_bits",
                                                            "joint_temperatures",
                                                            "actual_execution_time",
                                                            "target_execution_time",
                                                            "robot_mode",
                                                            "joint_mode",
                                                            "safety_mode",
                                                            "safety_status",
                                                            "actual_tool_accelerometer",
                                                            "speed_scaling",
                                                            "target_speed_fraction",
                                                            "actual_momentum",
                                                            "actual_main_voltage",
                                                            "actual_robot_voltage",
                                                            "actual_robot_current",
                                                            "actual_joint_voltage",
                                                            "actual_digital_output_bits",
                                                            "actual_configurable_digital_output_bits",
                                                            "runtime_state",
                                                            "elbow_position",
                                                            "elbow_velocity",
                                                            "robot_status_bits",
                                                            "safety_status_bits",
                                                            "analog_io_types",
                                                            "standard_analog_input0",
                                                            "standard_analog_input1",
                                                            "standard_analog_output0",
                                                            "standard_analog_output1",
                                                            "io_current",
                                                            "output_bit_registers0_to_31",
                                                            "output_bit_registers32_to_63",
                                                            "actual_robot_energy_consumed",
                                                            "actual_robot_braking_energy_dissipated",
                                                            "encoder0_raw",
                                                            "encoder1_raw",
                                                            "euromap67_input_bits",
                                                            "euromap67_output_bits",
                                                            "euromap67_24V_voltage",
                                                            "euromap67_24V_current",
                                                            "tool_mode",
                                                            "tool_analog_input_types",
                                                            "tool_analog_input0",
                                                            "tool_analog_input1",
                                                            "tool_output_voltage",
                                                            "tool_output_current",
                                                            "tool_temperature",
                                                            "tool_output_mode",
                                                            "tool_digital_output0_mode",
                                                            "tool_digital_output1_mode",
                                                            "tcp_force_scalar",
                                                            "joint_position_deviation_ratio",
                                                            "collision_detection_ratio",
                                                            "ft_raw_wrench",
                                                            "wrench_calc_from_currents",
                                                            "payload",
                                                            "payload_cog",
                                                            "payload_inertia",
                                                            "script_control_line",
                                                            "time_scale_source"};

TEST(ServerRtdeOutputs, EveryKnownOutputHasARowSayingWhichVersionsHaveIt) {
  for (const std::string_view name : kExhaustiveNames) {
    EXPECT_TRUE(ur::rtde_output_type(name)) << name;
    EXPECT_TRUE(rtde_output_availability(name)) << name;
  }
  for (const std::string_view name : {"target_gravity", "target_base_acceleration", "control_step",
                                      "target_base_wrench", "output_int_register_47", "input_bit_register_127"}) {
    EXPECT_TRUE(rtde_output_availability(name)) << name;
  }
  EXPECT_FALSE(rtde_output_availability("no_such_output"));
}

TEST(ServerRtdeOutputs, UnavailableOutputsAreNotFoundAsOnTheRealVersion) {
  // e-Series 5.9 has the force/torque sensor's raw wrench; a CB3 3.15 does not.
  EXPECT_TRUE(resolve_rtde_output("ft_raw_wrench", ControllerSeries::e_series));
  EXPECT_FALSE(resolve_rtde_output("ft_raw_wrench", ControllerSeries::cb3));
  // Outputs that came after 5.9 are NOT_FOUND on both.
  EXPECT_FALSE(resolve_rtde_output("target_base_wrench", ControllerSeries::e_series));
  EXPECT_FALSE(resolve_rtde_output("actual_current_as_torque", ControllerSeries::cb3));
  EXPECT_TRUE(resolve_rtde_output("tcp_offset", ControllerSeries::cb3));

  SimServer server{loopback_config(ControllerSeries::cb3)};
  server.start();
  RtdeTestClient client{server.port(ServerPort::rtde)};
  const auto reply = client.setup_outputs("timestamp,ft_raw_wrench,target_base_wrench,output_int_register_5");
  EXPECT_EQ(reply.types, "DOUBLE,NOT_FOUND,NOT_FOUND,INT32");
  EXPECT_EQ(reply.recipe_id, 0);
}

TEST(ServerRtdeOutputs, TheContactWrenchIsInTcpForceItsScalarAndTheRawFlangeWrench) {
  // The arm at rest with its TCP sphere 1 mm into a table's top: a steady contact force.
  ServerConfig config = loopback_config(ControllerSeries::e_series);
  const double tcp_z = ControllerModel{config.controller}.state().tcp_pose_actual[2];
  ContactEnvironment& env = config.controller.contact;
  env.tcp_radius_m = 0.01;
  env.planes[0] = ContactPlane{math::Vec3::UnitZ(), tcp_z - 0.01 + 0.001, ContactMaterial{2.0e4, 0.0}};
  env.plane_count = 1;
  const double expected_n = 2.0e4 * 0.001 * env.arm_stiffness_npm / (env.arm_stiffness_npm + 2.0e4);
  SimServer server{config};
  server.start();
  RtdeTestClient client{server.port(ServerPort::rtde)};
  const auto reply = client.setup_outputs("actual_TCP_force,tcp_force_scalar,ft_raw_wrench", 125.0);
  ASSERT_EQ(reply.types, "VECTOR6D,DOUBLE,VECTOR6D");
  const ur::RtdeRecipe recipe = recipe_of(reply);
  client.start();
  const auto data = client.next_data(recipe);
  ASSERT_TRUE(data);
  EXPECT_NEAR(data->values[0].as_double(2), expected_n, 1e-6);
  EXPECT_NEAR(data->values[0].as_double(0), 0.0, 1e-9);
  EXPECT_NEAR(data->values[1].as_double(0), expected_n, 1e-6);
  const auto& raw = data->values[2];
  EXPECT_NEAR(std::hypot(raw.as_double(0), raw.as_double(1), raw.as_double(2)), expected_n, 1e-6);
}

// ---- registers in the cycle ------------------------------------------------------------------------

constexpr std::string_view kEchoProgram =
    "def echo():\n"
    "  while True:\n"
    "    write_output_integer_register(0, read_input_integer_register(0) + 1)\n"
    "    write_output_float_register(1, read_input_float_register(1) * 2)\n"
    "    write_output_boolean_register(64, read_input_boolean_register(64))\n"
    "    write_output_boolean_register(3, not read_input_boolean_register(3))\n"
    "    sync()\n"
    "  end\n"
    "end\n";

TEST(SimControllerRegisters, InputsWrittenBeforeACycleAreWhatTheProgramReadsInThatCycle) {
  SimController controller;
  ASSERT_TRUE(controller.submit_script(kEchoProgram));
  RtdeInputs inputs{};
  for (int k = 0; k < 5; ++k) {
    inputs.int_registers[0] = 10 * k;
    inputs.double_registers[1] = 0.25 * k;
    RtdeRegisters::set_bit(inputs.bits, 64, k % 2 == 1);
    RtdeRegisters::set_bit(inputs.bits, 3, k % 2 == 0);
    controller.model().set_rtde_inputs(inputs);
    controller.step();
    const RtdeRegisters& r = controller.model().rtde_registers();
    EXPECT_EQ(r.output_int[0], 10 * k + 1);
    EXPECT_EQ(r.output_double[1], 0.5 * k);
    EXPECT_EQ(RtdeRegisters::bit(r.output_bits, 64), k % 2 == 1);
    EXPECT_EQ(RtdeRegisters::bit(r.output_bits, 3), k % 2 != 0);
  }
}

TEST(SimControllerRegisters, BadAddressesAndValuesAreRuntimeErrorsNamingTheFunction) {
  const std::vector<std::pair<std::string, std::string>> cases{
      {"read_input_float_register(48)\n", "read_input_float_register: address must be an integer in [0, 47], got 48"},
      {"read_input_boolean_register(128)\n", "read_input_boolean_register: address must be an integer in [0, 127]"},
      {"write_output_integer_register(0, 1.5)\n", "write_output_integer_register: value must be an int, not float"},
      {"write_output_boolean_register(0, 1)\n", "write_output_boolean_register: value must be a bool, not int"},
      {"rtde_set_watchdog(\"input_int_register_0\", 0)\n", "rtde_set_watchdog: min_frequency must be > 0"},
      {"rtde_set_watchdog(\"speed\", 10)\n", "rtde_set_watchdog: 'speed' is not an RTDE input variable"},
      {"rtde_set_watchdog(\"input_int_register_0\", 10, \"halt\")\n", "rtde_set_watchdog: action must be"},
  };
  for (const auto& [script, expected] : cases) {
    SimController controller;
    ASSERT_TRUE(controller.submit_script(script)) << script;
    controller.step();
    EXPECT_FALSE(controller.program_loaded()) << script;
    bool found = false;
    ControllerMessage m;
    while (controller.pop_message(m)) {
      if (m.kind == ControllerMessage::Kind::error && m.text().find(expected) != std::string_view::npos) found = true;
    }
    EXPECT_TRUE(found) << script << " → expected: " << expected;
  }
}

// ---- the watchdog ------------------------------------------------------------------------------------

std::string watchdog_program(std::string_view action) {
  return "def guarded():\n"
         "  rtde_set_watchdog(\"input_int_register_0\", 10, \"" +
         std::string(action) +
         "\")\n"
         "  while True:\n"
         "    sync()\n"
         "  end\n"
         "end\n";
}

/// Cycles until the program is no longer running (stopped or paused); -1 past max_cycles.
int cycles_until_not_running(SimController& controller, int max_cycles, RtdeInputs* feed = nullptr) {
  for (int n = 1; n <= max_cycles; ++n) {
    if (feed != nullptr) {
      ++feed->refreshed[rtde_slot::kIntRegisters + 0];
      controller.model().set_rtde_inputs(*feed);
    }
    controller.step();
    if (!controller.program_running()) return n;
  }
  return -1;
}

TEST(SimControllerWatchdog, AFedInputKeepsTheProgramAndSilenceStopsItAfterOnePeriod) {
  SimController controller{SimControllerConfig{ControllerSeries::e_series}};
  ASSERT_TRUE(controller.submit_script(watchdog_program("stop")));
  RtdeInputs feed{};
  EXPECT_EQ(cycles_until_not_running(controller, 500, &feed), -1);  // 1 s of 500 Hz updates
  // The client stops: at 10 Hz the input may be silent for 0.1 s (50 cycles of 2 ms), no more.
  const int cycles = cycles_until_not_running(controller, 500);
  EXPECT_GE(cycles, 50);
  EXPECT_LE(cycles, 52);
  EXPECT_FALSE(controller.program_loaded());  // stopped, not paused
  bool said = false;
  ControllerMessage m;
  while (controller.pop_message(m)) {
    if (m.text().find("RTDE watchdog: input_int_register_0 not updated at 10 Hz: program stopped") !=
        std::string_view::npos) {
      said = true;
    }
  }
  EXPECT_TRUE(said);
}

TEST(SimControllerWatchdog, PauseHoldsTheProgramAndIgnoreDoesNothing) {
  {
    SimController controller;
    ASSERT_TRUE(controller.submit_script(watchdog_program("pause")));
    EXPECT_GT(cycles_until_not_running(controller, 100), 0);
    EXPECT_TRUE(controller.program_paused());
  }
  {
    SimController controller;
    ASSERT_TRUE(controller.submit_script(watchdog_program("ignore")));
    EXPECT_EQ(cycles_until_not_running(controller, 100), -1);
  }
}

TEST(SimControllerWatchdog, ProgramStopRemovesTheWatchdog) {
  SimController controller;
  ASSERT_TRUE(controller.submit_script(watchdog_program("stop")));
  controller.step();
  ASSERT_TRUE(controller.stop_program());
  // The next program sets none: it runs on although nobody feeds input_int_register_0.
  ASSERT_TRUE(controller.submit_script("def idle():\n  while True:\n    sync()\n  end\nend\n"));
  EXPECT_EQ(cycles_until_not_running(controller, 100), -1);
}

// ---- end to end over loopback ------------------------------------------------------------------------

TEST(ServerRtdeRegisters, AClientsInputsComeBackThroughAScriptAsOutputs) {
  SimServer server{loopback_config(ControllerSeries::e_series)};
  server.start();
  RtdeTestClient client{server.port(ServerPort::rtde)};
  const ur::RtdeRecipe outputs = recipe_of(client.setup_outputs(
      "output_int_register_0,output_double_register_1,output_bit_register_64,output_bit_registers0_to_31"));
  const auto in = client.setup_inputs(
      "input_int_register_0,input_double_register_1,input_bit_register_64,"
      "input_bit_registers0_to_31");
  ASSERT_EQ(in.recipe_id, 1);
  const ur::RtdeRecipe inputs = recipe_of(in);
  ASSERT_TRUE(send_program(server.port(ServerPort::primary), kEchoProgram));
  ASSERT_TRUE(wait_until([&] { return server.latest_state().program_running; }));
  client.start();

  ur::RtdeDataPackage values{};
  values.recipe_id = inputs.id;
  values.count = 4;
  values.values[0].integer[0] = static_cast<std::uint64_t>(-8);
  values.values[1].real[0] = 1.25;
  values.values[2].integer[0] = 1;
  values.values[3].integer[0] = 0;  // bit 3 clear: the program writes its negation
  client.send_data(inputs, values);
  ASSERT_TRUE(wait_until([&] {
    const auto data = client.next_data(outputs);
    return data && data->values[0].as_int32() == -7 && data->values[1].as_double() == 2.5 &&
           data->values[2].as_bool() && (data->values[3].as_uint32() & (1U << 3U)) != 0;
  }));
}

TEST(ServerRtdeRegisters, TheWatchdogStopsTheScriptWhenTheClientStopsSending) {
  SimServer server{loopback_config(ControllerSeries::e_series)};
  server.start();
  auto client = std::make_unique<RtdeTestClient>(server.port(ServerPort::rtde));
  const ur::RtdeRecipe inputs = recipe_of(client->setup_inputs("input_int_register_0"));
  ur::RtdeDataPackage values{};
  values.recipe_id = inputs.id;
  values.count = 1;
  client->send_data(inputs, values);
  ASSERT_TRUE(send_program(server.port(ServerPort::primary), watchdog_program("stop")));
  // While the client sends every few ms the program runs (10 Hz is the minimum).
  ASSERT_TRUE(wait_until([&] { return server.latest_state().program_running; }));
  for (int i = 0; i < 100; ++i) {
    client->send_data(inputs, values);
    std::this_thread::sleep_for(std::chrono::milliseconds(3));
    ASSERT_TRUE(server.latest_state().program_running) << "stopped while fed, after " << i * 3 << " ms";
  }
  client.reset();  // the client goes away
  EXPECT_TRUE(wait_until([&] { return !server.latest_state().program_running; }));
}

}  // namespace
}  // namespace urteleop::sim
