#pragma once
// Device → robot target. A pure step function of (device sample, robot state, dt): clutch and
// indexing, scale and frame alignment, orientation mode, deadband, filtering, then the limits in
// the robot base frame (workspace box, TCP speed and acceleration, reachability, singularity).

#include "urteleop/device/input_device.hpp"
#include "urteleop/kinematics/kinematics.hpp"
#include "urteleop/math/filters.hpp"
#include "urteleop/math/pose.hpp"
#include "urteleop/teleop/joint_limits.hpp"

#include <cstddef>
#include <cstdint>

namespace urteleop::teleop {

using math::Mat3;
using math::Pose;
using math::Twist;
using math::Vec3;

enum class OrientationMode : std::uint8_t {
  full,           // the TCP turns as the stylus turns (relative to the engage pose)
  position_only,  // the TCP keeps the orientation it had when the clutch engaged
  locked,         // the TCP keeps the orientation it had when teleoperation started
};

/// Axis-aligned box in the robot base frame that the target may not leave. When the arm is
/// outside it on engage, the box is widened to where the arm is (per axis) and narrows again as
/// the target moves in: engaging never moves the arm, and it can only move back toward the box.
struct Workspace {
  Vec3 min_m{Vec3::Constant(-1.5)};
  Vec3 max_m{Vec3::Constant(1.5)};
};

/// Limits on the target's motion in the robot base frame.
struct MotionLimits {
  double linear_speed_mps{0.25};
  double angular_speed_radps{1.0};
  double linear_acceleration_mps2{1.5};
  double angular_acceleration_radps2{6.0};
  /// Commands keep every joint under this fraction of the model's joint speed limit (computed
  /// through the Jacobian before sending); the target keeps to kTargetJointShare of that, which
  /// leaves room for feedback. Near a singularity this slows the motion and stops it short.
  double joint_speed_fraction{0.8};
  /// Joint acceleration limit of the target and of the commands (rad/s², assumed: above what
  /// the Cartesian limits need away from singularities, far below what the joints can do).
  double joint_acceleration_radps2{10.0};
};

/// The share of the command's joint speed limit that the target may use.
inline constexpr double kTargetJointShare = 0.8;

struct MappingConfig {
  /// Robot displacement per device displacement (rotation is never scaled).
  double translation_scale{1.0};
  /// Rotation taking device-base vectors into the robot base frame.
  Mat3 device_to_robot{Mat3::Identity()};
  OrientationMode orientation_mode{OrientationMode::full};
  /// Buttons that engage the clutch while held; 0 = always engaged.
  std::uint32_t clutch_buttons{device::kButton1};
  /// Device motion smaller than this (relative to where the output rests) is ignored; the
  /// output then follows at this distance (backlash), so it never jumps. 0 = off.
  double deadband_m{0.0};
  double deadband_rad{0.0};
  /// Second-order Butterworth on the device pose; 0 = off.
  double filter_cutoff_hz{0.0};
  /// Rate devices: robot speed per unit of device twist.
  double rate_linear_scale{1.0};
  double rate_angular_scale{1.0};
  Workspace workspace{};
  MotionLimits limits{};
  /// Check that every target has an IK solution, and slow down near singularities.
  bool check_reachability{true};
};

/// Why the target did not simply follow the device this cycle (bit set).
namespace flag {
enum MappingFlag : std::uint32_t {
  workspace_clamped = 1U << 0,
  speed_limited = 1U << 1,
  acceleration_limited = 1U << 2,
  unreachable = 1U << 3,                 // no IK solution: the target held still
  singularity_slowdown = 1U << 4,        // condition number past the slow-down threshold
  singularity_stop = 1U << 5,            // past the stop threshold while approaching: held still
  invalid_sample = 1U << 6,              // a non-finite or invalid device sample: held still
  joint_speed_limited = 1U << 7,         // slowed to keep a joint under its speed limit
  joint_acceleration_limited = 1U << 8,  // slowed to keep a joint under the acceleration limit
  outside_workspace = 1U << 9,           // the arm was outside the box on engage: the box is widened
  command_limited = 1U << 10,            // the command guard reduced the controller's command
  implausible_state = 1U << 11,          // the robot state contradicts itself or the last one
};
}  // namespace flag
using flag::MappingFlag;

/// Short names of the flags set in `flags`, for status lines ("speed,joint-speed").
/// Writes into `out` (no allocation); returns the length written.
std::size_t describe_flags(std::uint32_t flags, char* out, std::size_t capacity) noexcept;

struct MappingOutput {
  bool engaged{false};
  bool just_engaged{false};  // the clutch closed this cycle (controllers re-anchor)
  bool just_disengaged{false};
  Pose target;            // robot base frame, after every limit
  Twist target_twist;     // the target's own velocity (feedforward), base frame
  Pose unlimited_target;  // what the device asked for, before the limits
  std::uint32_t flags{0};
  double condition_number{1.0};
};

/// The mapping's state. step() allocates nothing and never throws.
class Mapping {
 public:
  Mapping(const MappingConfig& config, const kinematics::Kinematics& kinematics);

