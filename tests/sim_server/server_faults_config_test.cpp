#include "urteleop/sim/server/faults.hpp"
#include "urteleop/sim/server/server_config.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace urteleop::sim {
namespace {

TEST(ServerFaults, EveryNHitsExactlyThoseCycles) {
  FaultPlan plan{};
  plan.drop_state.every_n = 4;
  FaultInjector injector{plan, 0.008};
  for (std::uint64_t c = 0; c < 40; ++c) {
    EXPECT_EQ(injector.step(c).drop_state, (c + 1) % 4 == 0) << c;
  }
}

TEST(ServerFaults, ProbabilitiesAreSeededAndNearTheirRate) {
  FaultPlan plan{};
  plan.delay_state.probability = 0.1;
  plan.delay_s = 0.02;
  plan.seed = 42;
  FaultInjector a{plan, 0.002};
  FaultInjector b{plan, 0.002};
  int hits = 0;
  for (std::uint64_t c = 0; c < 20000; ++c) {
    const CycleFaults fa = a.step(c);
    const CycleFaults fb = b.step(c);
    ASSERT_EQ(fa.delay_cycles, fb.delay_cycles);
    if (fa.delay_cycles > 0) {
      EXPECT_EQ(fa.delay_cycles, 10U);
      ++hits;
    }
  }
  EXPECT_GT(hits, 1700);
  EXPECT_LT(hits, 2300);
  plan.seed = 43;
  FaultInjector other{plan, 0.002};
  int differences = 0;
  FaultPlan same = plan;
  same.seed = 42;
  FaultInjector again{same, 0.002};
  for (std::uint64_t c = 0; c < 1000; ++c) differences += other.step(c).delay_cycles != again.step(c).delay_cycles;
  EXPECT_GT(differences, 0);
}

TEST(ServerFaults, OneShotFaultsFireOnceAtTheirCycle) {
  FaultPlan plan{};
  plan.disconnect_at_s = 0.1;
  plan.protective_stop_at_s = 0.016;
  FaultInjector injector{plan, 0.008};
  int disconnects = 0;
  for (std::uint64_t c = 0; c < 100; ++c) {
    const CycleFaults f = injector.step(c);
    if (f.disconnect) {
      EXPECT_EQ(c, 12U);  // the cycle ending at 0.104 s is the first at or after 0.1 s
      ++disconnects;
    }
    EXPECT_EQ(f.protective_stop, c == 1) << c;
  }
  EXPECT_EQ(disconnects, 1);
}

TEST(ServerFaults, ValidateNamesTheField) {
  FaultPlan plan{};
  EXPECT_EQ(validate(plan), "");
  plan.drop_state.probability = 1.5;
  EXPECT_NE(validate(plan).find("drop_probability"), std::string::npos);
  plan = {};
  plan.disconnect_at_s = -1;
  EXPECT_NE(validate(plan).find("disconnect_at"), std::string::npos);
}

TEST(ServerConfigYaml, EveryKeyIsRead) {
  const std::string yaml = R"(
model: ur5e
series: e
host: 127.0.0.1
ports: {dashboard: 0, primary: 1, secondary: 2, realtime: 3, rtde: 4}
initial_q: [0, -1.5, 1.5, -1.5, -1.5, 0.5]
initial_robot_mode: power_off
servo_lag: 0.01
encoder_noise: 0.0001
seed: 9
client_buffer_bytes: 65536
client_stall_timeout: 2.5
unlock_delay: 0
faults:
  script_latency: 0.05
  drop_probability: 0.1
  drop_every: 7
  delay_probability: 0.2
  delay_every: 9
  delay: 0.03
  seed: 5
  disconnect_at: 2
  disconnect_ports: [realtime, rtde]
  protective_stop_at: 3
)";
  const ServerConfig c = parse_server_config(yaml, "test.yaml");
  EXPECT_EQ(c.controller.model, kinematics::ModelId::ur5e);
  EXPECT_EQ(c.controller.series, ControllerSeries::e_series);
  EXPECT_EQ(c.ports.dashboard, 0);
  EXPECT_EQ(c.ports.rtde, 4);
  EXPECT_DOUBLE_EQ(c.controller.initial_q_rad[5], 0.5);
  EXPECT_EQ(c.controller.initial_robot_mode, RobotMode::power_off);
  EXPECT_DOUBLE_EQ(c.controller.servo_lag_s, 0.01);
  EXPECT_DOUBLE_EQ(c.controller.encoder_noise_rad, 0.0001);
  EXPECT_EQ(c.controller.seed, 9U);
  EXPECT_EQ(c.client_buffer_bytes, 65536U);
  EXPECT_DOUBLE_EQ(c.client_stall_timeout_s, 2.5);
  EXPECT_DOUBLE_EQ(c.unlock_delay_s, 0.0);
  EXPECT_DOUBLE_EQ(c.faults.script_start_latency_s, 0.05);
  EXPECT_DOUBLE_EQ(c.faults.drop_state.probability, 0.1);
  EXPECT_EQ(c.faults.drop_state.every_n, 7U);
  EXPECT_DOUBLE_EQ(c.faults.delay_state.probability, 0.2);
  EXPECT_EQ(c.faults.delay_state.every_n, 9U);
  EXPECT_DOUBLE_EQ(c.faults.delay_s, 0.03);
  EXPECT_EQ(c.faults.seed, 5U);
  EXPECT_DOUBLE_EQ(*c.faults.disconnect_at_s, 2.0);
  EXPECT_EQ(c.faults.disconnect_ports, port_bit(ServerPort::realtime) | port_bit(ServerPort::rtde));
  EXPECT_DOUBLE_EQ(*c.faults.protective_stop_at_s, 3.0);
}

