#pragma once
// Motion generators of the simulated controller, one per URScript motion function. Each is
// planned once (from the target joint state when the motion starts) and then stepped once per
// controller cycle: `step(current target state, dt) → next target state`. Position profiles are
// evaluated in closed form at the elapsed time, so a movej or movel lands on its target and its
// line to machine precision whatever the cycle. Nothing here allocates; docs/SIMULATOR.md has
// the semantics in one place.

#include "urteleop/kinematics/kinematics.hpp"
#include "urteleop/math/pose.hpp"
#include "urteleop/math/types.hpp"

#include <Eigen/LU>

#include <cstdint>
#include <optional>

namespace urteleop::sim {

using math::JointVector;

/// Position, velocity and acceleration of the six joints (the controller's target or actual).
struct JointState {
  JointVector q_rad{};
  JointVector qd_radps{};
  JointVector qdd_radps2{};
};

/// Why a generator could not produce its next state.
enum class MotionFault : std::uint8_t {
  none,
  unreachable,  // movel: a pose on the line has no inverse kinematics solution
  singular,     // the Jacobian could not be inverted (speedl, stopl, movel speeds)
};

/// One cycle's output of a generator.
struct MotionStep {
  JointState state{};
  /// The URScript function has reached the point where it returns (arrived, t elapsed, at rest).
  bool returned{false};
  /// Nothing more to do: the arm holds still at `state` (movej/movel arrived, stop at rest).
  bool complete{false};
  MotionFault fault{MotionFault::none};
  /// The TCP twist [v; ω] (base frame) at `state`, when the generator knows it exactly (movel,
  /// speedl, stopl): spares the model a Jacobian.
  bool tcp_twist_known{false};
  math::Vec6 tcp_twist{math::Vec6::Zero()};
};

/// The Jacobian at one joint vector, factorised once and reused while the joints stay the same.
/// The model owns one and passes it to every step, so that a stream of speedl (each a new
/// generator) evaluates one Jacobian per cycle.
class JacobianCache {
 public:
  const Eigen::PartialPivLU<math::Mat6>& at(const kinematics::Kinematics& kin, const JointVector& q) {
    if (!valid_ || q != q_) {
      lu_.compute(kin.jacobian(q));
      q_ = q;
      valid_ = true;
    }
    return lu_;
  }
  /// The kinematics changed (a new TCP): the next at() factorises again.
  void invalidate() { valid_ = false; }

 private:
  Eigen::PartialPivLU<math::Mat6> lu_{};
  JointVector q_{};
  bool valid_{false};
};

/// What a generator's step may use besides its own plan: the arm's kinematics and the model's
/// Jacobian cache. Passed to every step, so that generators hold no pointers and the model
/// copies like a value.
struct MotionContext {
  const kinematics::Kinematics& kinematics;
  JacobianCache& jacobian;
  /// The actual joint state (encoders, before reporting noise) at the start of the cycle: what a
  /// closed-loop law (servoj) feeds back. Null: the generator uses the target it is given.
  const JointState* actual{nullptr};
};

/// A trapezoidal (triangular when too short) speed profile over a distance, from rest to rest.
struct Trapezoid {
  double distance{0.0};    // ≥ 0
  double accel{0.0};       // used acceleration (units/s²)
  double peak_speed{0.0};  // cruise speed, or the triangle's peak
  double ramp_s{0.0};      // duration of each of the acceleration and deceleration phases
  double duration_s{0.0};

  /// Fastest profile with acceleration ≤ a and speed ≤ v (a, v > 0).
  static Trapezoid for_limits(double distance, double accel, double speed);
  /// Profile taking exactly `duration_s`: keeps acceleration `accel` and lowers the cruise speed
  /// to fit; when `accel` is too low to cover the distance in time, the acceleration is raised
  /// to the triangle's 4·D/T².
  static Trapezoid for_duration(double distance, double accel, double duration_s);

  /// Distance covered, speed and acceleration at time t (clamped to [0, duration]).
  double position(double t) const;
  double speed(double t) const;
  double acceleration(double t) const;
};

/// movej: every joint on the straight joint-space line, the leading axis (largest move) on a
/// trapezoid at a and v, the others scaled to finish together; t > 0 sets the duration.
class MovejGenerator {
 public:
  MovejGenerator() = default;
  MovejGenerator(const JointVector& start, const JointVector& goal, double a_radps2, double v_radps, double t_s);
  MotionStep step(const JointState& current, double dt_s, MotionContext context);
  double duration_s() const { return profile_.duration_s; }
  const JointVector& goal() const { return goal_; }

