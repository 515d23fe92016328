#pragma once
// The built-in teleoperation controllers, each a public class with its own configuration, the
// one table of their names, and make_controller() to build one by kind.

#include "urteleop/kinematics/kinematics.hpp"
#include "urteleop/teleop/controller.hpp"
#include "urteleop/teleop/mapping.hpp"

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>

namespace urteleop::teleop {

// ---- The paper's loop and its joint-space twin ---------------------------------------------

/// Streams a velocity command every cycle and, every N cycles, a position move to the target
/// (the paper's Algorithm 1). Derive and supply stream() and correction() for another space.
class CorrectingController : public Controller {
 public:
  struct Corrections {
    bool enabled{true};
    int every_cycles{1000};
    /// After a correction, send nothing until the arm has arrived or the timeout passed.
    bool wait{true};
    double tolerance_m{0.0002};
    double timeout_s{3.0};
  };

  void reset() override;
  ControlOutput step(const ControlInput& in) final;

 protected:
  explicit CorrectingController(const Corrections& corrections) : corrections_(corrections) {}
  /// This cycle's velocity command.
  virtual ur::Command stream(const ControlInput& in) const = 0;
  /// The position correction to the target; empty: none possible this cycle (stream instead).
  virtual std::optional<ur::Command> correction(const ControlInput& in) const = 0;

 private:
  bool correction_done(const ControlInput& in) const;

  Corrections corrections_;
  int counter_{0};
  bool waiting_{false};
  Pose correction_target_;
  double correction_started_s_{0.0};
};

struct PaperControllerConfig {
  double paper_speedl_acceleration_mps2{0.5};  // speedl a
  double paper_speedl_time_s{0.1};             // speedl t
  int correction_every_cycles{1000};
  double correction_acceleration{1.2};  // movel a (m/s²)
  double correction_velocity{0.25};     // movel v (m/s)
  /// After a correction, send nothing until the arm has arrived (within this distance and at
  /// rest) or the timeout passed. The paper's pseudo-code does not wait, but a movel that the
  /// next speedl aborts 10 ms later corrects nothing.
  bool wait_for_correction{true};
  double correction_tolerance_m{0.0002};
  double correction_timeout_s{3.0};
};

/// The paper's Algorithm 1: speedl with the mapped velocity every cycle, a movel to the
/// expected pose every `correction_every_cycles`.
class PaperController : public CorrectingController {
 public:
  explicit PaperController(const PaperControllerConfig& config) : PaperController(config, true) {}
  std::string_view name() const override { return "paper"; }
  const PaperControllerConfig& config() const { return config_; }

 protected:
  PaperController(const PaperControllerConfig& config, bool corrections);
  ur::Command stream(const ControlInput& in) const override;
  std::optional<ur::Command> correction(const ControlInput& in) const override;

 private:
  PaperControllerConfig config_;
};

/// The paper's loop without corrections (its Table 2): speedl only.
class PaperSpeedlOnlyController final : public PaperController {
 public:
  explicit PaperSpeedlOnlyController(const PaperControllerConfig& config) : PaperController(config, false) {}
  std::string_view name() const override { return "paper-speedl-only"; }
};

struct JointControllerConfig {
  double joint_acceleration_radps2{6.0};  // speedj a
  double speedj_time_s{0.1};              // speedj t
  int correction_every_cycles{1000};
  double correction_acceleration{1.2};  // movej a (rad/s²)
  double correction_velocity{0.25};     // movej v (rad/s)
  bool wait_for_correction{true};       // as PaperControllerConfig
  double correction_tolerance_m{0.0002};
  double correction_timeout_s{3.0};
};

/// The paper's loop in joint space: speedj (damped least squares of the mapped twist) every
/// cycle, a movej to the IK of the target every `correction_every_cycles`.
class JointController final : public CorrectingController {
 public:
  JointController(const JointControllerConfig& config, const kinematics::Kinematics& kinematics);
  std::string_view name() const override { return "joint"; }
  const JointControllerConfig& config() const { return config_; }

 protected:
  ur::Command stream(const ControlInput& in) const override;
  std::optional<ur::Command> correction(const ControlInput& in) const override;

