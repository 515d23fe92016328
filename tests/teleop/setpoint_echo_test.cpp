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
