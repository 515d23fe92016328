#pragma once
// A jerk-limited online filter between the mapping and the controllers: the controllers track
// a target whose velocity, acceleration and jerk stay within limits, whatever the hand's noise
// does to the mapping's target. A pure step function of (raw target, its twist, dt); holds no
// heap memory and never throws. Property-tested (tests/teleop/target_filter_test.cpp).
//
// Each axis of the base frame (position) and each component of the rotation error vector
// (orientation) is one third-order chain x → v → a: the wanted velocity closes the error no
// faster than it can brake, the wanted acceleration moves the velocity there, the acceleration
// moves toward it by at most jerk·dt, and is held back early enough that the velocity never
// passes its limit. The limits therefore hold per axis; the vector's norm is at most √3 times.

#include "urteleop/math/pose.hpp"

namespace urteleop::teleop {

struct TargetFilterLimits {
  double speed{0.25};        // per axis: m/s, rad/s
  double acceleration{1.5};  // m/s², rad/s²
  double jerk{15.0};         // m/s³, rad/s³
};

struct TargetFilterConfig {
  bool enabled{true};
  TargetFilterLimits linear{0.14, 0.5, 6.0};  // vector norm ≤ 0.243 m/s, 0.87 m/s², 10.4 m/s³
  TargetFilterLimits angular{1.0, 3.4, 35.0};
  /// Time constant of the last approach (s): within speed·time_constant of the target the
  /// wanted velocity is proportional to the error.
  double time_constant_s{0.05};
};

/// One axis: position error to the target, the target's own velocity, and the filter's state.
struct AxisState {
  double velocity{0.0};
  double acceleration{0.0};
};
/// One step of one axis: the new velocity and acceleration (the caller integrates the position).
/// `error` = target − filtered value, `target_velocity` the feedforward.
AxisState step_axis(const AxisState& state, double error, double target_velocity, const TargetFilterLimits& limits,
                    double time_constant_s, double dt_s) noexcept;

struct FilteredTarget {
  math::Pose pose;
  math::Twist twist;
  math::Vec3 linear_acceleration{math::Vec3::Zero()};
  math::Vec3 angular_acceleration{math::Vec3::Zero()};
};

class TargetFilter {
 public:
  explicit TargetFilter(const TargetFilterConfig& config = {}) : config_(config) {}

  const TargetFilterConfig& config() const noexcept { return config_; }
  /// Starts at `pose`, at rest.
  void reset(const math::Pose& pose) noexcept;
  bool started() const noexcept { return started_; }
  const FilteredTarget& state() const noexcept { return state_; }

  /// One step toward `target` (moving at `target_twist`). A non-finite target, twist or dt
  /// is refused: the state is kept and returned unchanged, and `refused` set.
  const FilteredTarget& step(const math::Pose& target, const math::Twist& target_twist, double dt_s,
                             bool* refused = nullptr) noexcept;

 private:
  TargetFilterConfig config_;
  FilteredTarget state_;
  bool started_{false};
};

}  // namespace urteleop::teleop
