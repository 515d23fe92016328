// The contact environment: sphere against planes and boxes, arm and surface springs in series.

#include "urteleop/sim/model/contact.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace urteleop::sim {

namespace {

/// Penetration depth of the sphere (> 0 when touching) and the surface normal out of the solid.
struct Penetration {
  double depth_m{0.0};
  math::Vec3 normal{math::Vec3::UnitZ()};
};

Penetration plane_penetration(const ContactPlane& plane, const math::Vec3& p, double radius_m) {
  return {radius_m - (plane.normal.dot(p) - plane.offset_m), plane.normal};
}

Penetration box_penetration(const ContactBox& box, const math::Vec3& p, double radius_m) {
  const math::Vec3 local = p - box.center_m;
  const math::Vec3 closest = local.cwiseMax(-box.half_size_m).cwiseMin(box.half_size_m);
  const math::Vec3 outside = local - closest;
  const double distance = outside.norm();
  if (distance > 0.0) return {radius_m - distance, outside / distance};
  // The centre is inside: out through the nearest face.
  const math::Vec3 to_face = box.half_size_m - local.cwiseAbs();
  Eigen::Index axis = 0;
  to_face.minCoeff(&axis);
  math::Vec3 normal = math::Vec3::Zero();
  normal[axis] = local[axis] < 0.0 ? -1.0 : 1.0;
  return {radius_m + to_face[axis], normal};
}

void add_contact(ContactResult& result, const Penetration& pen, const ContactMaterial& material,
                 double arm_stiffness_npm, const math::Vec3& velocity_mps) {
  if (!(pen.depth_m > 0.0)) return;
  const double k = material.stiffness_npm;
  const double share = arm_stiffness_npm / (arm_stiffness_npm + k);  // of the servo's push left in the surface
  const double depth = pen.depth_m * share;
  const double depth_rate = -velocity_mps.dot(pen.normal) * share;
  const double push = std::max(0.0, k * depth + material.damping_nspm * depth_rate);
  result.force_n += push * pen.normal;
  result.deflection_m += (pen.depth_m - depth) * pen.normal;
  result.penetration_m = std::max(result.penetration_m, depth);
  ++result.contacts;
}

[[noreturn]] void bad_contact(const std::string& what) { throw std::invalid_argument("contact: " + what); }

void check_material(const ContactMaterial& m, const std::string& where) {
  if (!(m.stiffness_npm > 0.0) || !std::isfinite(m.stiffness_npm))
    bad_contact(where + ": stiffness must be finite and > 0");
  if (!(m.damping_nspm >= 0.0) || !std::isfinite(m.damping_nspm))
    bad_contact(where + ": damping must be finite and >= 0");
}

}  // namespace

ContactResult contact_at(const ContactEnvironment& environment, const math::Vec3& tcp_m,
                         const math::Vec3& velocity_mps) {
  ContactResult result;
  const double r = environment.tcp_radius_m;
  for (std::size_t i = 0; i < environment.plane_count; ++i) {
    const ContactPlane& plane = environment.planes[i];
    add_contact(result, plane_penetration(plane, tcp_m, r), plane.material, environment.arm_stiffness_npm,
                velocity_mps);
  }
  for (std::size_t i = 0; i < environment.box_count; ++i) {
    const ContactBox& box = environment.boxes[i];
    add_contact(result, box_penetration(box, tcp_m, r), box.material, environment.arm_stiffness_npm, velocity_mps);
  }
  return result;
}

void validate(const ContactEnvironment& environment) {
  if (environment.plane_count > ContactEnvironment::kMaxPlanes) bad_contact("at most 8 planes");
  if (environment.box_count > ContactEnvironment::kMaxBoxes) bad_contact("at most 8 boxes");
  if (!(environment.tcp_radius_m >= 0.0) || !std::isfinite(environment.tcp_radius_m))
    bad_contact("tcp_radius must be finite and >= 0");
  if (!(environment.arm_stiffness_npm > 0.0) || !std::isfinite(environment.arm_stiffness_npm))
    bad_contact("arm_stiffness must be finite and > 0");
  for (std::size_t i = 0; i < environment.plane_count; ++i) {
    const ContactPlane& plane = environment.planes[i];
    const std::string where = "planes[" + std::to_string(i) + "]";
    if (!plane.normal.allFinite() || std::abs(plane.normal.norm() - 1.0) > 1e-6 || !std::isfinite(plane.offset_m))
      bad_contact(where + ": needs a finite unit normal and a finite offset");
    check_material(plane.material, where);
  }
  for (std::size_t i = 0; i < environment.box_count; ++i) {
    const ContactBox& box = environment.boxes[i];
    const std::string where = "boxes[" + std::to_string(i) + "]";
    if (!box.center_m.allFinite() || !box.half_size_m.allFinite() || !(box.half_size_m.minCoeff() > 0.0))
      bad_contact(where + ": needs a finite centre and a finite size > 0 on every axis");
    check_material(box.material, where);
  }
}

}  // namespace urteleop::sim
