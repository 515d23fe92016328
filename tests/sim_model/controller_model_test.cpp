// The controller model's limits, protective stops, modes, timing, determinism and the rule that
// step() allocates nothing.

#include "sim_test_support.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>
#include <vector>

// Counts heap allocations so that a test can assert step() makes none.
namespace {
std::atomic<long> g_allocations{0};
}  // namespace
void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace urteleop::sim {
namespace {

using math::Vec3;

std::vector<ModelEvent> drain(ControllerModel& model) {
  std::vector<ModelEvent> events;
  ModelEvent e;
  while (model.pop_event(e)) events.push_back(e);
  return events;
}

TEST(ControllerModel, SeriesTiming) {
  EXPECT_DOUBLE_EQ(series_timing(ControllerSeries::cb3).cycle_s, 0.008);
  EXPECT_EQ(series_timing(ControllerSeries::cb3).realtime_packet_bytes, 1108U);
  EXPECT_DOUBLE_EQ(series_timing(ControllerSeries::e_series).cycle_s, 0.002);
  EXPECT_EQ(series_timing(ControllerSeries::e_series).realtime_packet_bytes, 1116U);
  SimControllerConfig config;
  config.series = ControllerSeries::e_series;
  ControllerModel model(config);
  for (int k = 0; k < 500; ++k) model.step();
  EXPECT_EQ(model.state().cycle, 500U);
  EXPECT_DOUBLE_EQ(model.state().time_s, 1.0);
}

TEST(ControllerModel, InitialStateIsConsistent) {
  ControllerModel model;
  const auto& s = model.state();
  EXPECT_EQ(model.kinematics().model().id, kinematics::ModelId::ur10);
  EXPECT_EQ(s.robot_mode, RobotMode::running);
  EXPECT_EQ(s.safety_mode, SafetyMode::normal);
  EXPECT_EQ(s.joint_modes[0], JointMode::running);
  const math::UrPoseVector expected = math::to_ur_pose(model.kinematics().forward(s.target.q_rad));
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_DOUBLE_EQ(s.tcp_pose_target[i], expected[i]);
    EXPECT_DOUBLE_EQ(s.tcp_pose_actual[i], expected[i]);
  }
}

TEST(ControllerModel, RejectsABadConfiguration) {
  SimControllerConfig config;
  config.initial_q_rad[2] = std::nan("");
  EXPECT_THROW(ControllerModel{config}, std::invalid_argument);
  config = {};
  config.initial_q_rad[0] = 7.0;  // past ±2π
  EXPECT_THROW(ControllerModel{config}, std::invalid_argument);
  config = {};
  config.servo_lag_s = -0.1;
  EXPECT_THROW(ControllerModel{config}, std::invalid_argument);
}

TEST(ControllerModel, JointOverItsPositionLimitRaisesAProtectiveStopUntilUnlock) {
  ControllerModel model;
  MovejCommand movej;
  movej.q_rad = model.state().target.q_rad;
  movej.q_rad[5] = 7.0;  // the UR10's wrist 3 stops at 2π
  model.start_movej(movej);
  long cycles = 0;
  while (model.state().safety_mode == SafetyMode::normal) {
    model.step();
    ASSERT_LT(++cycles, 100000);
  }
  const auto& s = model.state();
  EXPECT_EQ(s.safety_mode, SafetyMode::protective_stop);
  EXPECT_TRUE(s.protective_stopped);
  EXPECT_LE(s.target.q_rad[5], 2.0 * math::kPi + 1e-9);
  EXPECT_GT(s.target.q_rad[5], 2.0 * math::kPi - 0.05);  // it got there before halting
  EXPECT_TRUE(test::target_at_rest(model));              // halted within the cycle
  EXPECT_TRUE(model.motion_returned());
  auto events = drain(model);
  ASSERT_EQ(events.size(), 1U);
  EXPECT_EQ(events[0].kind, ModelEventKind::protective_stop);
  EXPECT_EQ(events[0].cause, ProtectiveStopCause::joint_position_limit);
  EXPECT_EQ(events[0].joint, 5);

  // Refused until unlocked; the arm holds still.
  const JointVector held = s.target.q_rad;
  SpeedjCommand speedj;
  speedj.qd_radps = {0.1, 0.0, 0.0, 0.0, 0.0, 0.0};
  speedj.a_radps2 = 1.0;
  model.start_speedj(speedj);
  EXPECT_TRUE(model.motion_returned());
  for (int k = 0; k < 50; ++k) model.step();
  EXPECT_EQ(model.state().target.q_rad, held);
  events = drain(model);
  ASSERT_EQ(events.size(), 1U);
  EXPECT_EQ(events[0].kind, ModelEventKind::motion_refused);

  EXPECT_TRUE(model.unlock_protective_stop());
  EXPECT_FALSE(model.unlock_protective_stop());  // nothing left to unlock
  EXPECT_EQ(model.state().safety_mode, SafetyMode::normal);
  model.start_speedj(speedj);
  for (int k = 0; k < 50; ++k) model.step();
  EXPECT_GT(model.state().target.q_rad[0], held[0]);
}

TEST(ControllerModel, JointOverItsSpeedLimitRaisesAProtectiveStop) {
  ControllerModel model;
  const double limit = model.kinematics().model().qd_max_radps[2];
  SpeedjCommand speedj;
  speedj.qd_radps = {0.0, 0.0, limit * 1.1, 0.0, 0.0, 0.0};
  speedj.a_radps2 = 10.0;
  model.start_speedj(speedj);
  long cycles = 0;
  while (model.state().safety_mode == SafetyMode::normal) {
    model.step();
    ASSERT_LT(++cycles, 10000);
  }
  EXPECT_LE(std::abs(model.state().target.qd_radps[2]), limit);
  ModelEvent event;
  ASSERT_TRUE(model.pop_event(event));
  EXPECT_EQ(event.cause, ProtectiveStopCause::joint_speed_limit);
  EXPECT_EQ(event.joint, 2);
  EXPECT_GT(std::abs(event.value), limit);
}

TEST(ControllerModel, SpeedlTowardASingularityRaisesAProtectiveStop) {
  // Straight out from the base: the arm stretches until the elbow is straight, where the
  // joint speeds a constant TCP speed needs grow without bound.
  ControllerModel model;
  const Vec3 tcp = test::position_of(model.state().tcp_pose_target);
  const Vec3 outward = Vec3(tcp.x(), tcp.y(), 0.0).normalized();
  SpeedlCommand speedl;
  speedl.xd = {0.2 * outward.x(), 0.2 * outward.y(), 0.0, 0.0, 0.0, 0.0};
  speedl.a_mps2 = speedl.a_rot_radps2 = 1.0;
  speedl.t_s = 30.0;
  model.start_speedl(speedl);
  long cycles = 0;
  while (model.state().safety_mode == SafetyMode::normal) {
    model.step();
    ASSERT_LT(++cycles, 30 * 125);
    ASSERT_TRUE(math::all_finite(model.state().target.q_rad));
  }
  ModelEvent event;
  ASSERT_TRUE(model.pop_event(event));
  EXPECT_EQ(event.kind, ModelEventKind::protective_stop);
  EXPECT_TRUE(event.cause == ProtectiveStopCause::joint_speed_limit || event.cause == ProtectiveStopCause::singularity);
  // Stopped near full stretch (UR10 reach ≈ 1.3 m), not before.
  const double reach = (test::position_of(model.state().tcp_pose_target) - tcp).norm();
  EXPECT_GT(reach, 0.2);
  EXPECT_GT(model.kinematics().condition_number(model.state().target.q_rad), 10.0);
  EXPECT_TRUE(test::target_at_rest(model));
}

TEST(ControllerModel, RequestedProtectiveStopHaltsAMovingArm) {
  ControllerModel model;
  SpeedjCommand speedj;
  speedj.qd_radps = {0.5, 0.0, 0.0, 0.0, 0.0, 0.0};
  speedj.a_radps2 = 2.0;
  model.start_speedj(speedj);
  for (int k = 0; k < 50; ++k) model.step();
  model.trigger_protective_stop();
  model.step();
  EXPECT_TRUE(test::target_at_rest(model));
  const JointVector held = model.state().target.q_rad;
  for (int k = 0; k < 20; ++k) model.step();
  EXPECT_EQ(model.state().target.q_rad, held);
  EXPECT_EQ(model.state().safety_mode, SafetyMode::protective_stop);
}

// --- The safety configuration: one test per limit, each a category-2 stop (the arm decelerates).

struct SafetyStop {
  bool stopped{false};
  ModelEvent event{};
  double speed_at_stop_radps{0.0};   // the fastest joint when the stop was raised
  double largest_change_radps{0.0};  // the largest per-cycle change of a joint speed after it
  long cycles_moving_after{0};       // cycles until rest after the stop
};

double fastest_joint(const ControllerModel& model) {
  double m = 0.0;
  for (const double qd : model.state().target.qd_radps) m = std::max(m, std::abs(qd));
  return m;
}

/// Runs a started motion until a protective stop, then until rest.
SafetyStop run_into_safety_stop(ControllerModel& model, long max_cycles = 5000) {
  SafetyStop out;
  for (long k = 0; k < max_cycles && !out.stopped; ++k) {
    model.step();
    out.stopped = model.state().safety_mode == SafetyMode::protective_stop;
  }
  if (!out.stopped) return out;
  EXPECT_TRUE(model.pop_event(out.event));
  out.speed_at_stop_radps = fastest_joint(model);
  const double dt = model.cycle_period_s();
  JointVector previous = model.state().target.qd_radps;
  while (!test::target_at_rest(model) && out.cycles_moving_after < max_cycles) {
    model.step();
    ++out.cycles_moving_after;
    for (std::size_t i = 0; i < 6; ++i)
      out.largest_change_radps =
          std::max(out.largest_change_radps, std::abs(model.state().target.qd_radps[i] - previous[i]));
    previous = model.state().target.qd_radps;
    EXPECT_EQ(model.state().safety_mode, SafetyMode::protective_stop);
  }
  (void)dt;
  return out;
}

/// What a category-2 stop must look like: raised for `cause`, the arm then decelerating at the
/// configured rate (not halting in one cycle), reaching rest, motions refused until unlock.
void expect_category_2_stop(ControllerModel& model, const SafetyStop& stop, ProtectiveStopCause cause) {
  ASSERT_TRUE(stop.stopped) << describe(cause);
  EXPECT_EQ(stop.event.kind, ModelEventKind::protective_stop);
  EXPECT_EQ(stop.event.cause, cause) << describe(stop.event.cause);
  const double decel = model.config().safety.stop_deceleration_radps2;
  const double dt = model.cycle_period_s();
  EXPECT_GT(stop.speed_at_stop_radps, 0.0);
  EXPECT_LE(stop.largest_change_radps, decel * dt * (1.0 + 1e-9));
  const long expected = static_cast<long>(std::ceil(stop.speed_at_stop_radps / (decel * dt) - 1e-9));
  EXPECT_NEAR(static_cast<double>(stop.cycles_moving_after), static_cast<double>(expected), 1.0);
  EXPECT_GE(stop.cycles_moving_after, 2);  // decelerated, not halted within the cycle
  EXPECT_TRUE(test::target_at_rest(model));
  SpeedjCommand again;
  again.qd_radps = {0.1, 0.0, 0.0, 0.0, 0.0, 0.0};
  again.a_radps2 = 1.0;
  model.start_speedj(again);
  model.step();
  EXPECT_TRUE(test::target_at_rest(model));  // refused until unlock
  EXPECT_TRUE(model.unlock_protective_stop());
}

SimControllerConfig with_safety(const SafetyLimits& limits) {
  SimControllerConfig config;
  config.safety = limits;
  config.safety.stop_deceleration_radps2 = 2.0;  // slow enough to see the ramp
  return config;
}

SpeedlCommand speedl_at(const Vec3& v_mps, double a_mps2) {
  SpeedlCommand speedl;
  speedl.xd = {v_mps.x(), v_mps.y(), v_mps.z(), 0.0, 0.0, 0.0};
  speedl.a_mps2 = a_mps2;
  speedl.a_rot_radps2 = a_mps2;
  speedl.t_s = 10.0;
  return speedl;
}

TEST(SafetyLimits, TcpSpeedOverItsLimitDeceleratesTheArmToAProtectiveStop) {
  SafetyLimits limits;
  limits.tcp_speed_mps = 0.2;
  ControllerModel model(with_safety(limits));
  model.start_speedl(speedl_at(Vec3(0.3, 0.0, 0.0), 0.5));
  const SafetyStop stop = run_into_safety_stop(model);
  expect_category_2_stop(model, stop, ProtectiveStopCause::tcp_speed_limit);
  EXPECT_GT(stop.event.value, 0.2);
  EXPECT_LT(stop.event.value, 0.2 + 0.5 * model.cycle_period_s() + 1e-9);  // caught in its cycle
}

TEST(SafetyLimits, ElbowSpeedOverItsLimitDeceleratesTheArmToAProtectiveStop) {
  SafetyLimits limits;
  limits.elbow_speed_mps = 0.3;
  ControllerModel model(with_safety(limits));
  SpeedjCommand speedj;  // the shoulder swings the elbow at |a2|·q̇ (0.61 m per rad on a UR10)
  speedj.qd_radps = {0.0, 1.0, 0.0, 0.0, 0.0, 0.0};
  speedj.a_radps2 = 2.0;
  model.start_speedj(speedj);
  const SafetyStop stop = run_into_safety_stop(model);
  expect_category_2_stop(model, stop, ProtectiveStopCause::elbow_speed_limit);
  EXPECT_NEAR(stop.event.value, 0.3, 0.612 * 2.0 * model.cycle_period_s());
}

TEST(SafetyLimits, MomentumOverItsLimitDeceleratesTheArmToAProtectiveStop) {
  SafetyLimits limits;
  limits.momentum_kgmps = 1.0;  // 10 kg moving: trips at 0.1 m/s
  ControllerModel model(with_safety(limits));
  model.start_speedl(speedl_at(Vec3(0.0, 0.2, 0.0), 0.5));
  const SafetyStop stop = run_into_safety_stop(model);
  expect_category_2_stop(model, stop, ProtectiveStopCause::momentum_limit);
  EXPECT_GT(stop.event.value, 1.0);
}

TEST(SafetyLimits, PowerOverItsLimitDeceleratesTheArmToAProtectiveStop) {
  SafetyLimits limits;
  limits.power_W = 5.0;  // lifting 10 kg: m·g·v > 5 W above about 0.05 m/s
  ControllerModel model(with_safety(limits));
  model.start_speedl(speedl_at(Vec3(0.0, 0.0, 0.2), 0.5));
  const SafetyStop stop = run_into_safety_stop(model);
  expect_category_2_stop(model, stop, ProtectiveStopCause::power_limit);
  EXPECT_GT(stop.event.value, 5.0);
}

TEST(SafetyLimits, CrossingASafetyPlaneDeceleratesTheArmToAProtectiveStop) {
  ControllerModel probe;
  const double x0 = probe.state().tcp_pose_target[0];
  SafetyLimits limits;
  limits.planes[0] = SafetyPlane{Vec3(1.0, 0.0, 0.0), x0 + 0.01};  // 1 cm ahead in +x
  limits.plane_count = 1;
  ControllerModel model(with_safety(limits));
  model.start_speedl(speedl_at(Vec3(0.05, 0.0, 0.0), 0.5));
  const SafetyStop stop = run_into_safety_stop(model);
  expect_category_2_stop(model, stop, ProtectiveStopCause::safety_plane);
  EXPECT_EQ(stop.event.joint, 0);  // the plane's index
  EXPECT_GT(stop.event.value, 0.0);
  EXPECT_LT(stop.event.value, 0.05 * model.cycle_period_s() + 1e-9);
}

TEST(SafetyLimits, TheForceLimitCannotTripInFreeSpace) {
  // Without contact geometry the TCP force is zero (docs/SIMULATOR.md): even a tiny limit never trips.
  SafetyLimits limits;
  limits.tcp_force_N = 1e-6;
  ControllerModel model(with_safety(limits));
  model.start_speedl(speedl_at(Vec3(0.1, 0.0, 0.0), 0.5));
  for (int k = 0; k < 200; ++k) model.step();
  EXPECT_EQ(model.state().safety_mode, SafetyMode::normal);
}

TEST(SafetyLimits, OffByDefaultAndTheFactoryPresetHasAControllersLimits) {
  const SafetyLimits off;
  EXPECT_TRUE(std::isinf(off.tcp_speed_mps));
  EXPECT_EQ(off.plane_count, 0U);
  const SafetyLimits preset = SafetyLimits::factory_preset();
  EXPECT_EQ(preset.tcp_speed_mps, 1.5);
  EXPECT_EQ(preset.tcp_force_N, 150.0);
  EXPECT_EQ(preset.power_W, 300.0);
  EXPECT_EQ(preset.momentum_kgmps, 25.0);
  EXPECT_EQ(preset.elbow_speed_mps, 1.5);
  SafetyLimits bad;
  bad.tcp_speed_mps = 0.0;
  SimControllerConfig config;
  config.safety = bad;
  EXPECT_THROW(ControllerModel{config}, std::invalid_argument);
}

TEST(ControllerModel, PowerAndBrakesGateMotion) {
  SimControllerConfig config;
  config.initial_robot_mode = RobotMode::power_off;
  ControllerModel model(config);
  EXPECT_EQ(model.state().joint_modes[0], JointMode::power_off);
  EXPECT_FALSE(model.motion_allowed());
  EXPECT_FALSE(model.release_brakes());
  SpeedjCommand speedj;
  speedj.qd_radps = {0.1, 0.0, 0.0, 0.0, 0.0, 0.0};
  speedj.a_radps2 = 1.0;
  model.start_speedj(speedj);
  for (int k = 0; k < 10; ++k) model.step();
  EXPECT_EQ(model.state().target.q_rad, config.initial_q_rad);

  EXPECT_TRUE(model.power_on());
  EXPECT_EQ(model.state().robot_mode, RobotMode::idle);
  EXPECT_FALSE(model.motion_allowed());
  EXPECT_TRUE(model.release_brakes());
  EXPECT_EQ(model.state().robot_mode, RobotMode::running);
  EXPECT_TRUE(model.motion_allowed());
  model.start_speedj(speedj);
  for (int k = 0; k < 10; ++k) model.step();
  EXPECT_NE(model.state().target.q_rad, config.initial_q_rad);
  EXPECT_TRUE(model.power_off());
  EXPECT_TRUE(test::target_at_rest(model));
  EXPECT_EQ(model.state().robot_mode, RobotMode::power_off);
}

TEST(ControllerModel, MovelToAnUnreachablePoseIsReportedAndDoesNotMove) {
  ControllerModel model;
  MovelCommand movel;
  movel.pose = {3.0, 0.0, 0.5, 0.0, 3.14, 0.0};  // 3 m away: out of reach
  model.start_movel(movel);
  EXPECT_TRUE(model.motion_returned());
  ModelEvent event;
  ASSERT_TRUE(model.pop_event(event));
  EXPECT_EQ(event.kind, ModelEventKind::unreachable);
  model.step();
  EXPECT_EQ(model.state().target.q_rad, model.config().initial_q_rad);
}

/// A fixed scenario touching every generator, with encoder noise.
std::vector<ControllerState> run_scenario(std::uint64_t seed) {
  SimControllerConfig config;
  config.encoder_noise_rad = 1e-4;
  config.seed = seed;
  ControllerModel model(config);
  std::vector<ControllerState> states;
  auto run = [&](int cycles) {
    for (int k = 0; k < cycles; ++k) {
      model.step();
      states.push_back(model.state());
    }
  };
  SpeedlCommand speedl;
  speedl.xd = {0.05, -0.02, 0.03, 0.0, 0.0, 0.1};
  speedl.a_mps2 = speedl.a_rot_radps2 = 0.5;
  speedl.t_s = 0.5;
  model.start_speedl(speedl);
  run(60);
  MovelCommand movel;
  movel.pose = model.target_tcp_pose();
  movel.pose[2] += 0.05;
  model.start_movel(movel);
  run(150);
  MovejCommand movej;
  movej.q_rad = config.initial_q_rad;
  model.start_movej(movej);
  run(150);
  ServojCommand servoj;
  servoj.q_rad = config.initial_q_rad;
  servoj.q_rad[3] += 0.02;
  model.start_servoj(servoj);
  run(50);
  return states;
}

TEST(ControllerModel, DeterministicForAGivenSeed) {
  const auto a = run_scenario(42);
  const auto b = run_scenario(42);
  const auto c = run_scenario(43);
  ASSERT_EQ(a.size(), b.size());
  bool c_differs = false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(std::memcmp(&a[k].target, &b[k].target, sizeof(JointState)), 0) << k;
    ASSERT_EQ(std::memcmp(&a[k].actual, &b[k].actual, sizeof(JointState)), 0) << k;
    ASSERT_EQ(std::memcmp(a[k].tcp_pose_actual.data(), b[k].tcp_pose_actual.data(), sizeof(a[k].tcp_pose_actual)), 0);
    ASSERT_EQ(std::memcmp(a[k].tcp_speed_target.data(), b[k].tcp_speed_target.data(), sizeof(a[k].tcp_speed_target)),
              0);
    c_differs = c_differs || a[k].actual.q_rad != c[k].actual.q_rad;
    ASSERT_EQ(a[k].target.q_rad, c[k].target.q_rad);  // noise touches only the actual state
  }
  EXPECT_TRUE(c_differs);
}

