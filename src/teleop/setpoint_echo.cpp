#include "urteleop/teleop/setpoint_echo.hpp"

#include "urteleop/ur/control_program.hpp"

#include <algorithm>
#include <cmath>

namespace urteleop::teleop {

namespace {
constexpr std::int64_t kClockJumpNs = 1'000'000'000;
constexpr double kMaxControllerTime_s = 1e9;
}  // namespace

void SetpointEcho::sent(std::int32_t sequence, std::int64_t sent_ns, std::int64_t sample_ns) noexcept {
  ring_[static_cast<std::uint32_t>(sequence) % kRing] = {sequence, sent_ns, sample_ns};
  last_sent_ = sequence;
  any_sent_ = true;
}

void SetpointEcho::cycle(const CycleTimes& t) noexcept {
  state_to_cycle_.record_ns(t.woke_ns - t.state_received_ns);
  sample_wait_.record_ns(t.read_ns - t.woke_ns);
  sample_age_.record_ns(t.read_ns - t.sample_ns);
  read_to_send_.record_ns(t.sent_ns - t.read_ns);
  sample_at_state_.record_ns(t.state_received_ns - t.sample_ns);  // negative (a newer sample) counts 0
}

namespace {
// A controller clock outside 0..1e9 s (about 31 years of uptime) is not one: no lateness then,
// and none of the differences below can overflow.
bool plausible_time(double controller_time_s) noexcept {
  return controller_time_s >= 0.0 && controller_time_s <= kMaxControllerTime_s;
}
bool plausible_clock(const ur::RobotState& state) noexcept { return plausible_time(state.controller_time_s); }
std::int64_t to_ns(double controller_time_s) noexcept {
  return static_cast<std::int64_t>(std::llround(controller_time_s * 1e9));
}
std::int64_t controller_ns(const ur::RobotState& state) noexcept { return to_ns(state.controller_time_s); }
// The package before `state` is known, with a clock that is one.
bool previous_known(const ur::RobotState& state) noexcept {
  return state.previous_receive_time_ns != 0 && plausible_time(state.previous_controller_time_s);
}
}  // namespace

std::int64_t SetpointEcho::due_ns(const ur::RobotState& state) const noexcept {
  if (least_offset_ns_ == INT64_MAX || !plausible_clock(state)) return state.receive_time_ns;
  return std::min(state.receive_time_ns, controller_ns(state) + least_offset_ns_);
}

void SetpointEcho::state(const ur::RobotState& state) noexcept {
  if (state.sequence <= last_state_) return;
  last_state_ = state.sequence;
  // Both clocks tick at the same rate: arrival minus controller time is the trip plus a constant,
  // so above its least it is how late this package came (the sender's wake-up, queueing, wire).
  if (plausible_clock(state)) {
    const auto offset_ns = state.receive_time_ns - controller_ns(state);
    // The first package, or a jump of more than a second (a different clock: a restarted
    // controller): start afresh.
    if (least_offset_ns_ == INT64_MAX || offset_ns > least_offset_ns_ + kClockJumpNs) least_offset_ns_ = offset_ns;
    least_offset_ns_ = std::min(least_offset_ns_, offset_ns);
    state_lateness_.record_ns(offset_ns - least_offset_ns_);
  }
  if (plausible_clock(state) && previous_known(state)) {
    const std::int64_t step_ns = controller_ns(state) - to_ns(state.previous_controller_time_s);
    if (step_ns > 0 && (period_ns_ == 0 || step_ns < period_ns_)) period_ns_ = step_ns;
  }
  const auto status = static_cast<ur::ProgramStatus>(state.program_status);
  if (!state.program_running ||
      (status != ur::ProgramStatus::streaming && status != ur::ProgramStatus::extrapolating)) {
    return;
  }
  ++robot_cycles_;
  if (status == ur::ProgramStatus::extrapolating) {
    ++without_setpoint_;
    judge_miss(state);
  }
  if (state.applied_sequence == last_applied_) return;
  last_applied_ = state.applied_sequence;
  const Sent& s = ring_[static_cast<std::uint32_t>(state.applied_sequence) % kRing];
  if (s.sequence != state.applied_sequence || s.sent_ns == 0) return;  // not ours, or overwritten
  age_.record_ns(state.receive_time_ns - s.sent_ns);
  if (s.sample_ns != 0) device_to_robot_.record_ns(state.receive_time_ns - s.sample_ns);
}

// The set-point the program missed answered the package before `state`. That package came
// over half a cycle late (or a cycle's package never came): the controller's or the wire's.
// Answered within half a cycle of when it was due: the client did its part. Otherwise, or when
// there is nothing to judge by, the client's.
void SetpointEcho::judge_miss(const ur::RobotState& state) noexcept {
  const bool known =
      period_ns_ > 0 && plausible_clock(state) && previous_known(state) && least_offset_ns_ != INT64_MAX;
  if (!known) {
    ++causes_.answer_late;
    return;
  }
  const std::int64_t half_cycle = period_ns_ / 2;
  const std::int64_t before_ns = to_ns(state.previous_controller_time_s);
  if (controller_ns(state) - before_ns > period_ns_ + half_cycle) {
    ++causes_.state_late;  // the package of the cycle in between never came
    return;
  }
  const std::int64_t due = std::min(state.previous_receive_time_ns, before_ns + least_offset_ns_);
  if (state.previous_receive_time_ns - due > half_cycle) {
    ++causes_.state_late;
    return;
  }
  const std::int64_t answer = first_answer_after(state.previous_receive_time_ns);
  if (answer != 0 && answer - due <= half_cycle) {
    ++causes_.answer_not_taken;
  } else {
    ++causes_.answer_late;
  }
}

// The first set-point sent at or after `received_ns`, among the last few (0: none).
std::int64_t SetpointEcho::first_answer_after(std::int64_t received_ns) const noexcept {
  if (!any_sent_) return 0;
  constexpr std::int32_t kLookBack = 8;  // set-points sent since a package a cycle or two old
  std::int64_t first = 0;
  for (std::int32_t back = 0; back < kLookBack; ++back) {
    const auto sequence =
        static_cast<std::int32_t>(static_cast<std::uint32_t>(last_sent_) - static_cast<std::uint32_t>(back));
    const Sent& s = ring_[static_cast<std::uint32_t>(sequence) % kRing];
    if (s.sequence != sequence || s.sent_ns == 0) break;
    if (s.sent_ns < received_ns) break;  // older ones were sent earlier still
    first = s.sent_ns;
  }
  return first;
}

SetpointEchoFigures SetpointEcho::figures() const noexcept {
  SetpointEchoFigures f;
  f.robot_cycles = robot_cycles_;
  f.robot_cycles_without_setpoint = without_setpoint_;
  f.without_setpoint_causes = causes_;
  f.setpoint_age = age_.summary();
  f.device_to_robot = device_to_robot_.summary();
  f.state_to_cycle = state_to_cycle_.summary();
  f.sample_wait = sample_wait_.summary();
  f.sample_age = sample_age_.summary();
  f.read_to_send = read_to_send_.summary();
  f.sample_at_state = sample_at_state_.summary();
  f.state_lateness = state_lateness_.summary();
  return f;
}

}  // namespace urteleop::teleop
