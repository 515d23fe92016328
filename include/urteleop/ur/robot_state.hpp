#pragma once
// What the control cycle knows about the arm: a flat, trivially copyable snapshot, filled from
// a realtime packet (30003) or an RTDE data package (30004) and handed over through a
// latest-value box, stamped with the local receive time and a sequence number.

#include "urteleop/math/types.hpp"
#include "urteleop/ur/realtime.hpp"

#include <cstdint>
#include <type_traits>

namespace urteleop::ur {

struct RobotState {
  math::JointVector q{};              // actual joint positions, rad
  math::JointVector qd{};             // actual joint speeds, rad/s
  math::UrPoseVector tcp_pose{};      // actual TCP pose: m and rotation vector (rad), base frame
  std::array<double, 6> tcp_twist{};  // actual TCP speed: [vx, vy, vz] m/s, [wx, wy, wz] rad/s
  std::array<double, 6> tcp_force{};  // wrench at the TCP: [Fx, Fy, Fz] N, [Tx, Ty, Tz] N·m, base frame
  RobotMode robot_mode{RobotMode::disconnected};
  SafetyMode safety_mode{SafetyMode::normal};
  bool program_running{false};
  double speed_scaling{0};          // 0..1 as the controller applies it (0 when not reported)
  double controller_time_s{0};      // controller's own clock (uptime)
  std::int64_t receive_time_ns{0};  // local CLOCK_MONOTONIC when the packet was complete
  std::uint64_t sequence{0};        // 1, 2, 3, ... over the client's lifetime (0: no state yet)
  // The package received before this one (0: none), read or not: whoever judges a missed
  // controller cycle needs when the state it should have answered came.
  std::int64_t previous_receive_time_ns{0};
  double previous_controller_time_s{0};
  // Program transport only (ur/control_program.hpp), from the program's output registers: the
  // set-point sequence it applied this cycle and its ur::ProgramStatus code (0 otherwise).
  std::int32_t applied_sequence{0};
  std::int32_t program_status{0};

  bool protective_stop() const noexcept { return safety_mode == SafetyMode::protective_stop; }
  friend bool operator==(const RobotState&, const RobotState&) = default;
};
static_assert(std::is_trivially_copyable_v<RobotState>);

/// The RobotState fields of a decoded realtime packet (receive time and sequence left alone).
/// program_running needs layout 3.2 or later (earlier layouts do not carry the program state).
void fill_from_realtime(const RealtimeState& packet, RobotState& out) noexcept;

}  // namespace urteleop::ur
