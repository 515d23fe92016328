// Motion generators: closed-form profiles evaluated at the elapsed time (see motion.hpp).

#include "urteleop/sim/model/motion.hpp"

#include "urteleop/math/lie.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>

namespace urteleop::sim {

namespace {

using math::Mat3;
using math::Mat6;
using math::Vec3;
using math::Vec6;

/// Accumulated cycle times are sums of rounded doubles: a deadline counts as reached when the
/// elapsed time is within this of it (far below any cycle, far above the rounding).
constexpr double kTimeEpsilon_s = 1e-9;

bool reached(double elapsed_s, double deadline_s) { return elapsed_s >= deadline_s - kTimeEpsilon_s; }

Eigen::Map<const Vec6> eigen_joints(const JointVector& v) { return Eigen::Map<const Vec6>(v.data()); }
JointVector as_joints(const Vec6& v) { return {v[0], v[1], v[2], v[3], v[4], v[5]}; }

/// Ramp of a value from v0 to v1 over ramp_s, then held: value at t and its integral from 0.
struct LinearRamp {
  double ramp_s;
  double fraction(double t) const { return ramp_s > 0.0 ? std::min(t / ramp_s, 1.0) : 1.0; }
  /// ∫₀ᵗ fraction(τ) dτ.
  double fraction_integral(double t) const {
    if (ramp_s <= 0.0) return t;
    if (t <= ramp_s) return t * t / (2.0 * ramp_s);
    return ramp_s / 2.0 + (t - ramp_s);
  }
};

/// Twist → joint speeds at q; false when the Jacobian cannot be inverted.
bool joint_speeds_for(const kinematics::Kinematics& kin, JacobianCache& jacobian, const JointVector& q,
                      const Vec6& twist, Vec6& qd) {
  if (twist.isZero(0.0)) {
    qd.setZero();
    return true;
  }
  qd = jacobian.at(kin, q).solve(twist);
  return qd.allFinite();
}

JointVector finite_difference(const JointVector& now, const JointVector& before, double dt_s) {
  JointVector d{};
  for (std::size_t i = 0; i < 6; ++i) d[i] = (now[i] - before[i]) / dt_s;
  return d;
}

/// The state to hold when a generator cannot go on: where the arm is, at rest.
MotionStep faulted(const JointState& current, MotionFault fault) {
  MotionStep out;
  out.state.q_rad = current.q_rad;
  out.returned = true;
  out.complete = true;
  out.fault = fault;
  return out;
}

}  // namespace

// --- Trapezoid ---------------------------------------------------------------------------------

Trapezoid Trapezoid::for_limits(double distance, double accel, double speed) {
  Trapezoid p;
  if (!(distance > 0.0) || !(accel > 0.0) || !(speed > 0.0)) return p;
  p.distance = distance;
  p.accel = accel;
  const double ramp = speed / accel;
  if (distance >= speed * ramp) {
    p.peak_speed = speed;
    p.ramp_s = ramp;
    p.duration_s = distance / speed + ramp;
  } else {
    p.ramp_s = std::sqrt(distance / accel);
    p.peak_speed = accel * p.ramp_s;
    p.duration_s = 2.0 * p.ramp_s;
  }
  return p;
}

Trapezoid Trapezoid::for_duration(double distance, double accel, double duration_s) {
  Trapezoid p;
  p.duration_s = std::max(duration_s, 0.0);
  if (!(distance > 0.0) || !(duration_s > 0.0)) return p;
  p.distance = distance;
  const double discriminant = duration_s * duration_s - 4.0 * distance / accel;
  if (accel > 0.0 && discriminant >= 0.0) {
    // Cruise speed v from D = v·(T − v/a), the smaller root in its cancellation-free form.
    p.accel = accel;
    p.peak_speed = 2.0 * distance / (duration_s + std::sqrt(discriminant));
    p.ramp_s = p.peak_speed / accel;
  } else {
    p.accel = 4.0 * distance / (duration_s * duration_s);
    p.ramp_s = duration_s / 2.0;
    p.peak_speed = p.accel * p.ramp_s;
  }
  return p;
}

double Trapezoid::position(double t) const {
  if (t <= 0.0) return 0.0;
  if (t >= duration_s) return distance;
  if (t < ramp_s) return 0.5 * accel * t * t;
  const double to_go = duration_s - t;
  if (to_go < ramp_s) return distance - 0.5 * accel * to_go * to_go;
  return 0.5 * accel * ramp_s * ramp_s + peak_speed * (t - ramp_s);
}

double Trapezoid::speed(double t) const {
  if (t <= 0.0 || t >= duration_s) return 0.0;
  if (t < ramp_s) return accel * t;
  const double to_go = duration_s - t;
  if (to_go < ramp_s) return accel * to_go;
  return peak_speed;
}

double Trapezoid::acceleration(double t) const {
  if (t <= 0.0 || t >= duration_s) return 0.0;
  if (t < ramp_s) return accel;
  if (duration_s - t < ramp_s) return -accel;
  return 0.0;
}

// --- movej -------------------------------------------------------------------------------------

MovejGenerator::MovejGenerator(const JointVector& start, const JointVector& goal, double a_radps2, double v_radps,
                               double t_s)
    : start_(start), goal_(goal) {
  double leading = 0.0;
  for (std::size_t i = 0; i < 6; ++i) leading = std::max(leading, std::abs(goal[i] - start[i]));
  profile_ =
      t_s > 0.0 ? Trapezoid::for_duration(leading, a_radps2, t_s) : Trapezoid::for_limits(leading, a_radps2, v_radps);
}

MotionStep MovejGenerator::step(const JointState& /*current*/, double dt_s, MotionContext /*context*/) {
  elapsed_s_ += dt_s;
  MotionStep out;
  if (reached(elapsed_s_, profile_.duration_s) || profile_.distance <= 0.0) {
    out.state.q_rad = goal_;  // also for a zero move, which with t > 0 waits t
    out.returned = out.complete = reached(elapsed_s_, profile_.duration_s);
    return out;
  }
  const double s = profile_.position(elapsed_s_) / profile_.distance;
  const double sd = profile_.speed(elapsed_s_) / profile_.distance;
  const double sdd = profile_.acceleration(elapsed_s_) / profile_.distance;
  for (std::size_t i = 0; i < 6; ++i) {
    const double delta = goal_[i] - start_[i];
    out.state.q_rad[i] = start_[i] + delta * s;
    out.state.qd_radps[i] = delta * sd;
    out.state.qdd_radps2[i] = delta * sdd;
  }
  return out;
}

// --- movel -------------------------------------------------------------------------------------

MovelGenerator::MovelGenerator(const math::Pose& start, const math::Pose& goal, double a_mps2, double v_mps, double t_s)
    : start_(start),
      displacement_m_(goal.position_m - start.position_m),
      rotation_body_(math::log_so3(start.rotation.transpose() * goal.rotation)) {
  const double length_m = displacement_m_.norm();
  const double angle_rad = rotation_body_.norm();
  const Trapezoid linear = Trapezoid::for_limits(length_m, a_mps2, v_mps);
  const Trapezoid angular = Trapezoid::for_limits(angle_rad, a_mps2, v_mps);
  const double leading = linear.duration_s >= angular.duration_s ? length_m : angle_rad;
  profile_ = t_s > 0.0 ? Trapezoid::for_duration(leading, a_mps2, t_s)
                       : (linear.duration_s >= angular.duration_s ? linear : angular);
}

math::Pose MovelGenerator::pose_at(double s) const {
  return {start_.position_m + s * displacement_m_, start_.rotation * math::exp_so3(s * rotation_body_)};
}

MotionStep MovelGenerator::step(const JointState& current, double dt_s, MotionContext context) {
  elapsed_s_ += dt_s;
  const bool arrived = reached(elapsed_s_, profile_.duration_s) || profile_.distance <= 0.0;
  const double s = arrived ? 1.0 : profile_.position(elapsed_s_) / profile_.distance;
  const double sd = arrived ? 0.0 : profile_.speed(elapsed_s_) / profile_.distance;

  const auto q = context.kinematics.inverse_nearest(pose_at(s), current.q_rad);
  if (!q) return faulted(current, MotionFault::unreachable);
  MotionStep out;
  out.state.q_rad = *q;
  // TCP twist of the path: v = Δp·ṡ; ω (base) = R(s)·w·ṡ = R0·w·ṡ, since exp(s[w]×)·w = w.
  Vec6 twist;
  twist << displacement_m_ * sd, start_.rotation * rotation_body_ * sd;
  Vec6 qd;
  if (!joint_speeds_for(context.kinematics, context.jacobian, *q, twist, qd))
    return faulted(current, MotionFault::singular);
  out.state.qd_radps = as_joints(qd);
  out.state.qdd_radps2 = finite_difference(out.state.qd_radps, current.qd_radps, dt_s);
  out.tcp_twist_known = true;
  out.tcp_twist = twist;
  out.returned = out.complete = arrived && reached(elapsed_s_, profile_.duration_s);
  return out;
}

// --- speedj / stopj ----------------------------------------------------------------------------

JointVelocityGenerator::JointVelocityGenerator(const JointState& start, const JointVector& target_radps,
                                               double a_radps2, double block_s)
    : start_q_(start.q_rad), start_qd_(start.qd_radps), target_qd_(target_radps), block_s_(block_s) {
  double largest_change = 0.0;
  for (std::size_t i = 0; i < 6; ++i)
    largest_change = std::max(largest_change, std::abs(target_radps[i] - start.qd_radps[i]));
  ramp_s_ = (largest_change > 0.0 && a_radps2 > 0.0) ? largest_change / a_radps2 : 0.0;
}

MotionStep JointVelocityGenerator::step(const JointState& /*current*/, double dt_s, MotionContext /*context*/) {
  elapsed_s_ += dt_s;
  const LinearRamp ramp{ramp_s_};
  const double f = ramp.fraction(elapsed_s_);
  const double f_integral = ramp.fraction_integral(elapsed_s_);
  const bool ramping = elapsed_s_ < ramp_s_;
  MotionStep out;
  bool at_rest_target = true;
  for (std::size_t i = 0; i < 6; ++i) {
    const double change = target_qd_[i] - start_qd_[i];
    out.state.q_rad[i] = start_q_[i] + start_qd_[i] * elapsed_s_ + change * f_integral;
    out.state.qd_radps[i] = start_qd_[i] + change * f;
    out.state.qdd_radps2[i] = ramping ? change / ramp_s_ : 0.0;
    at_rest_target = at_rest_target && target_qd_[i] == 0.0;
  }
  const bool ramp_done = reached(elapsed_s_, ramp_s_);
  if (ramp_done) out.state.qd_radps = target_qd_;
  out.returned = block_s_ < 0.0 ? ramp_done : reached(elapsed_s_, block_s_);
  out.complete = at_rest_target && ramp_done;
  return out;
}

// --- speedl / stopl ----------------------------------------------------------------------------

CartesianVelocityGenerator::CartesianVelocityGenerator(const math::Pose& start_pose, const Vec6& start_twist,
                                                       const Vec6& target_twist, double a_mps2, double a_rot_radps2,
                                                       double block_s)
    : start_twist_(start_twist), target_twist_(target_twist), block_s_(block_s) {
  const double linear_change = (target_twist.head<3>() - start_twist.head<3>()).norm();
  const double angular_change = (target_twist.tail<3>() - start_twist.tail<3>()).norm();
  linear_ramp_s_ = (linear_change > 0.0 && a_mps2 > 0.0) ? linear_change / a_mps2 : 0.0;
  angular_ramp_s_ = (angular_change > 0.0 && a_rot_radps2 > 0.0) ? angular_change / a_rot_radps2 : 0.0;
  start_position_m_ = reference_position_m_ = start_pose.position_m;
  reference_rotation_ = start_pose.rotation;
}

double CartesianVelocityGenerator::ramp_s() const { return std::max(linear_ramp_s_, angular_ramp_s_); }

Vec6 CartesianVelocityGenerator::twist_at(double t) const {
  const double fl = LinearRamp{linear_ramp_s_}.fraction(t);
  const double fa = LinearRamp{angular_ramp_s_}.fraction(t);
  Vec6 twist;
  twist << start_twist_.head<3>() + fl * (target_twist_.head<3>() - start_twist_.head<3>()),
      start_twist_.tail<3>() + fa * (target_twist_.tail<3>() - start_twist_.tail<3>());
  return twist;
}

MotionStep CartesianVelocityGenerator::step(const JointState& current, double dt_s, MotionContext context) {
  const double t0 = elapsed_s_;
  elapsed_s_ += dt_s;
  const double t1 = elapsed_s_;
  const LinearRamp linear{linear_ramp_s_};
  const LinearRamp angular{angular_ramp_s_};

  // Reference pose: the position is the exact integral from the start; the rotation advances by
  // this cycle's integral of ω (exact while ω keeps its direction).
  const Vec3 v0 = start_twist_.head<3>();
  const Vec3 w0 = start_twist_.tail<3>();
  const Vec3 dv = target_twist_.head<3>() - v0;
  const Vec3 dw = target_twist_.tail<3>() - w0;
  reference_position_m_ = start_position_m_ + v0 * t1 + dv * linear.fraction_integral(t1);
  const Vec3 rotation_step = w0 * dt_s + dw * (angular.fraction_integral(t1) - angular.fraction_integral(t0));
  reference_rotation_ = math::exp_so3(rotation_step) * reference_rotation_;

  // Predict with the current joint speeds, then one Newton step onto the reference from there.
  // The prediction is off by O(dt²); the Jacobian used is the one at the current joints (off by
  // O(dt) from the predicted ones), so the residual left is O(dt³), and the next cycle removes it.
  const JointVector predicted = as_joints(eigen_joints(current.q_rad) + dt_s * eigen_joints(current.qd_radps));
  const math::Pose pose = context.kinematics.forward(predicted);
  Vec6 error;
  error << reference_position_m_ - pose.position_m, math::log_so3(reference_rotation_ * pose.rotation.transpose());
  Vec6 dq = Vec6::Zero();
  if (!error.isZero(0.0)) {  // (at rest on the reference, also at a singular pose: nothing to do)
    dq = context.jacobian.at(context.kinematics, current.q_rad).solve(error);
    if (!dq.allFinite()) return faulted(current, MotionFault::singular);
  }

  MotionStep out;
  out.state.q_rad = as_joints(eigen_joints(predicted) + dq);
  const Vec6 twist = twist_at(t1);
  Vec6 qd;  // (this factorisation is the one the next cycle's Newton step finds in the cache)
  if (!joint_speeds_for(context.kinematics, context.jacobian, out.state.q_rad, twist, qd))
    return faulted(current, MotionFault::singular);
  out.state.qd_radps = as_joints(qd);
  out.state.qdd_radps2 = finite_difference(out.state.qd_radps, current.qd_radps, dt_s);
  out.tcp_twist_known = true;
  out.tcp_twist = twist;
  const bool ramp_done = reached(t1, ramp_s());
  out.returned = block_s_ < 0.0 ? ramp_done : reached(t1, block_s_);
  out.complete = ramp_done && target_twist_.isZero(0.0);
  return out;
}

// --- servoj ------------------------------------------------------------------------------------

ServoGenerator::ServoGenerator(const JointState& start, const JointVector& setpoint, double t_s,
                               double lookahead_time_s, double gain, const JointMotionLimits& limits)
    : applied_(start.q_rad), limits_(limits) {
  update(setpoint, t_s, lookahead_time_s, gain);
}

void ServoGenerator::update(const JointVector& setpoint, double t_s, double lookahead_time_s, double gain) {
  setpoint_ = setpoint;
  block_s_ = t_s;
  lookahead_s_ = std::max(lookahead_time_s, 0.0);
  gain_ = std::max(gain, 0.0);
  elapsed_s_ = 0.0;
}

MotionStep ServoGenerator::step(const JointState& current, double dt_s, MotionContext context) {
  elapsed_s_ += dt_s;
  const JointState& feedback = context.actual != nullptr ? *context.actual : current;
  const double a_max = limits_.acceleration_radps2;
  MotionStep out;
  for (std::size_t i = 0; i < 6; ++i) {
    const double projected = feedback.q_rad[i] + lookahead_s_ * feedback.qd_radps[i];
    const double accel = std::clamp(gain_ * (applied_[i] - projected), -a_max, a_max);
    const double v_max = limits_.speed_radps[i];
    const double qd = std::clamp(current.qd_radps[i] + accel * dt_s, -v_max, v_max);
    // Trapezoidal integration: the mean speed over the cycle stays within the limit, too.
    out.state.q_rad[i] = current.q_rad[i] + 0.5 * (current.qd_radps[i] + qd) * dt_s;
    out.state.qd_radps[i] = qd;
    out.state.qdd_radps2[i] = (qd - current.qd_radps[i]) / dt_s;
  }
  applied_ = setpoint_;
  out.returned = reached(elapsed_s_, block_s_);
  return out;
}

// --- movep / movec / servoc --------------------------------------------------------------------

ProcessProfile ProcessProfile::plan(double distance, double v0, double accel, double speed) {
  ProcessProfile p;
  if (!(distance > 0.0) || !(accel > 0.0) || !(speed > 0.0)) return p;
  p.distance = distance;
  p.start_speed = std::max(v0, 0.0);
  const double v_start = p.start_speed;
  if (v_start * v_start >= 2.0 * accel * distance) {
    // Too fast to stop at `accel`: decelerate uniformly over the whole distance.
    p.cruise_speed = v_start;
    p.last_ramp_s = 2.0 * distance / v_start;
    p.duration_s = p.last_ramp_s;
    return p;
  }
  p.cruise_speed = std::min(speed, std::sqrt(accel * distance + 0.5 * v_start * v_start));
  p.first_ramp_s = std::abs(p.cruise_speed - v_start) / accel;
  p.last_ramp_s = p.cruise_speed / accel;
  const double ramps_m = 0.5 * (v_start + p.cruise_speed) * p.first_ramp_s + 0.5 * p.cruise_speed * p.last_ramp_s;
  p.cruise_s = std::max(distance - ramps_m, 0.0) / p.cruise_speed;
  p.duration_s = p.first_ramp_s + p.cruise_s + p.last_ramp_s;
  return p;
}

double ProcessProfile::position(double t) const {
  if (t <= 0.0) return 0.0;
  if (t >= duration_s) return distance;
  const double v0 = start_speed;
  const double vc = cruise_speed;
  if (t < first_ramp_s) return v0 * t + 0.5 * (vc - v0) / first_ramp_s * t * t;
  const double first_m = 0.5 * (v0 + vc) * first_ramp_s;
  if (t < first_ramp_s + cruise_s) return first_m + vc * (t - first_ramp_s);
  // The last ramp, measured back from the end, so the profile lands on `distance` exactly.
  const double to_go = duration_s - t;
  return distance - 0.5 * vc / last_ramp_s * to_go * to_go;
}

double ProcessProfile::speed(double t) const {
  if (t <= 0.0) return start_speed;
  if (t >= duration_s) return 0.0;
  if (t < first_ramp_s) return start_speed + (cruise_speed - start_speed) * t / first_ramp_s;
  if (t < first_ramp_s + cruise_s) return cruise_speed;
  return cruise_speed * (duration_s - t) / last_ramp_s;
}

ToolPathGenerator ToolPathGenerator::line(const math::Pose& start, const math::Pose& goal, double v0, double a_mps2,
                                          double v_mps, double blend_m) {
  ToolPathGenerator g;
  g.start_ = start;
  g.goal_ = goal;
  g.line_start_m_ = start.position_m;
  g.displacement_m_ = goal.position_m - start.position_m;
  g.path_length_m_ = g.displacement_m_.norm();
  g.rotation_body_ = math::log_so3(start.rotation.transpose() * goal.rotation);
  g.blend_m_ = blend_m;
  // The larger of length and angle leads (as movel's slower part leads at equal a, v).
  g.profile_ = ProcessProfile::plan(std::max(g.path_length_m_, g.rotation_body_.norm()), v0, a_mps2, v_mps);
  return g;
}

ToolPathGenerator ToolPathGenerator::blended_line(const math::Pose& start, const Vec3& corner_m, const math::Pose& goal,
                                                  double v0, double a_mps2, double v_mps, double blend_m) {
  const Vec3 in = corner_m - start.position_m;
  const Vec3 out = goal.position_m - corner_m;
  const double before_m = in.norm();
  const double after_m = out.norm();
  constexpr double kMinBlend_m = 1e-9;
  if (!(before_m > kMinBlend_m) || !(after_m > before_m)) return line(start, goal, v0, a_mps2, v_mps, blend_m);
  const Vec3 d1 = in / before_m;
  const Vec3 d2 = out / after_m;
  const double turn = std::acos(std::clamp(d1.dot(d2), -1.0, 1.0));
  constexpr double kMinTurn_rad = 1e-6;              // straight on: no arc needed
  constexpr double kMaxTurn_rad = math::kPi - 1e-3;  // a reversal: no tangent circle to speak of
  if (turn < kMinTurn_rad || turn > kMaxTurn_rad) return line(start, goal, v0, a_mps2, v_mps, blend_m);

  ToolPathGenerator g = line(start, goal, v0, a_mps2, v_mps, blend_m);
  // The circle tangent to d1 at the start and to d2 at corner + before·d2: radius before/tan(turn/2).
  const Vec3 inward = (d2 - d1.dot(d2) * d1).normalized();
  g.radius_m_ = before_m / std::tan(0.5 * turn);
  g.center_m_ = start.position_m + g.radius_m_ * inward;
  g.axis_u_ = -inward;
  g.axis_w_ = d1;
  g.blend_arc_m_ = g.radius_m_ * turn;
  g.line_start_m_ = corner_m + before_m * d2;
  g.displacement_m_ = goal.position_m - g.line_start_m_;
  g.path_length_m_ = g.blend_arc_m_ + g.displacement_m_.norm();
  g.profile_ = ProcessProfile::plan(std::max(g.path_length_m_, g.rotation_body_.norm()), v0, a_mps2, v_mps);
  return g;
}

std::optional<ToolPathGenerator> ToolPathGenerator::arc(const math::Pose& start, const Vec3& via_m,
                                                        const math::Pose& goal, bool fixed_orientation, double v0,
                                                        double a_mps2, double v_mps, double blend_m) {
  // Circumcentre of the triangle (start, via, goal), with the start at the origin.
  const Vec3 u = via_m - start.position_m;
  const Vec3 v = goal.position_m - start.position_m;
  const Vec3 w = u.cross(v);
  const double w2 = w.squaredNorm();
  constexpr double kCollinear_m4 = 1e-18;  // |u × v|² of 1 µm² triangles: no circle to speak of
  if (!(w2 > kCollinear_m4)) return std::nullopt;
  const Vec3 centre_offset = (u.squaredNorm() * v.cross(w) + v.squaredNorm() * w.cross(u)) / (2.0 * w2);
  ToolPathGenerator g;
  g.is_arc_ = true;
  g.fixed_orientation_ = fixed_orientation;
  g.start_ = start;
  g.goal_ = goal;
  g.center_m_ = start.position_m + centre_offset;
  g.radius_m_ = centre_offset.norm();
  g.normal_ = w / std::sqrt(w2);  // start → via → goal runs counter-clockwise about it
  g.axis_u_ = -centre_offset / g.radius_m_;
  g.axis_w_ = g.normal_.cross(g.axis_u_);
  const Vec3 to_goal = goal.position_m - g.center_m_;
  double angle = std::atan2(to_goal.dot(g.axis_w_), to_goal.dot(g.axis_u_));
  if (angle <= 0.0) angle += 2.0 * math::kPi;
  g.rotation_body_ = math::log_so3(start.rotation.transpose() * goal.rotation);
  g.blend_m_ = blend_m;
  g.path_length_m_ = g.radius_m_ * angle;
  g.profile_ = ProcessProfile::plan(g.path_length_m_, v0, a_mps2, v_mps);
  return g;
}

void ToolPathGenerator::point_at(double ell, Vec3& position, Vec3& tangent) const {
  if (is_arc_ || ell < blend_arc_m_) {
    const double phi = ell / radius_m_;
    position = center_m_ + radius_m_ * (std::cos(phi) * axis_u_ + std::sin(phi) * axis_w_);
    tangent = -std::sin(phi) * axis_u_ + std::cos(phi) * axis_w_;
    return;
  }
  const double line_m = path_length_m_ - blend_arc_m_;
  const double along = line_m > 0.0 ? (ell - blend_arc_m_) / line_m : 1.0;
  position = line_start_m_ + along * displacement_m_;
  tangent = line_m > 0.0 ? Vec3(displacement_m_ / line_m) : Vec3::Zero();
}

math::Pose ToolPathGenerator::pose_at(double sigma) const {
  const double s = profile_.distance > 0.0 ? sigma / profile_.distance : 1.0;
  const double ell = s * path_length_m_;
  Vec3 position;
  Vec3 tangent;
  point_at(ell, position, tangent);
  if (is_arc_ && fixed_orientation_) return {position, math::exp_so3((ell / radius_m_) * normal_) * start_.rotation};
  return {position, start_.rotation * math::exp_so3(s * rotation_body_)};
}

MotionStep ToolPathGenerator::step(const JointState& current, double dt_s, MotionContext context) {
  elapsed_s_ += dt_s;
  const double distance = profile_.distance;
  const bool arrived = reached(elapsed_s_, profile_.duration_s) || distance <= 0.0;
  const double sigma = arrived ? distance : profile_.position(elapsed_s_);
  const double sigma_dot = arrived ? 0.0 : profile_.speed(elapsed_s_);

  // The arrival pose is the goal itself, not the path's end computed in floating point (an arc
  // in fixed mode ends in the orientation the tangent gave it).
  const math::Pose pose = arrived && !(is_arc_ && fixed_orientation_) ? goal_ : pose_at(sigma);
  const auto q = context.kinematics.inverse_nearest(pose, current.q_rad);
  if (!q) return faulted(current, MotionFault::unreachable);
  MotionStep out;
  out.state.q_rad = *q;
  Vec6 twist = Vec6::Zero();
  if (distance > 0.0 && sigma_dot != 0.0) {
    const double s_dot = sigma_dot / distance;
    const double ell_dot = path_length_m_ * s_dot;  // tool speed along the path, m/s
    Vec3 position;
    Vec3 tangent;
    point_at(sigma / distance * path_length_m_, position, tangent);
    const Vec3 omega = is_arc_ && fixed_orientation_ ? Vec3(normal_ * (ell_dot / radius_m_))
                                                     : Vec3(start_.rotation * rotation_body_ * s_dot);
    twist << tangent * ell_dot, omega;
  }
  Vec6 qd;
  if (!joint_speeds_for(context.kinematics, context.jacobian, *q, twist, qd))
    return faulted(current, MotionFault::singular);
  out.state.qd_radps = as_joints(qd);
  out.state.qdd_radps2 = finite_difference(out.state.qd_radps, current.qd_radps, dt_s);
  out.tcp_twist_known = true;
  out.tcp_twist = twist;
  out.complete = arrived;
  // The blend radius is measured along the path, in the leading unit.
  out.returned = arrived || (blend_m_ > 0.0 && distance - sigma <= blend_m_);
  return out;
}

}  // namespace urteleop::sim