 private:
  JointVector start_{};
  JointVector goal_{};
  Trapezoid profile_{};
  double elapsed_s_{0.0};
};

/// movel: the TCP on the straight line from the start pose to the goal, the orientation on the
/// SO(3) geodesic, both at the same path parameter. The position trapezoid runs at a, v (m/s²,
/// m/s) and the rotation angle at the same numbers in rad/s², rad/s; the slower one leads (so a
/// pure rotation still moves). Joints by IK nearest the previous joints each cycle; joint speeds
/// by the Jacobian's inverse.
class MovelGenerator {
 public:
  MovelGenerator() = default;
  MovelGenerator(const math::Pose& start, const math::Pose& goal, double a_mps2, double v_mps, double t_s);
  MotionStep step(const JointState& current, double dt_s, MotionContext context);
  double duration_s() const { return profile_.duration_s; }
  /// The pose at path parameter s ∈ [0, 1].
  math::Pose pose_at(double s) const;

 private:
  math::Pose start_{};
  math::Vec3 displacement_m_{math::Vec3::Zero()};
  math::Vec3 rotation_body_{math::Vec3::Zero()};  // log(R0ᵀ·R1)
  Trapezoid profile_{};
  double elapsed_s_{0.0};
};

/// speedj / stopj: the joint velocity moves linearly from its value at the start to the target,
/// the joint with the largest change at a, the others synchronised; then held. Positions are the
/// exact integral of that piecewise-linear velocity. Returns after t (speedj with t), when the
/// target speed is reached (no t), and is complete once a zero target is reached (stopj).
class JointVelocityGenerator {
 public:
  JointVelocityGenerator() = default;
  /// block_s < 0: return when the ramp ends.
  JointVelocityGenerator(const JointState& start, const JointVector& target_radps, double a_radps2, double block_s);
  MotionStep step(const JointState& current, double dt_s, MotionContext context);
  double ramp_s() const { return ramp_s_; }

 private:
  JointVector start_q_{};
  JointVector start_qd_{};
  JointVector target_qd_{};
  double ramp_s_{0.0};
  double block_s_{0.0};
  double elapsed_s_{0.0};
};

/// speedl / stopl: the TCP twist (base frame; linear m/s, angular rad/s) moves linearly from its
/// value at the start to the target, the linear part at a, the angular part at a_rot, each in a
/// straight line in velocity space; then held. The TCP follows a reference pose that integrates
/// the twist (position exactly, rotation per cycle on SO(3)); each cycle the joints are predicted
/// with the current joint speeds and one Newton step with the Jacobian's inverse at the current
/// joints brings them onto the reference, so no drift accumulates. Joint speeds are J⁻¹·twist at
/// the new joints.
class CartesianVelocityGenerator {
 public:
  CartesianVelocityGenerator() = default;
  /// `start_pose`: the TCP pose at start.q_rad; `start_twist`: the current TCP twist [v; ω].
  /// block_s < 0: return when the ramp ends.
  CartesianVelocityGenerator(const math::Pose& start_pose, const math::Vec6& start_twist,
                             const math::Vec6& target_twist, double a_mps2, double a_rot_radps2, double block_s);
  MotionStep step(const JointState& current, double dt_s, MotionContext context);
  /// The twist the profile prescribes at time t after the start.
  math::Vec6 twist_at(double t) const;
  double ramp_s() const;

 private:
  math::Vec6 start_twist_{math::Vec6::Zero()};
  math::Vec6 target_twist_{math::Vec6::Zero()};
  double linear_ramp_s_{0.0};
  double angular_ramp_s_{0.0};
  math::Vec3 start_position_m_{math::Vec3::Zero()};
  math::Vec3 reference_position_m_{math::Vec3::Zero()};
  math::Mat3 reference_rotation_{math::Mat3::Identity()};
  double block_s_{0.0};
  double elapsed_s_{0.0};
};

/// A speed profile along a path of `distance` that starts at speed v0 ≥ 0 (the tool speed a
/// preceding movep left), goes to the cruise speed v at `accel`, and ends at rest at `accel`.
/// When v0 is too fast to stop within the distance at `accel`, it decelerates harder, uniformly.
struct ProcessProfile {
  double distance{0.0};
  double start_speed{0.0};
  double cruise_speed{0.0};
  double first_ramp_s{0.0};  // v0 → cruise
  double cruise_s{0.0};
  double last_ramp_s{0.0};  // cruise → 0
  double duration_s{0.0};

