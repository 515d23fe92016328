// Seeded property tests of the jerk-limited target filter: limits per axis on every step of
// random targets (jumps, noise, random walks), convergence to a still target with bounded
// overshoot, refusal of non-finite input.

#include "urteleop/teleop/target_filter.hpp"
#include "urteleop/math/lie.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace urteleop::teleop {
namespace {

constexpr double kFilterTestTolerance = 1e-9;

struct FilterLimitChecker {
  const TargetFilterConfig& config;
  double dt;
  FilteredTarget previous;
  double worst_jerk_share{0.0};  // of the limit, over every axis and step

  void check(const FilteredTarget& now, int step) {
    for (int i = 0; i < 3; ++i) {
      const struct {
        double v, v0, a, a0;
        const TargetFilterLimits& lim;
      } axes[2] = {{now.twist.linear_mps[i], previous.twist.linear_mps[i], now.linear_acceleration[i],
                    previous.linear_acceleration[i], config.linear},
                   {now.twist.angular_radps[i], previous.twist.angular_radps[i], now.angular_acceleration[i],
                    previous.angular_acceleration[i], config.angular}};
      for (const auto& x : axes) {
        ASSERT_LE(std::abs(x.v), x.lim.speed * (1 + kFilterTestTolerance)) << "step " << step << " axis " << i;
        // The acceleration is what moved the velocity, and within its limit.
        ASSERT_NEAR((x.v - x.v0) / dt, x.a, 1e-6) << "step " << step;
        ASSERT_LE(std::abs(x.a), x.lim.acceleration * (1 + kFilterTestTolerance)) << "step " << step;
        const double jerk = std::abs(x.a - x.a0) / dt;
        ASSERT_LE(jerk, x.lim.jerk * (1 + kFilterTestTolerance)) << "step " << step << " axis " << i;
        worst_jerk_share = std::max(worst_jerk_share, jerk / x.lim.jerk);
      }
    }
    previous = now;
  }
};

TEST(TargetFilterProperty, NeverExceedsALimitOnRandomTargetsWithJumpsAndNoise) {
  for (const double dt : {0.008, 0.002}) {
    for (unsigned seed = 1; seed <= 20; ++seed) {
      SCOPED_TRACE("seed " + std::to_string(seed) + " dt " + std::to_string(dt));
      std::mt19937 rng(seed);
      std::normal_distribution<double> noise(0.0, 1.0);
      std::uniform_real_distribution<double> unit(-1.0, 1.0);
      const TargetFilterConfig config;
      TargetFilter filter(config);
      math::Pose target;
      filter.reset(target);
      FilterLimitChecker checker{config, dt, filter.state()};
      math::Twist walk;
      for (int k = 0; k < 3000; ++k) {
        // A random walk at up to twice the limits, sample noise, and now and then a jump.
        walk.linear_mps += math::Vec3(noise(rng), noise(rng), noise(rng)) * 0.05;
        walk.angular_radps += math::Vec3(noise(rng), noise(rng), noise(rng)) * 0.2;
        walk.linear_mps = walk.linear_mps.cwiseMax(-0.5).cwiseMin(0.5);
        walk.angular_radps = walk.angular_radps.cwiseMax(-2.0).cwiseMin(2.0);
        target = math::integrate_twist(target, walk, dt);
        math::Pose noisy = target;
        noisy.position_m += math::Vec3(noise(rng), noise(rng), noise(rng)) * 5e-4;
        if (k % 500 == 250) noisy.position_m += math::Vec3(unit(rng), unit(rng), unit(rng)) * 0.5;
        if (k % 700 == 350)
          noisy.rotation = math::exp_so3(math::Vec3(unit(rng), unit(rng), unit(rng))) * noisy.rotation;
        checker.check(filter.step(noisy, walk, dt), k);
        if (::testing::Test::HasFatalFailure()) return;
      }
      EXPECT_GT(checker.worst_jerk_share, 0.5);  // the limits were reached, not avoided
    }
  }
}

// A still target at a random distance and direction: the filter arrives, and passes it by no
// more than the stated bound (per axis, along the direction it came from).
constexpr double kOvershootBoundM = 0.0002;
constexpr double kOvershootBoundRad = 0.001;

TEST(TargetFilterProperty, ConvergesToAStillTargetWithoutOvershootBeyondTheBound) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double dt = 0.008;
  double worst_m = 0.0;
  double worst_rad = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    const TargetFilterConfig config;
    TargetFilter filter(config);
    filter.reset(math::Pose{});
    math::Pose target;
    const double scale = trial % 2 == 0 ? 0.3 : 0.003;  // far, and within the noise
    target.position_m = math::Vec3(unit(rng), unit(rng), unit(rng)) * scale;
    target.rotation = math::exp_so3(math::Vec3(unit(rng), unit(rng), unit(rng)) * scale * 3);
    // Passing the target: the error turning against the direction it had at the start.
    const math::Vec3 start_position_direction = target.position_m.normalized();
    const math::Vec3 start_rotation_direction = math::log_so3(target.rotation).normalized();
    FilterLimitChecker checker{config, dt, filter.state()};
    for (int k = 0; k < 1000; ++k) {  // 8 s
      const FilteredTarget& f = filter.step(target, math::Twist{}, dt);
      checker.check(f, k);
      if (::testing::Test::HasFatalFailure()) return;
      const math::Vec3 rotation_error = math::log_so3(target.rotation * f.pose.rotation.transpose());
      worst_m = std::max(worst_m, -(target.position_m - f.pose.position_m).dot(start_position_direction));
      worst_rad = std::max(worst_rad, -rotation_error.dot(start_rotation_direction));
    }
    const FilteredTarget& end = filter.state();
    EXPECT_LT((end.pose.position_m - target.position_m).norm(), 1e-6) << trial;
    EXPECT_LT(math::rotation_distance(end.pose, target), 1e-6) << trial;
    EXPECT_LT(end.twist.vector().norm(), 1e-6) << trial;
  }
  std::printf("worst overshoot %.6f mm, %.6f mrad\n", worst_m * 1e3, worst_rad * 1e3);
  EXPECT_LE(worst_m, kOvershootBoundM);
  EXPECT_LE(worst_rad, kOvershootBoundRad);
}

