// SetpointEcho: the program's echo gives set-point age and device -> robot, and the cycle times
// break the latter down (docs/PERFORMANCE.md, "Where device to robot goes").

#include "urteleop/teleop/setpoint_echo.hpp"

#include "urteleop/ur/control_program.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace urteleop::teleop {
namespace {

constexpr std::int64_t kEchoMs = 1'000'000;

// A streaming state package: the program applied `applied`, arriving at `received_ns`.
ur::RobotState echo_state(std::uint64_t sequence, std::int32_t applied, double controller_s, std::int64_t received_ns) {
  ur::RobotState s;
  s.sequence = sequence;
  s.program_running = true;
  s.program_status = static_cast<std::int32_t>(ur::ProgramStatus::streaming);
  s.applied_sequence = applied;
  s.controller_time_s = controller_s;
  s.receive_time_ns = received_ns;
  return s;
}

TEST(SetpointEcho, TheBreakdownAddsUpToDeviceToRobot) {
  SetpointEcho echo;
  // State 1 arrives at 100 ms; the cycle wakes 50 us later, waits 300 us for a sample produced
  // 10 us before it reads, sends 40 us later; state 2 (8 ms on) shows the set-point applied.
  const std::int64_t t0 = 100 * kEchoMs;
  echo.state(echo_state(1, 0, 1.0, t0));
  const CycleTimes times{t0, t0 + 50'000, t0 + 350'000, t0 + 340'000, t0 + 390'000};
  echo.sent(7, times.sent_ns, times.sample_ns);
  echo.cycle(times);
  echo.state(echo_state(2, 7, 1.008, t0 + 8 * kEchoMs));
  const SetpointEchoFigures f = echo.figures();
  EXPECT_EQ(f.robot_cycles, 2U);
  EXPECT_NEAR(f.state_to_cycle.p50_s, 50e-6, 2e-6);
  EXPECT_NEAR(f.sample_wait.p50_s, 300e-6, 10e-6);
  EXPECT_NEAR(f.sample_age.p50_s, 10e-6, 1e-6);
  EXPECT_NEAR(f.read_to_send.p50_s, 40e-6, 2e-6);
  EXPECT_EQ(f.sample_at_state.max_s, 0.0);  // produced after the state arrived
  EXPECT_NEAR(f.device_to_robot.max_s, 8e-3 - 340e-6, 1e-9);
  EXPECT_NEAR(f.setpoint_age.max_s + f.sample_age.max_s + f.read_to_send.max_s, f.device_to_robot.max_s, 1e-9);
}

TEST(SetpointEcho, AStatePackageIsDueByTheLeastTripSeen) {
  SetpointEcho echo;
  const std::int64_t t0 = 5'000 * kEchoMs;
  // Nothing seen yet: due when it came.
  EXPECT_EQ(echo.due_ns(echo_state(1, 0, 0.000, t0)), t0);
  echo.state(echo_state(1, 0, 0.000, t0));
  // 1.5 ms late (a controller making up a stall): due 1.5 ms before it came.
  EXPECT_EQ(echo.due_ns(echo_state(2, 0, 0.002, t0 + 3'500'000)), t0 + 2 * kEchoMs);
  // Quicker than any before: due when it came, never later.
  EXPECT_EQ(echo.due_ns(echo_state(2, 0, 0.002, t0 + 1'900'000)), t0 + 1'900'000);
  // A clock that is not one: when it came.
  EXPECT_EQ(echo.due_ns(echo_state(2, 0, -1.0, t0 + 3'500'000)), t0 + 3'500'000);
  EXPECT_EQ(echo.due_ns(echo_state(2, 0, std::nan(""), t0 + 3'500'000)), t0 + 3'500'000);
}

// A 2 ms controller whose packages arrive on time (t0 + controller time), each answered 100 us
// after it came, up to package `until` (controller time (until - 1) * 2 ms).
struct EchoRun {
  SetpointEcho echo;
  std::int64_t t0 = 7'000 * kEchoMs;
  std::int32_t next_sequence = 1;
  double previous_s = -1.0;
  std::int64_t previous_ns = 0;
  std::uint64_t package = 0;

