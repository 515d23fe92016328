// The teleoperation core's acceptance, in virtual time against the in-process simulator:
// UR10, CB3 timing (125 Hz control), the five motions of the paper's Table 2 and a random one.

#include "urteleop/device/profiles.hpp"
#include "urteleop/experiments/paper.hpp"
#include "urteleop/experiments/virtual_run.hpp"
#include "urteleop/math/lie.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace urteleop::experiments {
namespace {

constexpr double kAcceptancePeriod = 0.008;

const char* const kMotions[] = {
    "line", "curve,speed=slow", "curve,speed=fast", "polyline,speed=slow", "polyline,speed=fast", "random,seed=3"};

struct MotionRun {
  VirtualRunResult result;
  double motion_duration_s{0.0};
};

MotionRun run_motion(const std::string& motion, teleop::ControllerKind controller,
                     const device::ScriptedTiming& timing = {}, double settle_s = 2.0,
                     ur::Transport transport = ur::Transport::scripts, bool filter_target = true) {
  auto profile = device::make_profile(motion);
  MotionRun run;
  run.motion_duration_s = profile->duration_s();
  device::ScriptedOperator op(std::move(profile), timing);
  VirtualRunConfig config;
  config.teleop.period_s = kAcceptancePeriod;
  config.teleop.mapping.clutch_buttons = 0;
  config.teleop.controller = controller;
  config.teleop.target_filter.enabled = filter_target;
  config.duration_s = run.motion_duration_s + settle_s;
  config.transport = transport;
  run.result = run_virtual(op, config);
  return run;
}

double speed(const std::array<double, 6>& twist) { return std::hypot(twist[0], twist[1], twist[2]); }

// The feedback controller's acceptance holds over both transports: a script per command, and
// set-points to the control program through the simulated RTDE registers.
class AcceptanceOverTransport : public ::testing::TestWithParam<ur::Transport> {};

TEST_P(AcceptanceOverTransport, FeedbackEndsOnTheTargetWithoutStopsOrExcessAcceleration) {
  for (const char* motion : kMotions) {
    SCOPED_TRACE(motion);
    const MotionRun run = run_motion(motion, teleop::ControllerKind::feedback, {}, 2.0, GetParam());
    if (GetParam() == ur::Transport::program) {
      EXPECT_EQ(run.result.program_uploads, 1U);  // one program for the whole run
      EXPECT_GT(run.result.setpoints_sent, run.result.records.size() / 2);
    }
    const auto& s = run.result.summary;
    EXPECT_LT(s.final_error_mm, 0.1);
    EXPECT_LT(s.final_error_rad, 0.002);
    EXPECT_EQ(run.result.protective_stops, 0U);
    EXPECT_EQ(run.result.final_state, teleop::SupervisorState::teleoperating);
    const teleop::FeedbackControllerConfig limits;
    const telemetry::CycleRecord* previous = nullptr;
    for (const telemetry::CycleRecord& r : run.result.records) {
      ASSERT_EQ(r.command_kind, static_cast<std::uint8_t>(ur::CommandKind::speedl)) << r.cycle;
      if (previous != nullptr) {
        // Commanded acceleration never above the limit.
        const double dv = std::hypot(r.command[0] - previous->command[0], r.command[1] - previous->command[1],
                                     r.command[2] - previous->command[2]);
        EXPECT_LE(dv / kAcceptancePeriod, limits.acceleration_mps2 * (1 + 1e-9)) << r.cycle;
        // No stop during motion: while the target moves, so does the arm.
        if (speed(r.target_twist) > 0.01) {
          EXPECT_GT(speed(r.actual_twist), 0.001) << r.cycle;
        }
      }
      previous = &r;
    }
  }
}

TEST(Acceptance, SpeedlOnlyDriftsByMillimetresGrowingWithSpeedAndSharpness) {
  // The paper's speedl stream at 100 Hz from a real hand: sample noise and rate jitter.
  device::ScriptedTiming hand;
  hand.jitter = 0.05;
  hand.noise_m = 0.00005;
  hand.rot_noise_rad = 0.0002;
  double drift[6] = {};
  for (int i = 0; i < 6; ++i) {
    // The paper's stream: the raw target, no target filter.
    const MotionRun run =
        run_motion(kMotions[i], teleop::ControllerKind::paper_speedl_only, hand, 2.0, ur::Transport::scripts, false);
    drift[i] = run.result.summary.final_error_mm;
    EXPECT_GT(drift[i], 0.5) << kMotions[i];
    EXPECT_EQ(run.result.protective_stops, 0U);
  }
  EXPECT_GT(drift[2], 2 * drift[1]);  // curve: fast drifts more than slow
  EXPECT_GT(drift[4], 2 * drift[3]);  // polyline: fast drifts more than slow
  EXPECT_GT(drift[4], drift[2]);      // sharp corners drift more than a smooth curve
  // The feedback controller stays within 0.1 mm of the (noisy) target's reach on the same input.
  for (int i = 0; i < 6; ++i) {
    const MotionRun fb = run_motion(kMotions[i], teleop::ControllerKind::feedback, hand);
    EXPECT_LT(fb.result.summary.final_error_mm, drift[i]) << kMotions[i];
  }
}

TEST(Acceptance, PaperControllerCorrectsEveryNCycles) {
  const MotionRun run = run_motion("random,seed=3", teleop::ControllerKind::paper);
  const int n = teleop::PaperControllerConfig{}.correction_every_cycles;
  std::vector<std::uint64_t> corrections;
  for (const telemetry::CycleRecord& r : run.result.records) {
    if (r.correction) {
      corrections.push_back(r.cycle);
      EXPECT_EQ(r.command_kind, static_cast<std::uint8_t>(ur::CommandKind::movel));
    }
  }
  ASSERT_GE(corrections.size(), 2U);
  // The first after N streamed cycles; the next N streamed cycles after the correction arrived.
  EXPECT_EQ(corrections[0], static_cast<std::uint64_t>(n - 1));  // cycles count from 0
  EXPECT_GE(corrections[1] - corrections[0], static_cast<std::uint64_t>(n));
}

// Faults: each ends with the arm stopped and the state reported; resuming needs the operator.
struct FaultRun {
  VirtualRunResult result;
  double speed_at(double t) const {
    for (const telemetry::CycleRecord& r : result.records) {
      if (r.time_s >= t) return speed(r.actual_twist);
    }
    return -1.0;
  }
  std::uint8_t state_at(double t) const {
    for (const telemetry::CycleRecord& r : result.records) {
      if (r.time_s >= t) return r.state;
    }
    return 255;
  }
};

FaultRun run_with_fault(const VirtualFaults& faults, const std::string& clutch,
                        ur::Transport transport = ur::Transport::scripts) {
  device::ParamList params;
  auto profile = device::make_profile("random,seed=5,duration=12");
  device::ScriptedOperator op(std::move(profile), {}, device::parse_button_intervals("clutch", clutch));
  VirtualRunConfig config;
  config.teleop.period_s = kAcceptancePeriod;
  config.teleop.controller = teleop::ControllerKind::feedback;
  config.duration_s = 12.0;
  config.faults = faults;
  config.transport = transport;
  return {run_virtual(op, config)};
}

constexpr auto kStaleDevice = static_cast<std::uint8_t>(teleop::SupervisorState::device_stale);
constexpr auto kStaleRobot = static_cast<std::uint8_t>(teleop::SupervisorState::robot_stale);
constexpr auto kNotReady = static_cast<std::uint8_t>(teleop::SupervisorState::robot_not_ready);
constexpr auto kTeleoperating = static_cast<std::uint8_t>(teleop::SupervisorState::teleoperating);
constexpr auto kDeviceGap = static_cast<std::uint8_t>(teleop::SupervisorState::device_gap);
constexpr auto kRobotGap = static_cast<std::uint8_t>(teleop::SupervisorState::robot_gap);

TEST_P(AcceptanceOverTransport, StaleDeviceStopsTheArm) {
  VirtualFaults faults;
  faults.device_stall_at_s = 4.0;
  faults.device_resume_at_s = 5.0;
  const FaultRun run = run_with_fault(faults, "0-6+7-12", GetParam());
  EXPECT_EQ(run.state_at(4.01), kDeviceGap);    // ridden out for device_timeout_s (0.1 s) ...
  EXPECT_EQ(run.state_at(4.11), kStaleDevice);  // ... then stopped
  EXPECT_LT(run.speed_at(4.9), 1e-6);           // stopped
  EXPECT_EQ(run.state_at(5.5), kStaleDevice);   // device back, clutch still held: still stopped
  EXPECT_LT(run.speed_at(5.9), 1e-6);
  EXPECT_EQ(run.state_at(7.5), kTeleoperating);  // re-engaged
}

TEST_P(AcceptanceOverTransport, RobotDisconnectStopsAndResumesOnlyAfterReengage) {
  VirtualFaults faults;
  faults.disconnect_at_s = 3.0;
  faults.reconnect_at_s = 4.0;
  const FaultRun run = run_with_fault(faults, "0-6+7-12", GetParam());
  EXPECT_EQ(run.state_at(3.01), kRobotGap);
  EXPECT_EQ(run.state_at(3.11), kStaleRobot);
  EXPECT_EQ(run.state_at(5.0), kStaleRobot);  // reconnected, but the operator has not re-engaged
  // Scripts: speedl's t ran out. Program: no fresh set-point, so the program stopped the arm.
  EXPECT_LT(run.speed_at(5.0), 1e-6);
  EXPECT_EQ(run.state_at(7.5), kTeleoperating);
  EXPECT_GT(run.speed_at(8.0), 1e-4);  // and the arm follows again
  if (GetParam() == ur::Transport::program) {
    EXPECT_EQ(run.result.program_uploads, 2U);  // the program ended with the stream: uploaded on re-engage
  }
}

// Gaps shorter than the timeouts: the run goes on by itself, nothing stops, nothing jumps.
TEST_P(AcceptanceOverTransport, ShortDeviceAndRobotGapsAreRiddenOutAndCounted) {
  VirtualFaults faults;
  faults.device_stall_at_s = 4.0;
  faults.device_resume_at_s = 4.06;
  faults.disconnect_at_s = 6.0;
  faults.reconnect_at_s = 6.05;
  const FaultRun run = run_with_fault(faults, "0-12", GetParam());
  EXPECT_EQ(run.state_at(4.03), kDeviceGap);
  EXPECT_EQ(run.state_at(4.2), kTeleoperating);
  EXPECT_EQ(run.state_at(6.03), kRobotGap);
  EXPECT_EQ(run.state_at(6.2), kTeleoperating);
  EXPECT_EQ(run.result.final_state, teleop::SupervisorState::teleoperating);
  const telemetry::RunSummary& s = run.result.summary;
  EXPECT_EQ(s.device_gaps, 1U);
  // From the last cycle with fresh data (3.992, 5.992) to the last one without (4.056, 6.048).
  EXPECT_NEAR(s.longest_device_gap_s, 0.064, 1e-9);
  EXPECT_EQ(s.robot_gaps, 1U);
  EXPECT_NEAR(s.longest_robot_gap_s, 0.056, 1e-9);
  const telemetry::CycleRecord* previous = nullptr;
  for (const telemetry::CycleRecord& r : run.result.records) {
    ASSERT_NE(r.command_kind, static_cast<std::uint8_t>(ur::CommandKind::stopl)) << r.time_s;
    if (previous != nullptr && r.time_s > 3.9 && r.time_s < 6.5) {
      // The target never jumps: at most its speed limit times a period.
      const double step =
          std::hypot(r.target_pose[0] - previous->target_pose[0], r.target_pose[1] - previous->target_pose[1],
                     r.target_pose[2] - previous->target_pose[2]);
      EXPECT_LE(step, 0.25 * kAcceptancePeriod * (1 + 1e-9)) << r.time_s;
    }
    previous = &r;
  }
  EXPECT_EQ(run.result.protective_stops, 0U);
}

TEST_P(AcceptanceOverTransport, ProtectiveStopPausesTeleoperation) {
  VirtualFaults faults;
  faults.protective_stop_at_s = 3.0;
  faults.unlock_at_s = 4.0;
  const FaultRun run = run_with_fault(faults, "0-6+7-12", GetParam());
  EXPECT_EQ(run.state_at(3.05), kNotReady);
  EXPECT_LT(run.speed_at(3.5), 1e-6);
  EXPECT_EQ(run.state_at(5.0), kNotReady);
  EXPECT_EQ(run.state_at(7.5), kTeleoperating);
  EXPECT_GE(run.result.protective_stops, 1U);
}

TEST_P(AcceptanceOverTransport, DeterministicForAGivenSeed) {
  const MotionRun a = run_motion("random,seed=9", teleop::ControllerKind::feedback, {}, 2.0, GetParam());
  const MotionRun b = run_motion("random,seed=9", teleop::ControllerKind::feedback, {}, 2.0, GetParam());
  ASSERT_EQ(a.result.records.size(), b.result.records.size());
  for (std::size_t i = 0; i < a.result.records.size(); ++i) {
    ASSERT_EQ(a.result.records[i].actual_pose, b.result.records[i].actual_pose) << i;
  }
}

std::string acceptance_transport_name(const ::testing::TestParamInfo<ur::Transport>& info) {
  return std::string(ur::to_string(info.param));
}

INSTANTIATE_TEST_SUITE_P(Transports, AcceptanceOverTransport,
                         ::testing::Values(ur::Transport::scripts, ur::Transport::program), acceptance_transport_name);

// The smoothness and accuracy targets of the feedback controller (docs/EXPERIMENTS.md, "Targets"):
// the six compared motions with the paper experiment's realistic hand, each controller series at
// its own rate, over both transports. Prints the figures the docs quote.
struct TargetCase {
  sim::ControllerSeries series;
  ur::Transport transport;
};

class FeedbackTargets : public ::testing::TestWithParam<TargetCase> {};

TEST_P(FeedbackTargets, MeetTheAccuracyAndSmoothnessTargetsOnEveryMotion) {
  PaperOptions options;
  options.series = GetParam().series;
  options.transport = GetParam().transport;
  // The tuned set (docs/EXPERIMENTS.md): per-axis limits whose norms stay inside the mapping's
  // speed and the controller's acceleration, and the acceleration lead.
  options.target_filter_linear = {0.14, 0.5, 6.0};
  options.feedforward_lead_s = 0.006;
  const double rate_hz = options.series == sim::ControllerSeries::cb3 ? 125.0 : 500.0;
  const double acceleration_limit = teleop::FeedbackControllerConfig{}.acceleration_mps2;
  for (const MotionSpec& motion : compared_motions()) {
    SCOPED_TRACE(motion.name);
    const TrackingMetrics m = run_teleop(motion, teleop::ControllerKind::feedback, rate_hz, options).metrics;
    std::printf("%-4s %-8s %-16s final %.4f mm %.4f mrad  rms %.3f mm  peak acc %.3f m/s2  peak jerk %.1f m/s3\n",
                options.series == sim::ControllerSeries::cb3 ? "cb3" : "e",
                options.transport == ur::Transport::program ? "program" : "scripts", motion.name.c_str(),
                m.final_error_mm, m.final_error_mrad, m.rms_error_mm, m.peak_acceleration_mps2, m.peak_jerk_mps3);
    EXPECT_LT(m.final_error_mm, 0.1);
    EXPECT_LT(m.final_error_mrad, 1.0);
    EXPECT_LT(m.rms_error_mm, 0.5);
    EXPECT_LE(m.peak_jerk_mps3, 30.0);
    EXPECT_LE(m.peak_acceleration_mps2, acceleration_limit * (1 + 1e-9));
    EXPECT_EQ(m.protective_stops, 0U);
  }
}

std::string feedback_target_name(const ::testing::TestParamInfo<TargetCase>& info) {
  return std::string(info.param.series == sim::ControllerSeries::cb3 ? "cb3" : "e") + "_" +
         (info.param.transport == ur::Transport::program ? "program" : "scripts");
}

INSTANTIATE_TEST_SUITE_P(SeriesAndTransports, FeedbackTargets,
                         ::testing::Values(TargetCase{sim::ControllerSeries::cb3, ur::Transport::program},
                                           TargetCase{sim::ControllerSeries::e_series, ur::Transport::program},
                                           TargetCase{sim::ControllerSeries::cb3, ur::Transport::scripts},
                                           TargetCase{sim::ControllerSeries::e_series, ur::Transport::scripts}),
                         feedback_target_name);

}  // namespace
}  // namespace urteleop::experiments
