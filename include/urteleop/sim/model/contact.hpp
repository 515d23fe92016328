#pragma once
// The simulated environment the arm can touch: planes and axis-aligned boxes in the base frame,
// each a spring-damper surface, and the TCP as a sphere. A position-controlled arm pressing on a
// surface does not pass through it: the arm's own servo stiffness and the surface's act in
// series, so the TCP settles where both forces balance (docs/SIMULATOR.md, "Contact"). Pure
// functions of value types; nothing here allocates.

#include "urteleop/math/types.hpp"

#include <array>
#include <cstddef>

namespace urteleop::sim {

/// One surface's material: a unilateral spring-damper (it pushes, never pulls).
struct ContactMaterial {
  double stiffness_npm{2.0e4};  // assumed: a stiff rubber-topped table
  double damping_nspm{200.0};   // assumed
};

/// A half-space bounded by the plane normal·x = offset; the material is where normal·x < offset
/// (the normal points out of the material, into free space).
struct ContactPlane {
  math::Vec3 normal{0.0, 0.0, 1.0};
  double offset_m{0.0};
  ContactMaterial material{};
};

/// A solid box, axis-aligned in the base frame.
struct ContactBox {
  math::Vec3 center_m{math::Vec3::Zero()};
  math::Vec3 half_size_m{0.05, 0.05, 0.05};
  ContactMaterial material{};
};

struct ContactEnvironment {
  static constexpr std::size_t kMaxPlanes = 8;
  static constexpr std::size_t kMaxBoxes = 8;
  std::array<ContactPlane, kMaxPlanes> planes{};
  std::size_t plane_count{0};
  std::array<ContactBox, kMaxBoxes> boxes{};
  std::size_t box_count{0};
  /// The TCP's contact sphere (a tool tip of that radius centred on the TCP).
  double tcp_radius_m{0.01};  // assumed
  /// The arm's Cartesian stiffness at the TCP under position control, in series with every
  /// surface. Assumed (order of magnitude of published collaborative-arm figures).
  double arm_stiffness_npm{1.0e5};

  bool empty() const { return plane_count == 0 && box_count == 0; }
};

/// The environment's answer for one TCP position and velocity.
struct ContactResult {
  math::Vec3 force_n{math::Vec3::Zero()};       // on the TCP, base frame
  math::Vec3 deflection_m{math::Vec3::Zero()};  // where the surfaces push the TCP from its servo goal
  double penetration_m{0.0};                    // deepest penetration after the deflection
  std::size_t contacts{0};                      // surfaces touched
};

/// The sphere at `tcp_m` (where the arm's servo puts it, undeflected) moving at `velocity_mps`.
/// Per touched surface with penetration d (undeflected), stiffness k and the arm's k_a: the
/// TCP settles at penetration d·k_a/(k_a + k) and the surface pushes k·that + c·(approach
/// speed), never pulling. Contacts add (an approximation for corners).
ContactResult contact_at(const ContactEnvironment& environment, const math::Vec3& tcp_m,
                         const math::Vec3& velocity_mps);

/// Throws std::invalid_argument naming the bad item (non-finite, zero normal, negative size or
/// stiffness, more than the fixed capacity).
void validate(const ContactEnvironment& environment);

}  // namespace urteleop::sim
