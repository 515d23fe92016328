#include "urteleop/teleop/mapping.hpp"

#include "urteleop/math/lie.hpp"

#include <algorithm>
#include <cmath>

namespace urteleop::teleop {

namespace {

// Below this fraction of the asked-for motion the slow-down has become a stop.
constexpr double kMinimumSingularityScale = 0.01;

bool finite_pose(const Pose& p) { return p.position_m.allFinite() && p.rotation.allFinite(); }

// A velocity no longer than max_norm, its direction kept.
Vec3 clamp_speed(const Vec3& v, double max_norm) {
  const double n = v.norm();
  return n > max_norm && n > 0.0 ? Vec3(v * (max_norm / n)) : v;
}

// Backlash deadband: `rest` follows `input` only when pulled further than `band` away.
Vec3 deadband_follow(const Vec3& rest, const Vec3& input, double band) {
  const Vec3 d = input - rest;
  const double n = d.norm();
  return n > band ? Vec3(rest + d * (1.0 - band / n)) : rest;
}

// One axis-free second-order limiter step. `offset` is how far the wanted value was from the
// limited one at the previous cycle, `wanted_velocity` how fast the wanted value moves. The
// limited value moves with the wanted one, closes the offset no faster than it can brake, and
// respects the speed and acceleration limits. Returns the new velocity.
Vec3 limited_velocity(const Vec3& offset, const Vec3& wanted_velocity, const Vec3& previous_velocity, double max_speed,
                      double max_acceleration, double dt_s, std::uint32_t& flags) {
  const Vec3 feedforward = clamp_speed(wanted_velocity, max_speed);
  const double distance = offset.norm();
  Vec3 desired = feedforward;
  if (distance > 0.0) {
    // Braking at half the acceleration limit leaves the other half for following the target.
    const double closing = std::min(std::sqrt(max_acceleration * distance), distance / dt_s);
    desired += offset * (closing / distance);
  }
  if (desired.norm() > max_speed) {
    desired = clamp_speed(desired, max_speed);
    flags |= flag::speed_limited;
  }
  const Vec3 change = desired - previous_velocity;
  const double max_change = max_acceleration * dt_s;
  if (change.norm() > max_change * (1.0 + 1e-12)) {
    flags |= flag::acceleration_limited;
    return previous_velocity + clamp_speed(change, max_change);
  }
  return desired;
}

}  // namespace

std::size_t describe_flags(std::uint32_t flags, char* out, std::size_t capacity) noexcept {
  static constexpr struct {
    std::uint32_t flag;
    const char* name;
  } kNames[] = {{flag::workspace_clamped, "workspace"},
                {flag::speed_limited, "speed"},
                {flag::acceleration_limited, "acceleration"},
                {flag::unreachable, "unreachable"},
                {flag::singularity_slowdown, "near-singularity"},
                {flag::singularity_stop, "singularity-stop"},
                {flag::invalid_sample, "invalid-sample"},
                {flag::joint_speed_limited, "joint-speed"},
                {flag::joint_acceleration_limited, "joint-acceleration"},
                {flag::outside_workspace, "outside-workspace"},
                {flag::command_limited, "command-limited"},
                {flag::implausible_state, "implausible-state"}};
  std::size_t n = 0;
  if (capacity == 0) return 0;
  for (const auto& entry : kNames) {
    if ((flags & entry.flag) == 0) continue;
    for (const char* c = n > 0 ? "," : ""; *c != '\0' && n + 1 < capacity; ++c) out[n++] = *c;
    for (const char* c = entry.name; *c != '\0' && n + 1 < capacity; ++c) out[n++] = *c;
  }
  out[n] = '\0';
  return n;
}

Mapping::Mapping(const MappingConfig& config, const kinematics::Kinematics& kinematics)
    : config_(config),
      kinematics_(&kinematics),
      position_filter_(config.filter_cutoff_hz > 0.0 ? config.filter_cutoff_hz : 1.0),
      rotation_filter_(config.filter_cutoff_hz > 0.0 ? config.filter_cutoff_hz : 1.0),
      joint_limits_(joint_limits_of(kinematics.model(), config.limits.joint_speed_fraction * kTargetJointShare,
                                    config.limits.joint_acceleration_radps2)) {}

void Mapping::widen_workspace_to(const Vec3& position_m) {
  box_min_ = config_.workspace.min_m.cwiseMin(position_m);
  box_max_ = config_.workspace.max_m.cwiseMax(position_m);
}

void Mapping::reset() {
  started_ = false;
  engaged_ = false;
  reanchor_ = false;
}

void Mapping::anchor_device(const device::DeviceSample& sample) {
  device_anchor_ = sample.pose;
  device_position_rest_ = sample.pose.position_m;
  device_rotation_rest_ = sample.pose.rotation;
  position_filter_.reset(sample.pose.position_m);
  rotation_filter_.reset(Vec3::Zero());
}

MappingOutput Mapping::hold(MappingOutput out, std::uint32_t flag) const {
  out.flags |= flag;
  out.target = target_;
  out.target_twist = {};
  return out;
}

Pose Mapping::absolute_target(const device::DeviceSample& sample, double dt_s) {
  // Deadband, then filter, both in the device frame.
  if (config_.deadband_m > 0.0) {
    device_position_rest_ = deadband_follow(device_position_rest_, sample.pose.position_m, config_.deadband_m);
  } else {
    device_position_rest_ = sample.pose.position_m;
  }
  if (config_.deadband_rad > 0.0) {
    const Vec3 pull = math::log_so3(sample.pose.rotation * device_rotation_rest_.transpose());
    const double n = pull.norm();
    if (n > config_.deadband_rad) {
      device_rotation_rest_ = math::exp_so3(pull * (1.0 - config_.deadband_rad / n)) * device_rotation_rest_;
    }
  } else {
    device_rotation_rest_ = sample.pose.rotation;
  }
  Vec3 device_position = device_position_rest_;
  Mat3 device_rotation = device_rotation_rest_;
  if (config_.filter_cutoff_hz > 0.0) {
    device_position = position_filter_.step(device_position_rest_, dt_s);
    const Vec3 relative = math::log_so3(device_rotation_rest_ * device_anchor_.rotation.transpose());
    device_rotation = math::exp_so3(rotation_filter_.step(relative, dt_s)) * device_anchor_.rotation;
  }

  const Mat3& a = config_.device_to_robot;
  Pose wanted;
  wanted.position_m =
      robot_anchor_.position_m + config_.translation_scale * (a * (device_position - device_anchor_.position_m));
  switch (config_.orientation_mode) {
    case OrientationMode::full:
      wanted.rotation =
          a * (device_rotation * device_anchor_.rotation.transpose()) * a.transpose() * robot_anchor_.rotation;
      break;
    case OrientationMode::position_only:
      wanted.rotation = robot_anchor_.rotation;
      break;
    case OrientationMode::locked:
      wanted.rotation = locked_rotation_;
      break;
  }
  return wanted;
}

Pose Mapping::rate_target(const device::DeviceSample& sample, double dt_s) const {
  const Mat3& a = config_.device_to_robot;
  Twist command{config_.rate_linear_scale * (a * sample.twist.linear_mps),
                config_.rate_angular_scale * (a * sample.twist.angular_radps)};
  if (config_.orientation_mode != OrientationMode::full) command.angular_radps.setZero();
  Pose wanted = math::integrate_twist(wanted_previous_, command, dt_s);
  if (config_.orientation_mode == OrientationMode::locked) wanted.rotation = locked_rotation_;
  return wanted;
}

void Mapping::limit(const Pose& wanted_in, const math::JointVector& robot_q, double dt_s, MappingOutput& out) {
  Pose wanted = wanted_in;
  const Vec3 clamped = wanted.position_m.cwiseMax(box_min_).cwiseMin(box_max_);
  if (clamped != wanted.position_m) {
    out.flags |= flag::workspace_clamped;
    wanted.position_m = clamped;
  }
  if (box_min_ != config_.workspace.min_m || box_max_ != config_.workspace.max_m) out.flags |= flag::outside_workspace;

  const MotionLimits& lim = config_.limits;
  const Vec3 wanted_velocity = (wanted.position_m - wanted_previous_.position_m) / dt_s;
  const Vec3 wanted_rate = math::angular_velocity_base(wanted_previous_.rotation, wanted.rotation, dt_s);
  const Vec3 offset = wanted_previous_.position_m - target_.position_m;
  const Vec3 rotation_offset = math::log_so3(wanted_previous_.rotation * target_.rotation.transpose());
  wanted_previous_ = wanted;

  Twist velocity{limited_velocity(offset, wanted_velocity, target_twist_.linear_mps, lim.linear_speed_mps,
                                  lim.linear_acceleration_mps2, dt_s, out.flags),
                 limited_velocity(rotation_offset, wanted_rate, target_twist_.angular_radps, lim.angular_speed_radps,
                                  lim.angular_acceleration_radps2, dt_s, out.flags)};
  Pose candidate = math::integrate_twist(target_, velocity, dt_s);

  if (config_.check_reachability) {
    math::JointVector q_target{};
    const auto q_next = kinematics_->inverse_nearest(candidate, target_q_);
    if (!q_next) {
      target_twist_ = {};
      target_qd_ = {};
      out = hold(out, flag::unreachable);
      return;
    }
    const double c_now = kinematics_->condition_number(robot_q);
    const double c_next = kinematics_->condition_number(*q_next);
    out.condition_number = c_next;
    const double slow = kinematics::kSingularitySlowdownCondition;
    const double stop = kinematics::kSingularityStopCondition;
    if (c_next > slow && c_next > c_now) {
      // Approaching a singularity: scale the motion down linearly, to nothing at `stop`.
      const double scale = std::clamp((stop - c_next) / (stop - slow), 0.0, 1.0);
      if (scale <= kMinimumSingularityScale) {
        target_twist_ = {};
        target_qd_ = {};
        out = hold(out, flag::singularity_stop);
        return;
      }
      out.flags |= flag::singularity_slowdown;
      velocity = velocity * scale;
      candidate = math::integrate_twist(target_, velocity, dt_s);
      const auto q_scaled = kinematics_->inverse_nearest(candidate, target_q_);
      if (!q_scaled) {
        target_twist_ = {};
        target_qd_ = {};
        out = hold(out, flag::unreachable);
        return;
      }
      q_target = *q_scaled;
    } else {
      q_target = *q_next;
    }
    // Joint speed and acceleration, through the IK: slow the whole motion down until every
    // joint keeps to its limits (this is what stops a motion short of a singularity).
    math::JointVector qd{};
    for (std::size_t i = 0; i < 6; ++i) qd[i] = (q_target[i] - target_q_[i]) / dt_s;
    const JointScale js = joint_velocity_scale(qd, target_qd_, joint_limits_, dt_s);
    if (js.scale < 1.0) {
      out.flags |= js.speed_limited ? flag::joint_speed_limited : flag::joint_acceleration_limited;
      if (js.scale <= kMinimumSingularityScale) {
        target_twist_ = {};
        target_qd_ = {};
        out = hold(out, flag::singularity_stop);
        return;
      }
      velocity = velocity * js.scale;
      candidate = math::integrate_twist(target_, velocity, dt_s);
      const auto q_slowed = kinematics_->inverse_nearest(candidate, target_q_);
      if (!q_slowed) {
        target_twist_ = {};
        target_qd_ = {};
        out = hold(out, flag::unreachable);
        return;
      }
      q_target = *q_slowed;
    }
    for (std::size_t i = 0; i < 6; ++i) target_qd_[i] = (q_target[i] - target_q_[i]) / dt_s;
    target_q_ = q_target;
  }
  target_ = candidate;
  target_twist_ = velocity;
  // Once the target has moved back toward the box, the widened bound follows it in.
  box_min_ = box_min_.cwiseMax(config_.workspace.min_m.cwiseMin(target_.position_m));
  box_max_ = box_max_.cwiseMin(config_.workspace.max_m.cwiseMax(target_.position_m));
  out.target = target_;
  out.target_twist = target_twist_;
}

MappingOutput Mapping::step(const device::DeviceSample& sample, device::DeviceKind kind, const Pose& robot_tcp,
                            const math::JointVector& robot_q, double dt_s) {
  MappingOutput out;
  if (!started_) {
    target_ = robot_tcp;
    target_q_ = robot_q;
    target_qd_ = {};
    target_twist_ = {};
    widen_workspace_to(robot_tcp.position_m);
    wanted_previous_ = robot_tcp;
    locked_rotation_ = robot_tcp.rotation;
    started_ = true;
  }
  out.target = target_;
  out.unlimited_target = wanted_previous_;
  if (!(dt_s > 0.0) || !std::isfinite(dt_s) || !sample.valid || !finite_pose(sample.pose) ||
      !sample.twist.vector().allFinite() || !finite_pose(robot_tcp) || !math::all_finite(robot_q)) {
    target_twist_ = {};
    target_qd_ = {};
    out.engaged = engaged_;
    return hold(out, flag::invalid_sample);
  }

  const bool pressed = config_.clutch_buttons == 0 || (sample.buttons & config_.clutch_buttons) != 0;
  if (!pressed) {
    out.just_disengaged = engaged_;
    engaged_ = false;
    reanchor_ = false;
    target_twist_ = {};
    target_qd_ = {};
    return hold(out, 0);
  }
  if (!engaged_) {
    // Indexing: anchor both sides where they are now, so re-engaging never jumps.
    engaged_ = true;
    out.just_engaged = true;
    anchor_device(sample);
    robot_anchor_ = robot_tcp;
    target_ = robot_tcp;
    target_q_ = robot_q;
    target_qd_ = {};
    target_twist_ = {};
    widen_workspace_to(robot_tcp.position_m);
    wanted_previous_ = robot_tcp;
  } else if (reanchor_) {
    // The target stood still through the gap: continue from it, not from where the hand went.
    anchor_device(sample);
    robot_anchor_ = target_;
    wanted_previous_ = target_;
    target_twist_ = {};
    target_qd_ = {};
  }
  reanchor_ = false;
  out.engaged = true;

  const Pose wanted = kind == device::DeviceKind::rate ? rate_target(sample, dt_s) : absolute_target(sample, dt_s);
  out.unlimited_target = wanted;
  limit(wanted, robot_q, dt_s, out);
  return out;
}

}  // namespace urteleop::teleop
