#include "urteleop/teleop/controllers.hpp"

#include "urteleop/math/lie.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>

#include <algorithm>
#include <array>
#include <cmath>

namespace urteleop::teleop {

std::string_view to_string(ControllerKind kind) {
  for (const ControllerName& entry : kControllerNames) {
    if (entry.kind == kind) return entry.name;
  }
  return "unknown";
}

std::optional<ControllerKind> parse_controller(std::string_view name) {
  for (const ControllerName& entry : kControllerNames) {
    if (entry.name == name) return entry.kind;
  }
  return std::nullopt;
}

namespace {

using math::Vec6;

std::array<double, 6> to_array(const Vec6& v) { return {v[0], v[1], v[2], v[3], v[4], v[5]}; }

Vec3 clamp_norm(const Vec3& v, double max_norm) {
  const double n = v.norm();
  return n > max_norm && n > 0.0 ? Vec3(v * (max_norm / n)) : v;
}

// Joint velocities giving the TCP twist: damped least squares, so that the solution stays
// bounded near a singularity (where the mapping has already slowed the target down).
math::JointVector joint_velocity_for(const kinematics::Kinematics& kin, const math::JointVector& q,
                                     const Twist& twist) {
  const math::Mat6 j = kin.jacobian(q);
  constexpr double kDamping = 1e-8;
  const math::Mat6 jjt = j * j.transpose() + kDamping * math::Mat6::Identity();
  const Vec6 qd = j.transpose() * jjt.partialPivLu().solve(twist.vector());
  return to_array(qd);
}

template <typename Config>
CorrectingController::Corrections corrections_of(const Config& c, bool enabled) {
  return {enabled, c.correction_every_cycles, c.wait_for_correction, c.correction_tolerance_m, c.correction_timeout_s};
}

}  // namespace

// ---- CorrectingController ----------------------------------------------------------------

void CorrectingController::reset() {
  counter_ = 0;
  waiting_ = false;
}

ControlOutput CorrectingController::step(const ControlInput& in) {
  ControlOutput out;
  if (in.just_engaged) reset();
  if (waiting_) {
    if (correction_done(in)) {
      waiting_ = false;
    } else {
      out.waiting = true;
      return out;
    }
  }
  ++counter_;
  if (corrections_.enabled && counter_ >= corrections_.every_cycles) {
    counter_ = 0;
    out.correction = true;
    out.command = correction(in);
    if (out.command && corrections_.wait) {
      waiting_ = true;
      correction_target_ = in.target;
      correction_started_s_ = in.time_s;
    }
    if (out.command) return out;
  }
  out.command = stream(in);
  return out;
}

bool CorrectingController::correction_done(const ControlInput& in) const {
  if (in.time_s - correction_started_s_ >= corrections_.timeout_s) return true;
  const bool arrived = math::position_distance(in.tcp, correction_target_) <= corrections_.tolerance_m;
  const bool at_rest = in.tcp_twist.linear_mps.norm() < 1e-3 && in.tcp_twist.angular_radps.norm() < 1e-2;
  return arrived && at_rest && in.time_s - correction_started_s_ > in.period_s;
}

// ---- PaperController ---------------------------------------------------------------------

PaperController::PaperController(const PaperControllerConfig& config, bool corrections)
    : CorrectingController(corrections_of(config, corrections)), config_(config) {}

ur::Command PaperController::stream(const ControlInput& in) const {
  return ur::Command::speedl(to_array(in.target_twist.vector()), config_.paper_speedl_acceleration_mps2,
                             config_.paper_speedl_time_s);
}

std::optional<ur::Command> PaperController::correction(const ControlInput& in) const {
  return ur::Command::movel(math::to_ur_pose(in.target), config_.correction_acceleration, config_.correction_velocity);
}

// ---- JointController ---------------------------------------------------------------------

JointController::JointController(const JointControllerConfig& config, const kinematics::Kinematics& kinematics)
    : CorrectingController(corrections_of(config, true)), config_(config), kinematics_(&kinematics) {}

ur::Command JointController::stream(const ControlInput& in) const {
  return ur::Command::speedj(joint_velocity_for(*kinematics_, in.q, in.target_twist), config_.joint_acceleration_radps2,
                             config_.speedj_time_s);
}

std::optional<ur::Command> JointController::correction(const ControlInput& in) const {
  const auto q = kinematics_->inverse_nearest(in.target, in.q);
  if (!q) return std::nullopt;
  return ur::Command::movej(*q, config_.correction_acceleration, config_.correction_velocity);
}

// ---- FeedbackController ------------------------------------------------------------------

ControlOutput FeedbackController::step(const ControlInput& in) {
  if (in.just_engaged) previous_ = in.tcp_twist;
  const Vec3 position_error = in.target.position_m - in.tcp.position_m;
  const Vec3 rotation_error = math::log_so3(in.target.rotation * in.tcp.rotation.transpose());
  const double lead_s = config_.feedforward_lead_s;
  Twist wanted{in.target_twist.linear_mps + lead_s * in.target_linear_acceleration +
                   config_.position_gain_per_s * position_error,
               in.target_twist.angular_radps + lead_s * in.target_angular_acceleration +
                   config_.rotation_gain_per_s * rotation_error};
  wanted.linear_mps = clamp_norm(wanted.linear_mps, limits_.linear_speed_mps * config_.speed_headroom);
  wanted.angular_radps = clamp_norm(wanted.angular_radps, limits_.angular_speed_radps * config_.speed_headroom);
  // The arm reaches each command within one period only if it changes by no more than a·dt.
  const double dv = config_.acceleration_mps2 * in.period_s;
  const double dw = config_.angular_acceleration_radps2 * in.period_s;
  Twist command{previous_.linear_mps + clamp_norm(wanted.linear_mps - previous_.linear_mps, dv),
                previous_.angular_radps + clamp_norm(wanted.angular_radps - previous_.angular_radps, dw)};
  previous_ = command;
  ControlOutput out;
  out.command = ur::Command::speedl(to_array(command.vector()), config_.acceleration_mps2,
                                    config_.speed_time_periods * in.period_s, config_.angular_acceleration_radps2);
  return out;
}

// ---- ServoController ---------------------------------------------------------------------

ControlOutput ServoController::step(const ControlInput& in) {
  if (in.just_engaged) reset();
  const math::JointVector& seed = have_previous_ ? previous_q_ : in.q;
  ControlOutput out;
  // servoj's law trails a set-point ramp by its lookahead time plus the cycle before a set-point
  // acts (docs/SIMULATOR.md, "servoj"); leading the target along its own velocity by the
  // lookahead plus one control period cancels that on smooth motion.
  const Pose setpoint = config_.servo_lead_lag
                            ? math::integrate_twist(in.target, in.target_twist, config_.servo_lookahead_s + in.period_s)
                            : in.target;
  const auto q = kinematics_->inverse_nearest(setpoint, seed);
  if (!q) return out;  // the mapping keeps targets reachable; nothing sensible to send
  previous_q_ = *q;
  have_previous_ = true;
  out.command =
      ur::Command::servoj(*q, config_.speed_time_periods * in.period_s, config_.servo_lookahead_s, config_.servo_gain);
  return out;
}

// ---- make_controller ---------------------------------------------------------------------

std::unique_ptr<Controller> make_controller(ControllerKind kind, const ControllerConfigs& configs,
                                            const MotionLimits& limits, const kinematics::Kinematics& kinematics) {
  switch (kind) {
    case ControllerKind::paper:
      return std::make_unique<PaperController>(configs.paper);
    case ControllerKind::paper_speedl_only:
      return std::make_unique<PaperSpeedlOnlyController>(configs.paper);
    case ControllerKind::feedback:
      return std::make_unique<FeedbackController>(configs.feedback, limits);
    case ControllerKind::servo:
      return std::make_unique<ServoController>(configs.servo, kinematics);
    case ControllerKind::joint:
      return std::make_unique<JointController>(configs.joint, kinematics);
  }
  return nullptr;
}

}  // namespace urteleop::teleop