  const MappingConfig& config() const { return config_; }

  /// Forgets the clutch state and the target; the next step starts from `robot_tcp`.
  void reset();
  /// After a gap in the data (the target was held): the next engaged step anchors the device
  /// where it is now and the robot side on the held target, so the target continues from
  /// where it stood, at rest, whatever the hand did meanwhile.
  void reanchor() noexcept { reanchor_ = engaged_; }

  /// One cycle. `robot_tcp`, `robot_q`: the robot's latest actual TCP pose and joints. For a
  /// rate device the sample's twist is the command; for an absolute device its pose.
  MappingOutput step(const device::DeviceSample& sample, device::DeviceKind kind, const Pose& robot_tcp,
                     const math::JointVector& robot_q, double dt_s);

  // What force feedback reads (docs/FORCE.md): the engage anchors, the box in effect, the
  // wanted (unlimited) and the limited target of the last step.
  bool engaged() const { return engaged_; }
  const Pose& device_anchor() const { return device_anchor_; }
  const Pose& robot_anchor() const { return robot_anchor_; }
  const Vec3& box_min() const { return box_min_; }
  const Vec3& box_max() const { return box_max_; }
  const Pose& wanted_target() const { return wanted_previous_; }
  const Pose& limited_target() const { return target_; }

 private:
  MappingOutput hold(MappingOutput out, std::uint32_t flag) const;
  void widen_workspace_to(const Vec3& position_m);
  void anchor_device(const device::DeviceSample& sample);
  Pose absolute_target(const device::DeviceSample& sample, double dt_s);
  Pose rate_target(const device::DeviceSample& sample, double dt_s) const;
  void limit(const Pose& wanted, const math::JointVector& robot_q, double dt_s, MappingOutput& out);

  MappingConfig config_;
  const kinematics::Kinematics* kinematics_;

  bool started_{false};
  bool engaged_{false};
  bool reanchor_{false};
  Mat3 locked_rotation_{Mat3::Identity()};  // OrientationMode::locked
  // Captured on engage (indexing).
  Pose device_anchor_;
  Pose robot_anchor_;
  // Device pose after deadband and filter, relative to nothing (device base frame).
  Vec3 device_position_rest_{Vec3::Zero()};
  Mat3 device_rotation_rest_{Mat3::Identity()};
  math::Butterworth2<3> position_filter_;
  math::Butterworth2<3> rotation_filter_;  // on log(R · R_anchorᵀ)
  // The wanted (unlimited) target of the previous cycle, and the limited target and its velocity.
  Pose wanted_previous_;
  Pose target_;
  Twist target_twist_;
  math::JointVector target_q_{};
  math::JointVector target_qd_{};  // the target's joint velocity (acceleration limit)
  JointLimits joint_limits_;
  // The workspace in effect: the configured box, widened to where the arm was on engage.
  Vec3 box_min_{Vec3::Zero()};
  Vec3 box_max_{Vec3::Zero()};
};

}  // namespace urteleop::teleop
