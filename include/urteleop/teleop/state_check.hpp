#pragma once
// Is this robot state believable? Finite numbers are not enough: a corrupted or forged packet
// with finite values would steer the arm toward a pose it is not at. A state is plausible when
// its joints are within the model's limits, its TCP pose is the forward kinematics of its joints,
// and its joints moved from the last plausible state no faster than the joints can move.

#include "urteleop/kinematics/kinematics.hpp"
#include "urteleop/ur/robot_state.hpp"

#include <cstdint>

namespace urteleop::teleop {

struct StateCheckConfig {
  double joint_limit_slack_rad{0.05};
  /// |TCP − FK(q)|: tolerates the difference between a controller's calibrated kinematics and
  /// the nominal DH parameters (a few mm), not a wrong `robot.tcp_offset`.
  double tcp_position_tolerance_m{0.02};
  double tcp_rotation_tolerance_rad{0.05};
  /// Joint steps between two states may be this factor times the joint speed limit times the
  /// controller time between them, plus `joint_step_slack_rad`.
  double joint_speed_factor{1.5};
  double joint_step_slack_rad{0.01};
};

enum class StateVerdict : std::uint8_t {
  plausible,
  joint_outside_limits,
  tcp_not_forward_kinematics,
  joint_jump,
};
/// "joint outside its limits", "TCP pose is not FK(q)", "joints jumped faster than they can move".
const char* describe(StateVerdict verdict);

class StateCheck {
 public:
  explicit StateCheck(const kinematics::Kinematics& kinematics, const StateCheckConfig& config = {});

  /// Judges `state` (assumed finite). Plausible states become the reference for the next one.
  StateVerdict check(const ur::RobotState& state) noexcept;
  /// Forgets the reference (a new connection: the controller's clock may have restarted).
  void reset() noexcept { have_reference_ = false; }

 private:
  const kinematics::Kinematics* kinematics_;
  StateCheckConfig config_;
  bool have_reference_{false};
  ur::RobotState reference_{};
};

}  // namespace urteleop::teleop
