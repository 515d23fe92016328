#pragma once
// The teleoperation controller interface: a pure step function from (target from the mapping,
// latest robot state, time) to the next URScript command. No thread, no socket, no allocation in
// step(). The built-in controllers are in controllers.hpp; a third party derives its own from
// `Controller` and hands it to the Teleoperator.

#include "urteleop/math/pose.hpp"
#include "urteleop/teleop/mapping.hpp"
#include "urteleop/ur/command.hpp"

#include <optional>
#include <string_view>

namespace urteleop::teleop {

struct ControlInput {
  double time_s{0.0};  // cycle time (control clock)
  double period_s{0.008};
  bool engaged{false};
  bool just_engaged{false};
  Pose target;         // from the mapping, robot base frame
  Twist target_twist;  // its velocity (feedforward)
  /// Its acceleration: the target filter's (zero when the filter is off).
  math::Vec3 target_linear_acceleration{math::Vec3::Zero()};
  math::Vec3 target_angular_acceleration{math::Vec3::Zero()};
  math::JointVector q{};  // latest actual joint positions
  Pose tcp;               // latest actual TCP pose
  Twist tcp_twist;        // latest actual TCP velocity
};

struct ControlOutput {
  std::optional<ur::Command> command;  // nothing to send this cycle when empty
  bool correction{false};              // this command is a periodic position correction
  bool waiting{false};                 // holding still while a correction runs
};

class Controller {
 public:
  Controller() = default;
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;
  virtual ~Controller() = default;

  /// A short name for logs and reports ("feedback", "my-impedance", …).
  virtual std::string_view name() const = 0;
  /// Forgets all state (counters, previous commands).
  virtual void reset() = 0;
  /// One cycle. Only called while engaged; the Teleoperator stops the arm otherwise. Whatever
  /// it returns, the Teleoperator's command guard keeps it within the speed and joint limits.
  virtual ControlOutput step(const ControlInput& in) = 0;
};

}  // namespace urteleop::teleop
