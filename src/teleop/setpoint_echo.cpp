#include "urteleop/teleop/setpoint_echo.hpp"

#include "urteleop/ur/control_program.hpp"

namespace urteleop::teleop {

void SetpointEcho::sent(std::int32_t sequence, std::int64_t sent_ns, std::int64_t sample_ns) noexcept {
  ring_[static_cast<std::uint32_t>(sequence) % kRing] = {sequence, sent_ns, sample_ns};
}

void SetpointEcho::state(const ur::RobotState& state) noexcept {
  if (state.sequence <= last_state_) return;
  last_state_ = state.sequence;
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
  return f;
}

}  // namespace urteleop::teleop
