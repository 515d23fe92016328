#include "urteleop/teleop/teleoperator.hpp"

#include "urteleop/math/lie.hpp"

#include <cmath>
#include <utility>

namespace urteleop::teleop {

std::string_view to_string(SupervisorState state) {
  switch (state) {
    case SupervisorState::waiting_for_robot: return "waiting-for-robot";
    case SupervisorState::idle: return "idle";
    case SupervisorState::teleoperating: return "teleoperating";
    case SupervisorState::device_stale: return "device-stale";
    case SupervisorState::robot_stale: return "robot-stale";
    case SupervisorState::robot_not_ready: return "robot-not-ready";
    case SupervisorState::invalid_input: return "invalid-input";
    case SupervisorState::stopped: return "stopped";
  }
  return "unknown";
}

namespace {

bool finite_robot_state(const ur::RobotState& s) {
  return math::all_finite(s.q) && math::all_finite(s.tcp_pose) && math::all_finite(s.tcp_twist);
}

bool finite_sample(const device::DeviceSample& s) {
  return s.pose.position_m.allFinite() && s.pose.rotation.allFinite() && s.twist.vector().allFinite();
}

math::Twist twist_of(const std::array<double, 6>& v) {
  return {math::Vec3{v[0], v[1], v[2]}, math::Vec3{v[3], v[4], v[5]}};
}

std::array<double, 6> to_array(const math::Twist& t) {
  return {t.linear_mps.x(), t.linear_mps.y(), t.linear_mps.z(),
          t.angular_radps.x(), t.angular_radps.y(), t.angular_radps.z()};
}

}  // namespace

Teleoperator::Teleoperator(ur::RobotLink& link, const kinematics::Kinematics& kinematics,
                           const TeleoperatorConfig& config)
    : Teleoperator(link, kinematics, config, nullptr) {}

Teleoperator::Teleoperator(ur::RobotLink& link, const kinematics::Kinematics& kinematics,
                           const TeleoperatorConfig& config, std::unique_ptr<Controller> controller)
    : link_(&link),
      kinematics_(&kinematics),
      config_(config),
      mapping_(config.mapping, kinematics),
      controller_(controller ? std::move(controller)
                             : make_controller(config.controller, config.controller_config,
                                               config.mapping.limits, kinematics)),
      guard_(kinematics, config.mapping.limits),
      state_check_(kinematics, config.state_check) {}

bool Teleoperator::send(const ur::Command& command, CycleResult& result) noexcept {
  const ur::SendResult sent = link_->send(command);
  result.sent = true;
  result.send_status = sent.status;
  result.record.command_kind = static_cast<std::uint8_t>(command.kind);
  result.record.command = command.target;
  result.record.send_status = static_cast<std::uint8_t>(sent.status);
  return sent.ok();
}

void Teleoperator::halt(SupervisorState reason, CycleResult& result) noexcept {
  if (moving_ && send(ur::Command::stopl(config_.stop_acceleration_mps2), result)) moving_ = false;
  if (was_engaged_ && !fault_latched_) {
    // A fault while teleoperating: resume only when the operator engages again.
    fault_latched_ = true;
    clutch_seen_open_ = false;
    rearm_requested_ = false;
  }
  mapping_.reset();
  controller_->reset();
  guard_.reset();
  state_ = reason;
  result.state = reason;
  result.record.state = static_cast<std::uint8_t>(reason);
}

void Teleoperator::stop() noexcept {
  if (state_ == SupervisorState::stopped) return;
  link_->send(ur::Command::stopl(config_.stop_acceleration_mps2));
  moving_ = false;
  state_ = SupervisorState::stopped;
}

CycleResult Teleoperator::cycle(double now_s, const DeviceInput& device) noexcept {
  CycleResult result;
  telemetry::CycleRecord& rec = result.record;
  if (cycles_ == 0) start_time_s_ = now_s;
  rec.cycle = cycles_++;
  rec.time_s = now_s - start_time_s_;
  rec.period_s = previous_time_s_ >= 0.0 ? now_s - previous_time_s_ : 0.0;
  const double dt = rec.period_s > 0.0 ? rec.period_s : config_.period_s;
  previous_time_s_ = now_s;
  rec.device_buttons = device.sample.buttons;
  if (device.status != device::ReadStatus::kNoSample && finite_sample(device.sample)) {
    rec.device_pose = math::to_ur_pose(device.sample.pose);
  }

  if (state_ == SupervisorState::stopped) {
    result.state = state_;
    rec.state = static_cast<std::uint8_t>(state_);
    return result;
  }

  // Robot first: with no trustworthy state nothing may move.
  const bool fresh = link_->latest(robot_);
  if (robot_.sequence == 0) {
    state_ = SupervisorState::waiting_for_robot;
    result.state = state_;
    rec.state = static_cast<std::uint8_t>(state_);
    return result;
  }
  rec.actual_pose = robot_.tcp_pose;
  rec.actual_twist = robot_.tcp_twist;
  result.robot_mode = robot_.robot_mode;
  result.safety_mode = robot_.safety_mode;
  if (!finite_robot_state(robot_)) {
    halt(SupervisorState::invalid_input, result);
    return result;
  }
  if (const StateVerdict verdict = state_check_.check(robot_); verdict != StateVerdict::plausible) {
    last_implausible_ = describe(verdict);
    halt(SupervisorState::invalid_input, result);
    rec.mapping_flags |= kImplausibleState;
    return result;
  }
  if (!fresh) {
    halt(SupervisorState::robot_stale, result);
    return result;
  }
  if (robot_.protective_stop() || robot_.robot_mode != ur::RobotMode::running) {
    moving_ = false;  // the controller has stopped the arm itself and refuses scripts
    halt(SupervisorState::robot_not_ready, result);
    return result;
  }

  // Then the device.
  if (device.status != device::ReadStatus::kFresh) {
    halt(SupervisorState::device_stale, result);
    return result;
  }
  if (!device.sample.valid || !finite_sample(device.sample)) {
    halt(SupervisorState::invalid_input, result);
    return result;
  }

  const std::uint32_t clutch = config_.mapping.clutch_buttons;
  const bool pressed = clutch == 0 || (device.sample.buttons & clutch) != 0;
  if (fault_latched_) {
    if (!pressed) clutch_seen_open_ = true;
    const bool reengaged = clutch != 0 ? clutch_seen_open_ && pressed : rearm_requested_;
    if (!reengaged) {
      // The fault has cleared; keep reporting it until the operator acts.
      result.state = state_;
      rec.state = static_cast<std::uint8_t>(state_);
      return result;
    }
    fault_latched_ = false;
    rearm_requested_ = false;
  }

  const math::Pose tcp = math::from_ur_pose(robot_.tcp_pose);
  const MappingOutput mapped = mapping_.step(device.sample, device.kind, tcp, robot_.q, dt);
  rec.mapping_flags = mapped.flags;
  rec.target_pose = math::to_ur_pose_near(mapped.target, robot_.tcp_pose);
  rec.target_twist = to_array(mapped.target_twist);
  rec.position_error_m = math::position_distance(mapped.target, tcp);
  rec.rotation_error_rad = math::rotation_distance(mapped.target, tcp);
  if ((mapped.flags & kInvalidSample) != 0) {
    halt(SupervisorState::invalid_input, result);
    return result;
  }
  if (!mapped.engaged) {
    if (moving_ && send(ur::Command::stopl(config_.stop_acceleration_mps2), result)) moving_ = false;
    guard_.reset();
    was_engaged_ = was_engaged_ || mapped.just_disengaged;
    state_ = SupervisorState::idle;
    result.state = state_;
    rec.state = static_cast<std::uint8_t>(state_);
    return result;
  }
  was_engaged_ = true;

  ControlInput in;
  in.time_s = now_s;
  in.period_s = config_.period_s;
  in.engaged = true;
  in.just_engaged = mapped.just_engaged;
  in.target = mapped.target;
  in.target_twist = mapped.target_twist;
  in.q = robot_.q;
  in.tcp = tcp;
  in.tcp_twist = twist_of(robot_.tcp_twist);
  if (mapped.just_engaged) guard_.reset();
  const ControlOutput out = controller_->step(in);
  result.correction = out.correction;
  rec.correction = out.correction;
  // Whatever the controller asks for, the guard keeps it within the speed and joint limits.
  const GuardedCommand guarded =
      out.command ? guard_.limit(*out.command, robot_.q, robot_.qd, config_.period_s) : GuardedCommand{};
  rec.mapping_flags |= guarded.flags;
  if (guarded.command) {
    if (!send(*guarded.command, result) && result.send_status == ur::SendStatus::invalid_command) {
      halt(SupervisorState::invalid_input, result);
      return result;
    }
    moving_ = true;
  }
  state_ = SupervisorState::teleoperating;
  result.state = state_;
  rec.state = static_cast<std::uint8_t>(state_);
  return result;
}

}  // namespace urteleop::teleop
