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
bool plausible_clock(const ur::RobotState& state) noexcept {
  return state.controller_time_s >= 0.0 && state.controller_time_s <= kMaxControllerTime_s;
}
std::int64_t controller_ns(const ur::RobotState& state) noexcept {
  return static_cast<std::int64_t>(std::llround(state.controller_time_s * 1e9));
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
  const auto status = static_cast<ur::ProgramStatus>(state.program_status);
  if (!state.program_running ||
      (status != ur::ProgramStatus::streaming && status != ur::ProgramStatus::extrapolating)) {
    return;
  }
  ++robot_cycles_;
  if (status == ur::ProgramStatus::extrapolating) ++without_setpoint_;
  if (state.applied_sequence == last_applied_) return;
  last_applied_ = state.applied_sequence;
  const Sent& s = ring_[static_cast<std::uint32_t>(state.applied_sequence) % kRing];
  if (s.sequence != state.applied_sequence || s.sent_ns == 0) return;  // not ours, or overwritten
  age_.record_ns(state.receive_time_ns - s.sent_ns);
  if (s.sample_ns != 0) device_to_robot_.record_ns(state.receive_time_ns - s.sample_ns);
}

SetpointEchoFigures SetpointEcho::figures() const noexcept {
  SetpointEchoFigures f;
  f.robot_cycles = robot_cycles_;
  f.robot_cycles_without_setpoint = without_setpoint_;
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