  static ProcessProfile plan(double distance, double v0, double accel, double speed);
  double position(double t) const;
  double speed(double t) const;
};

/// movep, movec, servoc: the TCP along a tool-space path (a line, or a circular arc through a
/// via point) at constant tool speed, on a ProcessProfile over the path length. A line that only
/// rotates runs its angle at the same numbers in rad/s. The orientation follows the SO(3)
/// geodesic from the start to the goal at the path parameter, or (an arc in fixed mode) turns
/// with the tangent. Joints by IK nearest the previous joints each cycle, speeds by J⁻¹. With a
/// blend radius r > 0 it returns once the path left is ≤ r, so the next one takes over at speed.
class ToolPathGenerator {
 public:
  ToolPathGenerator() = default;
  static ToolPathGenerator line(const math::Pose& start, const math::Pose& goal, double v0, double a_mps2, double v_mps,
                                double blend_m);
  /// A movep taking over from a line that returned within its blend radius: from the start (on
  /// that line, before its end `corner_m`) a circular arc tangent to the old line and to the new
  /// one (corner → goal) leaving it as far past the corner as the start is before it, then the
  /// new line. A straight line from the start when the lines (nearly) align or reverse, or the
  /// new line is shorter than the blend.
  static ToolPathGenerator blended_line(const math::Pose& start, const math::Vec3& corner_m, const math::Pose& goal,
                                        double v0, double a_mps2, double v_mps, double blend_m);
  /// nullopt when start, via and goal positions are (nearly) on one line or coincide.
  static std::optional<ToolPathGenerator> arc(const math::Pose& start, const math::Vec3& via_m, const math::Pose& goal,
                                              bool fixed_orientation, double v0, double a_mps2, double v_mps,
                                              double blend_m);
  MotionStep step(const JointState& current, double dt_s, MotionContext context);
  /// The pose at path length σ ∈ [0, length()].
  math::Pose pose_at(double sigma) const;
  double length() const { return profile_.distance; }
  double duration_s() const { return profile_.duration_s; }
  /// Tool speed along the path at the last step (what a following movep starts from).
  double current_speed() const { return profile_.speed(elapsed_s_); }
  const math::Pose& goal() const { return goal_; }
  /// A line (possibly with a blend before it), not a movec arc.
  bool is_line() const { return !is_arc_; }

 private:
  /// The position and unit tangent at path length ℓ (metres along the path).
  void point_at(double ell, math::Vec3& position, math::Vec3& tangent) const;

  bool is_arc_{false};
  bool fixed_orientation_{false};
  math::Pose start_{};
  math::Pose goal_{};
  math::Vec3 displacement_m_{math::Vec3::Zero()};  // line
  math::Vec3 rotation_body_{math::Vec3::Zero()};   // log(R0ᵀ·R1)
  math::Vec3 center_m_{math::Vec3::Zero()};        // arc
  math::Vec3 axis_u_{math::Vec3::Zero()};          // arc: (start − centre)/radius
  math::Vec3 axis_w_{math::Vec3::Zero()};          // arc: normal × u
  math::Vec3 normal_{math::Vec3::Zero()};
  double radius_m_{0.0};
  double path_length_m_{0.0};  // ℓ at the end (0 for a pure rotation)
  // A blend arc before the line (blended_line): its length, and the line's start after it.
  double blend_arc_m_{0.0};
  math::Vec3 line_start_m_{math::Vec3::Zero()};
  double blend_m_{0.0};
  ProcessProfile profile_{};
  double elapsed_s_{0.0};
};

/// The joint limits a closed-loop generator saturates at (servoj).
struct JointMotionLimits {
  JointVector speed_radps{};
  double acceleration_radps2{0.0};
};

/// servoj: per joint, a proportional law on the error between the set-point and the actual
/// position projected forward by the lookahead time with the actual velocity (the projection
/// damps), saturated at the joint acceleration and speed limits and integrated over the cycle:
///   q̈ = gain · (q_set − (q_act + lookahead_time · q̇_act))
/// The set-point a servoj brings acts from the next cycle (the controller samples its inputs at
/// the start of a cycle). A set-point ramp is followed with the lag lookahead_time + one cycle;
/// the damping ratio is lookahead_time·√gain / 2, so a short lookahead overshoots and rings.
/// Returns `t` after the latest servoj (docs/SIMULATOR.md, "servoj").
class ServoGenerator {
 public:
  ServoGenerator() = default;
  ServoGenerator(const JointState& start, const JointVector& setpoint, double t_s, double lookahead_time_s, double gain,
                 const JointMotionLimits& limits);
  /// A new servoj while servoing: replaces the set-point and parameters, keeps the motion.
  void update(const JointVector& setpoint, double t_s, double lookahead_time_s, double gain);
  MotionStep step(const JointState& current, double dt_s, MotionContext context);

 private:
  JointVector setpoint_{};  // the latest servoj's, acting from the next cycle
  JointVector applied_{};   // the set-point this cycle's law uses
  JointMotionLimits limits_{};
  double block_s_{0.0};
  double lookahead_s_{0.1};
  double gain_{300.0};
  double elapsed_s_{0.0};
};

}  // namespace urteleop::sim
