#pragma once
// The live view's messages (docs/VIEW.md has every field): one `hello` per client (the model's
// DH frames, limits, workspace, what is being shown) and a compact `frame` per update, made from
// the session's StatusSnapshot. Built on the view's thread, never on the control thread.

#include "urteleop/kinematics/kinematics.hpp"
#include "urteleop/teleop/mapping.hpp"
#include "urteleop/teleop/realtime_session.hpp"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace urteleop::view {

enum class ViewMode : std::uint8_t { live, robot, replay };

std::string_view to_string(ViewMode mode);

/// A contact shape of the simulator, in the robot base frame (drawn when present).
struct ContactShape {
  enum class Kind : std::uint8_t { plane, box, sphere } kind{Kind::plane};
  std::array<double, 3> point_m{};  // plane: a point on it; box, sphere: the centre
  std::array<double, 3> normal{};   // plane: its outward normal
  std::array<double, 3> size_m{};   // box: full edge lengths; sphere: size_m[0] = radius
};

struct HelloInfo {
  ViewMode mode{ViewMode::live};
  const kinematics::Kinematics* kinematics{nullptr};  // must be set
  teleop::Workspace workspace{};
  teleop::MotionLimits limits{};
  std::optional<double> jerk_limit_mps3{};  // the target filter's, when there is one
  double period_s{0.008};
  std::string source{};  // "demo", "run", "robot 127.0.0.1", "replay log.csv"
  double replay_duration_s{0.0};
  std::vector<ContactShape> contacts{};
};

std::string hello_json(const HelloInfo& info);

/// What a frame shows beside its snapshot (which carries the contact wrench and the device's
/// force itself).
struct FrameExtras {
  bool has_target{true};  // false: a read-only robot view (no operator target)
  bool has_wrench{true};  // false: the source has no wrench (a telemetry log)
  bool replay_playing{false};
};

/// The frame for `s` as compact JSON (appended to `out` after clearing it).
void frame_json(const teleop::StatusSnapshot& s, const FrameExtras& extras, std::string& out);

/// A snapshot of what a robot state alone tells (the read-only view of a robot).
teleop::StatusSnapshot snapshot_of_robot(const ur::RobotState& state, double time_s);

}  // namespace urteleop::view
