#pragma once
// A telemetry log (docs/TELEMETRY.md) read back for the view's replay: one snapshot per row.
// The log has no joint angles: they are the inverse kinematics of the logged TCP pose, each
// row's solution nearest the previous row's (the first seeded with `seed_q`), so that the arm
// drawn moves continuously; a pose without a solution keeps the previous angles.

#include "urteleop/kinematics/kinematics.hpp"
#include "urteleop/teleop/realtime_session.hpp"

#include <string>
#include <vector>

namespace urteleop::view {

struct ReplayLog {
  std::vector<teleop::StatusSnapshot> rows;  // in time order
  double duration_s{0.0};                    // the last row's time
  std::size_t unreachable_rows{0};           // rows whose pose had no IK solution
};

/// Reads `path`; throws std::runtime_error naming the file, the line and the column on bad input.
ReplayLog load_replay(const std::string& path, const kinematics::Kinematics& kinematics,
                      const math::JointVector& seed_q);

/// The index of the last row at or before `time_s` (0 for earlier times).
std::size_t row_at(const ReplayLog& log, double time_s);

}  // namespace urteleop::view
