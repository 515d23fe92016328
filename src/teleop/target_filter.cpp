#include "urteleop/teleop/target_filter.hpp"

#include "urteleop/math/lie.hpp"

#include <algorithm>
#include <cmath>

namespace urteleop::teleop {

namespace {

// The largest acceleration a ≥ 0 after which braking at full jerk keeps the velocity at or
// below `headroom` above the current one: a·dt + a²/(2J) ≤ headroom.
double largest_safe_acceleration(double headroom, double jerk, double dt) {
  if (headroom <= 0.0) return 0.0;
  return jerk * (std::sqrt(dt * dt + 2.0 * headroom / jerk) - dt);
}

}  // namespace

AxisState step_axis(const AxisState& s, double error, double target_velocity, const TargetFilterLimits& lim,
                    double time_constant_s, double dt) noexcept {
  const double v_max = lim.speed;
  const double a_max = lim.acceleration;
  const double j_max = lim.jerk;
  // The velocity answers the wanted one about one ramp later (the acceleration has to turn at
  // the jerk limit), so the error is judged where that lag will leave it: the filter starts
  // braking early instead of passing the target.
  const double ramp_s = std::max(time_constant_s, a_max / j_max);
  const double v_target = std::clamp(target_velocity, -v_max, v_max);
  const double lagged_error = error - (s.velocity - v_target) * ramp_s;
  // Wanted velocity: follow the target's, close the error no faster than braking allows (at
  // half the acceleration), proportionally near the target.
  const double distance = std::abs(lagged_error);
  const double closing = std::min(std::sqrt(a_max * distance), distance / time_constant_s);
  const double v_wanted = std::clamp(v_target + std::copysign(closing, lagged_error), -v_max, v_max);
  const double a_wanted = std::clamp((v_wanted - s.velocity) / ramp_s, -a_max, a_max);
  // The jerk limit, then the acceleration limit (a clamp into [−A, A] never moves further).
  double a = s.acceleration + std::clamp(a_wanted - s.acceleration, -j_max * dt, j_max * dt);
  a = std::clamp(a, -a_max, a_max);
  // The velocity limit: hold the acceleration back while braking it at full jerk still keeps
  // the velocity within ±v_max, never faster than the jerk allows.
  const double up = largest_safe_acceleration(v_max - s.velocity, j_max, dt);
  const double down = -largest_safe_acceleration(v_max + s.velocity, j_max, dt);
  if (a > up) a = std::max(up, s.acceleration - j_max * dt);
  if (a < down) a = std::min(down, s.acceleration + j_max * dt);
  return {s.velocity + a * dt, a};
}

void TargetFilter::reset(const math::Pose& pose) noexcept {
  state_ = FilteredTarget{};
  state_.pose = pose;
  started_ = true;
}

const FilteredTarget& TargetFilter::step(const math::Pose& target, const math::Twist& target_twist, double dt_s,
                                         bool* refused) noexcept {
  const bool finite = target.position_m.allFinite() && target.rotation.allFinite() &&
                      target_twist.vector().allFinite() && std::isfinite(dt_s) && dt_s > 0.0;
  if (refused != nullptr) *refused = !finite;
  if (!finite) return state_;
  if (!started_ || !config_.enabled) {
    state_ = FilteredTarget{};
    state_.pose = target;
    state_.twist = target_twist;
    started_ = true;
    return state_;
  }
  // The target is for the end of this step: compare it with where the filter would be then at
  // its present velocity, else the filter settles one step ahead of a moving target.
  const math::Pose coasting = math::integrate_twist(state_.pose, state_.twist, dt_s);
  const math::Vec3 position_error = target.position_m - coasting.position_m;
  const math::Vec3 rotation_error = math::log_so3(target.rotation * coasting.rotation.transpose());
  for (int i = 0; i < 3; ++i) {
    const AxisState p = step_axis({state_.twist.linear_mps[i], state_.linear_acceleration[i]}, position_error[i],
                                  target_twist.linear_mps[i], config_.linear, config_.time_constant_s, dt_s);
    state_.twist.linear_mps[i] = p.velocity;
    state_.linear_acceleration[i] = p.acceleration;
    const AxisState r = step_axis({state_.twist.angular_radps[i], state_.angular_acceleration[i]}, rotation_error[i],
                                  target_twist.angular_radps[i], config_.angular, config_.time_constant_s, dt_s);
    state_.twist.angular_radps[i] = r.velocity;
    state_.angular_acceleration[i] = r.acceleration;
  }
  state_.pose = math::integrate_twist(state_.pose, state_.twist, dt_s);
  return state_;
}

}  // namespace urteleop::teleop