 private:
  JointControllerConfig config_;
  const kinematics::Kinematics* kinematics_;
};

// ---- Feedback ------------------------------------------------------------------------------

struct FeedbackControllerConfig {
  // speedl a (m/s²) and aRot (rad/s²): also the per-period change limit of the command.
  double acceleration_mps2{1.5};
  double angular_acceleration_radps2{6.0};
  /// speedl `t`, in control periods. About two: a lost stream stops the arm within two cycles.
  double speed_time_periods{2.0};
  /// The feedforward leads the target by this long along the target's acceleration: the arm
  /// trails its commanded motion by its servo lag plus the cycle a command waits (docs/TELEOP.md).
  /// 0: velocity feedforward only.
  double feedforward_lead_s{0.006};
  double position_gain_per_s{6.0};
  double rotation_gain_per_s{6.0};
  /// Speed caps on the commanded twist: the mapping's limits times this factor, in (0, 1]. No
  /// command leaves faster than the limits whatever this says: the command guard clamps it.
  double speed_headroom{1.0};
};

/// speedl with velocity feedforward plus proportional pose feedback. Continuous: it never stops
/// the arm to correct, and its command changes by at most the acceleration limit per period.
class FeedbackController final : public Controller {
 public:
  FeedbackController(const FeedbackControllerConfig& config, const MotionLimits& limits)
      : config_(config), limits_(limits) {}
  std::string_view name() const override { return "feedback"; }
  const FeedbackControllerConfig& config() const { return config_; }
  void reset() override { previous_ = {}; }
  ControlOutput step(const ControlInput& in) override;

 private:
  FeedbackControllerConfig config_;
  MotionLimits limits_;
  Twist previous_;
};

// ---- Servo ---------------------------------------------------------------------------------

struct ServoControllerConfig {
  /// servoj `t`, in control periods: a little longer than the period keeps the program alive
  /// until the next servoj arrives.
  double speed_time_periods{2.0};
  double servo_lookahead_s{0.1};
  double servo_gain{300.0};
  /// Lead the servoj set-point along the target's velocity by servoj's ramp lag, lookahead +
  /// one control period (docs/SIMULATOR.md, "servoj"); off: servoj to the target itself.
  bool servo_lead_lag{true};
};

/// servoj to the IK solution of the target nearest the current joints.
class ServoController final : public Controller {
 public:
  ServoController(const ServoControllerConfig& config, const kinematics::Kinematics& kinematics)
      : config_(config), kinematics_(&kinematics) {}
  std::string_view name() const override { return "servo"; }
  const ServoControllerConfig& config() const { return config_; }
  void reset() override { have_previous_ = false; }
  ControlOutput step(const ControlInput& in) override;

 private:
  ServoControllerConfig config_;
  const kinematics::Kinematics* kinematics_;
  math::JointVector previous_q_{};
  bool have_previous_{false};
};

// ---- The built-ins by kind -----------------------------------------------------------------

enum class ControllerKind : std::uint8_t {
  paper,              // PaperController
  paper_speedl_only,  // PaperSpeedlOnlyController
  feedback,           // FeedbackController
  servo,              // ServoController
  joint,              // JointController
};

/// The one list of built-in controller names: the config reader, the command line and the
/// reports all use it.
struct ControllerName {
  ControllerKind kind;
  std::string_view name;
};
inline constexpr std::array<ControllerName, 5> kControllerNames{{
    {ControllerKind::paper, "paper"},
    {ControllerKind::paper_speedl_only, "paper-speedl-only"},
    {ControllerKind::feedback, "feedback"},
    {ControllerKind::servo, "servo"},
    {ControllerKind::joint, "joint"},
}};

std::string_view to_string(ControllerKind kind);
std::optional<ControllerKind> parse_controller(std::string_view name);

/// The configuration of every built-in controller (make_controller uses the one it builds).
struct ControllerConfigs {
  PaperControllerConfig paper{};  // also paper-speedl-only
  FeedbackControllerConfig feedback{};
  ServoControllerConfig servo{};
  JointControllerConfig joint{};
};

std::unique_ptr<Controller> make_controller(ControllerKind kind, const ControllerConfigs& configs,
                                            const MotionLimits& limits, const kinematics::Kinematics& kinematics);

}  // namespace urteleop::teleop
