#pragma once
// The control cycle's half of force feedback (docs/FORCE.md): after each cycle, what the device
// loop needs — the workspace box, the limiter's clamp, the joint-limit and singularity push, the
// tracking error and the measured contact force — mapped into the device frame through the
// mapping's inverse (device = anchor + Aᵀ·(robot − robot anchor) / scale; forces by Aᵀ only).
// Pure; allocates nothing.

#include "urteleop/device/force_feedback.hpp"
#include "urteleop/teleop/teleoperator.hpp"

#include <cstdint>

namespace urteleop::teleop {

/// How close to a joint limit (rad) the joint-limit push starts; it grows linearly to 1 at the
/// limit. As MoveIt Servo's joint-limit margin (HAPTICS.md).
inline constexpr double kForceJointLimitMargin_rad = 0.1;

/// The cue for the cycle that just ran. `produced_ns`: the clock the device loop judges its age by.
device::ForceCue make_force_cue(const Teleoperator& teleoperator, const CycleResult& cycle,
                                const kinematics::Kinematics& kinematics, std::int64_t produced_ns) noexcept;

}  // namespace urteleop::teleop
