#pragma once
// Figures of the program transport, from the program's echo in every state package (the
// sequence it applied, its status; ur/control_program.hpp): robot cycles seen, cycles the
// program ran without a fresh set-point, how old a set-point was when the robot reported using
// it, and device sample -> that report. Control thread only; no allocation.

#include "urteleop/runtime/timing_stats.hpp"
#include "urteleop/ur/robot_state.hpp"

#include <array>
#include <cstdint>

namespace urteleop::teleop {

struct SetpointEchoFigures {
  std::uint64_t robot_cycles{0};                   // state packages with the program streaming
  std::uint64_t robot_cycles_without_setpoint{0};  // of those: the program extrapolated
  runtime::TimingSummary setpoint_age{};           // send returned -> first package showing it applied
  runtime::TimingSummary device_to_robot{};        // device sample produced -> that package
};

class SetpointEcho {
 public:
  /// A set-point left: its sequence, when send() returned, the device sample it came from (0: none).
  void sent(std::int32_t sequence, std::int64_t sent_ns, std::int64_t sample_ns) noexcept;
  /// A state package the cycle read (each one once; older or repeated ones are ignored).
  void state(const ur::RobotState& state) noexcept;
  SetpointEchoFigures figures() const noexcept;

 private:
  struct Sent {
    std::int32_t sequence{0};
    std::int64_t sent_ns{0};
    std::int64_t sample_ns{0};
  };
  static constexpr std::size_t kRing = 256;  // set-points in flight; far more than a few cycles
  std::array<Sent, kRing> ring_{};
  std::uint64_t last_state_{0};
  std::int32_t last_applied_{0};
  std::uint64_t robot_cycles_{0};
  std::uint64_t without_setpoint_{0};
  runtime::TimingStats age_;
  runtime::TimingStats device_to_robot_;
};

}  // namespace urteleop::teleop