TEST(ControllerModel, ACopyMidMotionGoesOnIdentically) {
  ControllerModel model;
  SpeedlCommand speedl;
  speedl.xd = {0.05, 0.02, -0.03, 0.0, 0.1, 0.0};
  speedl.a_mps2 = speedl.a_rot_radps2 = 0.5;
  speedl.t_s = 1.0;
  model.start_speedl(speedl);
  for (int k = 0; k < 20; ++k) model.step();
  ControllerModel copy = model;
  for (int k = 0; k < 100; ++k) {
    model.step();
    copy.step();
    ASSERT_EQ(std::memcmp(&model.state().target, &copy.state().target, sizeof(JointState)), 0);
  }
}

TEST(ControllerModel, StepAllocatesNothing) {
  SimControllerConfig config;
  config.encoder_noise_rad = 1e-5;
  ControllerModel model(config);
  SpeedlCommand speedl;
  speedl.xd = {0.05, 0.05, 0.0, 0.0, 0.0, 0.05};
  speedl.a_mps2 = speedl.a_rot_radps2 = 1.0;
  speedl.t_s = 0.004;
  MovelCommand movel;
  movel.pose = model.target_tcp_pose();
  movel.pose[0] += 0.03;
  const long before = g_allocations.load();
  for (int k = 0; k < 200; ++k) {
    if (k % 2 == 0) model.start_speedl(speedl);
    model.step();
  }
  model.start_movel(movel);
  for (int k = 0; k < 200; ++k) model.step();
  EXPECT_EQ(g_allocations.load() - before, 0);
}

TEST(ControllerModel, ToolPathsTcpChangesAndHistoryAllocateNothing) {
  ControllerModel model;
  math::UrPoseVector start = model.target_tcp_pose();
  MovepCommand movep{start, 1.0, 0.1, 0.01};
  movep.pose[1] += 0.02;
  MovecCommand movec{};
  movec.via = start;
  movec.via[0] += 0.01;
  movec.via[1] += 0.03;
  movec.to = start;
  movec.to[1] += 0.04;
  const long before = g_allocations.load();
  model.set_tcp_offset(math::Pose{Vec3(0.0, 0.0, 0.01), math::Mat3::Identity()});
  model.start_movep(movep);
  for (int k = 0; k < 100; ++k) model.step();
  model.start_movec(movec);
  JointVector q{};
  for (int k = 0; k < 300; ++k) {
    model.step();
    (void)model.actual_joint_positions_back(10, q);
    (void)model.target_waypoint();
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
}

}  // namespace
}  // namespace urteleop::sim