  void state(double controller_s, std::int64_t received_ns, ur::ProgramStatus status) {
    ur::RobotState s = echo_state(++package, next_sequence - 1, controller_s, received_ns);
    s.program_status = static_cast<std::int32_t>(status);
    if (previous_s >= 0.0) {
      s.previous_controller_time_s = previous_s;
      s.previous_receive_time_ns = previous_ns;
    }
    previous_s = controller_s;
    previous_ns = received_ns;
    echo.state(s);
  }
  void answer(std::int64_t sent_ns) { echo.sent(next_sequence++, sent_ns, sent_ns - 200'000); }
  void on_time(int packages) {
    for (int k = 0; k < packages; ++k) {
      const double c = static_cast<double>(package) * 0.002;
      const std::int64_t at = t0 + static_cast<std::int64_t>(package) * 2 * kEchoMs;
      answer(at + 100'000);  // the cycle answers before it hands the package to the echo
      state(c, at, ur::ProgramStatus::streaming);
    }
  }
  double next_controller_s() const { return static_cast<double>(package) * 0.002; }
  std::int64_t next_due_ns() const { return t0 + static_cast<std::int64_t>(package) * 2 * kEchoMs; }
};

TEST(SetpointEcho, AMissAfterAStateOverHalfACycleLateIsTheStates) {
  EchoRun run;
  run.on_time(5);
  // The next package comes 1.5 ms late and is answered at once; the program missed it.
  const double late_s = run.next_controller_s();
  const std::int64_t late_at = run.next_due_ns() + 1'500'000;
  run.answer(late_at + 50'000);
  run.state(late_s, late_at, ur::ProgramStatus::streaming);
  run.state(late_s + 0.002, late_at + 600'000, ur::ProgramStatus::extrapolating);
  const SetpointEchoFigures f = run.echo.figures();
  EXPECT_EQ(f.robot_cycles_without_setpoint, 1U);
  EXPECT_EQ(f.without_setpoint_causes.state_late, 1U);
  EXPECT_EQ(f.without_setpoint_causes.answer_not_taken, 0U);
  EXPECT_EQ(f.without_setpoint_causes.answer_late, 0U);
}

TEST(SetpointEcho, AMissAfterAnAnswerInTimeIsNotTheClients) {
  EchoRun run;
  run.on_time(5);
  const double c = run.next_controller_s();
  const std::int64_t at = run.next_due_ns();
  run.answer(at + 300'000);
  run.state(c, at, ur::ProgramStatus::streaming);
  run.state(c + 0.002, at + 2 * kEchoMs, ur::ProgramStatus::extrapolating);
  const MissedSetpointCauses causes = run.echo.figures().without_setpoint_causes;
  EXPECT_EQ(causes.answer_not_taken, 1U);
  EXPECT_EQ(causes.state_late + causes.answer_late, 0U);
}

TEST(SetpointEcho, AMissAfterALateAnswerOrNoneIsTheClients) {
  EchoRun run;
  run.on_time(5);
  // Answered 1.2 ms after the package came on time.
  double c = run.next_controller_s();
  std::int64_t at = run.next_due_ns();
  run.state(c, at, ur::ProgramStatus::streaming);
  run.answer(at + 1'200'000);
  run.state(c + 0.002, at + 2 * kEchoMs, ur::ProgramStatus::extrapolating);
  // Not answered at all.
  run.on_time(3);
  c = run.next_controller_s();
  at = run.next_due_ns();
  run.state(c, at, ur::ProgramStatus::streaming);
  run.state(c + 0.002, at + 2 * kEchoMs, ur::ProgramStatus::extrapolating);
  const MissedSetpointCauses causes = run.echo.figures().without_setpoint_causes;
  EXPECT_EQ(causes.answer_late, 2U);
  EXPECT_EQ(causes.state_late + causes.answer_not_taken, 0U);
}

TEST(SetpointEcho, AMissAfterACycleWhosePackageNeverCameIsTheStates) {
  EchoRun run;
  run.on_time(5);
  // The package of one cycle never comes: the next one follows its predecessor by two cycles.
  const double c = run.next_controller_s() + 0.002;
  run.state(c, run.next_due_ns() + 2 * kEchoMs, ur::ProgramStatus::extrapolating);
  EXPECT_EQ(run.echo.figures().without_setpoint_causes.state_late, 1U);
}

TEST(SetpointEcho, AMissWithNothingToJudgeByIsCountedAgainstTheClient) {
  SetpointEcho echo;
  ur::RobotState s = echo_state(1, 0, 1.0, 10 * kEchoMs);
  s.program_status = static_cast<std::int32_t>(ur::ProgramStatus::extrapolating);
  echo.state(s);  // no package before it
  ur::RobotState odd = echo_state(2, 0, 1.002, 12 * kEchoMs);
  odd.program_status = static_cast<std::int32_t>(ur::ProgramStatus::extrapolating);
  odd.previous_receive_time_ns = 10 * kEchoMs;
  odd.previous_controller_time_s = std::nan("");  // a clock that is not one
  echo.state(odd);
  const SetpointEchoFigures f = echo.figures();
  EXPECT_EQ(f.robot_cycles_without_setpoint, 2U);
  EXPECT_EQ(f.without_setpoint_causes.answer_late, 2U);
}

TEST(SetpointEcho, LatenessIsArrivalBehindTheControllersClockAboveTheLeast) {
  SetpointEcho echo;
  const std::int64_t t0 = 5'000 * kEchoMs;
  echo.state(echo_state(1, 0, 0.000, t0));
  echo.state(echo_state(2, 0, 0.008, t0 + 8 * kEchoMs + 300'000));  // 0.3 ms late
  echo.state(echo_state(3, 0, 0.016, t0 + 16 * kEchoMs));
  // A restarted controller (its clock back at 0) starts afresh rather than counting seconds late.
  echo.state(echo_state(4, 0, 0.000, t0 + 3'000 * kEchoMs));
  echo.state(echo_state(5, 0, 0.008, t0 + 3'008 * kEchoMs + 100'000));
  const SetpointEchoFigures f = echo.figures();
  EXPECT_EQ(f.state_lateness.count, 5U);
  EXPECT_NEAR(f.state_lateness.max_s, 300e-6, 10e-6);
  EXPECT_EQ(f.state_lateness.min_s, 0.0);
}

TEST(SetpointEcho, AControllerClockThatIsNoneCountsNoLatenessAndNeverOverflows) {
  SetpointEcho echo;
  // Packages that come before their controller clock (a negative offset, as in the first test),
  // then clocks no controller has: negative, beyond 31 years, NaN, infinite.
  echo.state(echo_state(1, 0, 1.0, 100 * kEchoMs));
  echo.state(echo_state(2, 0, -1.0, 108 * kEchoMs));
  echo.state(echo_state(3, 0, 1e300, 116 * kEchoMs));
  echo.state(echo_state(4, 0, std::nan(""), 124 * kEchoMs));
  echo.state(echo_state(5, 0, INFINITY, 132 * kEchoMs));
  echo.state(echo_state(6, 0, 1.008, 108 * kEchoMs));
  const SetpointEchoFigures f = echo.figures();
  EXPECT_EQ(f.state_lateness.count, 2U);  // the two real clocks only
  EXPECT_EQ(f.state_lateness.max_s, 0.0);
}

}  // namespace
}  // namespace urteleop::teleop