TEST(ServerConfigYaml, TheFidelityKeysAreRead) {
  const std::string yaml = R"(
script_switch:
  takeover: 0.01
  speed_carry_over: true
joint_acceleration_limit: 25
series: e
safety:
  preset: factory
  tcp_speed: 0.5
  power: off
  moving_mass: 4
  stop_deceleration: 3
  planes:
    - {normal: [0, 0, -2], offset: 0.1}
)";
  const ServerConfig c = parse_server_config(yaml, "test.yaml");
  ASSERT_TRUE(c.controller.policy.script_switch);
  EXPECT_DOUBLE_EQ(c.controller.policy.script_switch->takeover_s, 0.01);
  // old_motion not given: the e-Series preset's (the series comes later in the file)
  EXPECT_EQ(c.controller.policy.script_switch->old_motion, ScriptSwitch::OldMotion::decelerate);
  EXPECT_TRUE(c.controller.policy.speed_ramps_from_current);
  EXPECT_FALSE(c.controller.policy.servo_continues_across_scripts);
  EXPECT_DOUBLE_EQ(c.controller.joint_acceleration_limit_radps2, 25.0);
  const SafetyLimits& s = c.controller.safety;
  EXPECT_DOUBLE_EQ(s.tcp_speed_mps, 0.5);
  EXPECT_DOUBLE_EQ(s.tcp_force_N, 150.0);
  EXPECT_TRUE(std::isinf(s.power_W));
  EXPECT_DOUBLE_EQ(s.momentum_kgmps, 25.0);
  EXPECT_DOUBLE_EQ(s.moving_mass_kg, 4.0);
  EXPECT_DOUBLE_EQ(s.stop_deceleration_radps2, 3.0);
  ASSERT_EQ(s.plane_count, 1U);
  EXPECT_DOUBLE_EQ(s.planes[0].normal.z(), -1.0);  // normalised
  EXPECT_DOUBLE_EQ(s.planes[0].offset_m, 0.1);
  EXPECT_NO_THROW(ControllerModel{c.controller});
}

