#pragma once
// Teleoperation controllers: pure step functions from (target from the mapping, latest robot
// state, time) to the next URScript command. No thread, no socket, no allocation in step().

#include "urteleop/kinematics/kinematics.hpp"
#include "urteleop/math/pose.hpp"
#include "urteleop/teleop/mapping.hpp"
#include "urteleop/ur/command.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>

namespace urteleop::teleop {

enum class ControllerKind : std::uint8_t {
  paper,              // the paper's Algorithm 1: speedl + a movel correction every N cycles
  paper_speedl_only,  // the same without corrections (the paper's Table 2)
  feedback,           // speedl with velocity feedforward and pose feedback, continuous
  servo,              // servoj to the IK of the target
  joint,              // the paper's loop in joint space: speedj + a movej correction every N
};

std::string_view to_string(ControllerKind kind);
std::optional<ControllerKind> parse_controller(std::string_view name);

struct ControlInput {
  double time_s{0.0};    // cycle time (control clock)
  double period_s{0.008};
  bool engaged{false};
  bool just_engaged{false};
  Pose target;           // from the mapping, robot base frame
  Twist target_twist;    // its velocity (feedforward)
  math::JointVector q{};  // latest actual joint positions
  Pose tcp;               // latest actual TCP pose
  Twist tcp_twist;        // latest actual TCP velocity
};

struct ControlOutput {
  std::optional<ur::Command> command;  // nothing to send this cycle when empty
  bool correction{false};              // this command is a periodic position correction
  bool waiting{false};                 // holding still while a correction runs
};

/// Parameters of every controller (each uses its own part).
struct ControllerConfig {
  // speedl/speedj acceleration argument a (m/s², and rad/s² for speedj) and aRot (rad/s²).
  double acceleration_mps2{1.5};
  double angular_acceleration_radps2{6.0};
  double joint_acceleration_radps2{6.0};
  /// speedl/speedj `t`, in control periods. About two: a lost stream stops the arm within
  /// two cycles. The paper's controller uses `paper_speedl_time_s` instead.
  double speed_time_periods{2.0};

  // The paper's loop.
  double paper_speedl_acceleration_mps2{0.5};
  double paper_speedl_time_s{0.1};
  int correction_every_cycles{1000};
  double correction_acceleration{1.2};  // movel a (m/s²) / movej a (rad/s²)
  double correction_velocity{0.25};     // movel v (m/s) / movej v (rad/s)
  /// After a correction, send nothing until the arm has arrived (within this distance and
  /// at rest) or the timeout passed. The paper's pseudo-code does not wait, but a movel that
  /// the next speedl aborts 10 ms later corrects nothing.
  bool wait_for_correction{true};
  double correction_tolerance_m{0.0002};
  double correction_timeout_s{3.0};

  // Feedback.
  double position_gain_per_s{6.0};
  double rotation_gain_per_s{6.0};
  /// Speed caps on the commanded twist: the mapping's limits times this factor, in (0, 1]. No
  /// command leaves faster than the limits whatever this says: the command guard clamps it.
  double speed_headroom{1.0};

  // Servo.
  double servo_lookahead_s{0.1};
  double servo_gain{300.0};
  /// Lead the servoj set-point along the target's velocity by the tracker's ramp lag
  /// (lookahead + 2/√gain, docs/SIMULATOR.md); off: servoj to the target itself.
  bool servo_lead_lag{true};
};

class Controller {
 public:
  Controller() = default;
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;
  virtual ~Controller() = default;

  virtual ControllerKind kind() const = 0;
  /// Forgets all state (counters, previous commands).
  virtual void reset() = 0;
  /// One cycle. Only called while engaged; the Teleoperator stops the arm otherwise.
  virtual ControlOutput step(const ControlInput& in) = 0;
};

std::unique_ptr<Controller> make_controller(ControllerKind kind, const ControllerConfig& config,
                                            const MotionLimits& limits,
                                            const kinematics::Kinematics& kinematics);

}  // namespace urteleop::teleop