TEST(TargetFilter, RefusesNonFiniteInputAndKeepsItsState) {
  TargetFilter filter;
  filter.reset(math::Pose{});
  math::Pose target;
  target.position_m = math::Vec3(0.1, 0, 0);
  for (int k = 0; k < 10; ++k) filter.step(target, math::Twist{}, 0.008);
  const FilteredTarget before = filter.state();
  bool refused = false;
  math::Pose bad = target;
  bad.position_m.x() = std::nan("");
  filter.step(bad, math::Twist{}, 0.008, &refused);
  EXPECT_TRUE(refused);
  math::Twist bad_twist;
  bad_twist.angular_radps.y() = INFINITY;
  filter.step(target, bad_twist, 0.008, &refused);
  EXPECT_TRUE(refused);
  filter.step(target, math::Twist{}, std::nan(""), &refused);
  EXPECT_TRUE(refused);
  EXPECT_EQ(filter.state().pose.position_m, before.pose.position_m);
  EXPECT_EQ(filter.state().twist.vector(), before.twist.vector());
  filter.step(target, math::Twist{}, 0.008, &refused);
  EXPECT_FALSE(refused);
  EXPECT_TRUE(filter.state().pose.position_m.allFinite());
}

TEST(TargetFilter, FollowsAMovingTargetAtItsSpeedOnceSettled) {
  TargetFilter filter;
  filter.reset(math::Pose{});
  math::Twist twist;
  twist.linear_mps = math::Vec3(0.1, -0.05, 0.0);
  math::Pose target;
  const double dt = 0.008;
  for (int k = 0; k < 500; ++k) {
    target = math::integrate_twist(target, twist, dt);
    filter.step(target, twist, dt);
  }
  EXPECT_LT((filter.state().pose.position_m - target.position_m).norm(), 1e-4)
      << filter.state().pose.position_m.transpose() << " vs " << target.position_m.transpose();
  EXPECT_LT((filter.state().twist.linear_mps - twist.linear_mps).norm(), 1e-4);
}

TEST(TargetFilter, DisabledPassesTheTargetThrough) {
  TargetFilterConfig config;
  config.enabled = false;
  TargetFilter filter(config);
  math::Pose target;
  target.position_m = math::Vec3(0.4, 0, 0);
  EXPECT_EQ(filter.step(target, math::Twist{}, 0.008).pose.position_m, target.position_m);
}

}  // namespace
}  // namespace urteleop::teleop