TEST(ServerConfigYaml, TheContactEnvironmentIsRead) {
  const std::string yaml = R"(
contact:
  tcp_radius: 0.02
  arm_stiffness: 5.0e4
  planes:
    - {normal: [0, 0, 2], offset: 0.1, stiffness: 1.0e4, damping: 50}
  boxes:
    - {center: [0.5, 0, 0.2], size: [0.1, 0.2, 0.3]}
)";
  const ServerConfig c = parse_server_config(yaml, "test.yaml");
  const ContactEnvironment& e = c.controller.contact;
  EXPECT_DOUBLE_EQ(e.tcp_radius_m, 0.02);
  EXPECT_DOUBLE_EQ(e.arm_stiffness_npm, 5.0e4);
  ASSERT_EQ(e.plane_count, 1U);
  EXPECT_DOUBLE_EQ(e.planes[0].normal.z(), 1.0);
  EXPECT_DOUBLE_EQ(e.planes[0].offset_m, 0.1);
  EXPECT_DOUBLE_EQ(e.planes[0].material.stiffness_npm, 1.0e4);
  EXPECT_DOUBLE_EQ(e.planes[0].material.damping_nspm, 50.0);
  ASSERT_EQ(e.box_count, 1U);
  EXPECT_DOUBLE_EQ(e.boxes[0].half_size_m.z(), 0.15);
  EXPECT_DOUBLE_EQ(e.boxes[0].material.stiffness_npm, ContactMaterial{}.stiffness_npm);
  EXPECT_NO_THROW(ControllerModel{c.controller});
}

std::string error_of(const std::string& yaml) {
  try {
    (void)parse_server_config(yaml, "sim.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ServerConfigYaml, ErrorsNameFileLineAndKey) {
  EXPECT_EQ(error_of("model: ur10\nmodle: ur5\n"), "sim.yaml:2: modle: unknown key");
  EXPECT_NE(error_of("safety:\n  tcp_speed: 0\n").find("safety.tcp_speed: must be > 0"), std::string::npos);
  EXPECT_NE(error_of("script_switch:\n  old_motion: drift\n").find("script_switch.old_motion"), std::string::npos);
  EXPECT_NE(error_of("safety:\n  planes:\n    - {normal: [0, 0, 0], offset: 1}\n").find("must not be zero"),
            std::string::npos);
  EXPECT_EQ(error_of("contact:\n  planes:\n    - {normal: [0, 0, 1], offset: 0, stiffness: 0}\n"),
            "sim.yaml:3: contact.planes[0].stiffness: must be > 0");
  EXPECT_NE(error_of("contact:\n  boxes:\n    - {center: [0, 0, 0], size: [1, 0, 1]}\n").find("contact.boxes[0].size"),
            std::string::npos);
  EXPECT_NE(error_of("contact:\n  planes:\n    - {normal: [0, 0, 1]}\n").find("needs normal and offset"),
            std::string::npos);
  EXPECT_EQ(error_of("faults:\n  drop_probability: 2\n"),
            "sim.yaml:2: faults.drop_probability: must be in [0, 1], got 2");
  EXPECT_EQ(error_of("ports:\n  realtime: 70000\n"), "sim.yaml:2: ports.realtime: must be at most 65535, got 70000");
  EXPECT_EQ(error_of("ports:\n  rtde: -1\n"), "sim.yaml:2: ports.rtde: expected a whole number >= 0, got '-1'");
  EXPECT_EQ(error_of("series: x\n"), "sim.yaml:1: series: expected cb3 or e, got 'x'");
  EXPECT_EQ(error_of("model: ur99\n"), "sim.yaml:1: model: unknown model 'ur99'");
  EXPECT_EQ(error_of("initial_q: [1, 2]\n"), "sim.yaml:1: initial_q: expected a list of 6 joint angles (rad)");
  EXPECT_EQ(error_of("servo_lag: nan\n"), "sim.yaml:1: servo_lag: must be finite, got 'nan'");
  EXPECT_EQ(error_of("faults:\n  disconnect_ports: [realtime, moon]\n"),
            "sim.yaml:2: faults.disconnect_ports: unknown port 'moon' (dashboard, primary, secondary, "
            "realtime, rtde)");
  EXPECT_NE(error_of("model: [unclosed\n").find("sim.yaml:"), std::string::npos);
  EXPECT_EQ(error_of("faults: 3\n"), "sim.yaml:1: faults: expected a mapping of keys");
}

TEST(ServerConfigYaml, AnEmptyFileKeepsTheBase) {
  ServerConfig base{};
  base.ports.realtime = 1234;
  EXPECT_EQ(parse_server_config("", "x.yaml", base).ports.realtime, 1234);
}

}  // namespace
}  // namespace urteleop::sim
