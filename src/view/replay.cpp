#include "urteleop/view/replay.hpp"

#include "urteleop/math/pose.hpp"
#include "urteleop/telemetry/tcp_derivatives.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string_view>

namespace urteleop::view {

namespace {

std::vector<std::string_view> split_csv(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return cells;
}

}  // namespace

ReplayLog load_replay(const std::string& path, const kinematics::Kinematics& kinematics,
                      const math::JointVector& seed_q) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("replay: cannot open '" + path + "'");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error("replay: '" + path + "' is empty (no header line)");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  std::vector<std::string> header;  // copies: `line` is reused for the rows
  for (std::string_view name : split_csv(line)) header.emplace_back(name);
  const auto column = [&](std::string_view name) -> std::size_t {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) {
      throw std::runtime_error("replay: " + path + ":1: no column '" + std::string(name) +
                               "' (a telemetry log written by --log has it)");
    }
    return static_cast<std::size_t>(it - header.begin());
  };
  const char* pose_names[6] = {"x_m", "y_m", "z_m", "rx_rad", "ry_rad", "rz_rad"};
  const char* twist_names[6] = {"vx_mps", "vy_mps", "vz_mps", "wx_radps", "wy_radps", "wz_radps"};
  std::size_t actual[6], target[6], twist[6];
  for (std::size_t i = 0; i < 6; ++i) {
    actual[i] = column(std::string("actual_") + pose_names[i]);
    target[i] = column(std::string("target_") + pose_names[i]);
    twist[i] = column(std::string("actual_") + twist_names[i]);
  }
  const std::size_t c_cycle = column("cycle"), c_time = column("time_s"), c_cycle_time = column("cycle_time_s"),
                    c_state = column("state"), c_flags = column("mapping_flags"), c_err = column("position_error_m"),
                    c_rot = column("rotation_error_rad");

  ReplayLog log;
  math::JointVector q = seed_q;
  telemetry::TcpDerivatives derivatives;
  std::size_t line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string_view> cells = split_csv(line);
    if (cells.size() != header.size()) {
      throw std::runtime_error("replay: " + path + ":" + std::to_string(line_number) + ": " +
                               std::to_string(cells.size()) + " cells, the header has " +
                               std::to_string(header.size()));
    }
    const auto number = [&](std::size_t c) {
      double v = 0.0;
      const std::string_view cell = cells[c];
      const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
      if (ec != std::errc() || end != cell.data() + cell.size() || !std::isfinite(v)) {
        throw std::runtime_error("replay: " + path + ":" + std::to_string(line_number) + ": column '" +
                                 std::string(header[c]) + "': '" + std::string(cell) + "' is not a finite number");
      }
      return v;
    };
    teleop::StatusSnapshot s;
    s.time_s = number(c_time);
    if (!log.rows.empty() && s.time_s < log.rows.back().time_s) {
      throw std::runtime_error("replay: " + path + ":" + std::to_string(line_number) + ": time_s goes back");
    }
    s.cycles = static_cast<std::uint64_t>(number(c_cycle)) + 1;
    s.cycle_time_us = number(c_cycle_time) * 1e6;
    for (std::size_t i = 0; i < 6; ++i) {
      s.tcp_pose[i] = number(actual[i]);
      s.target_pose[i] = number(target[i]);
      s.tcp_twist[i] = number(twist[i]);
    }
    s.filtered_target_pose = s.target_pose;
    const double state = number(c_state);
    if (state < 0 || state > static_cast<double>(teleop::SupervisorState::robot_gap) || state != std::floor(state)) {
      throw std::runtime_error("replay: " + path + ":" + std::to_string(line_number) + ": state " +
                               std::string(cells[c_state]) + " is not a supervisor state (0..8)");
    }
    s.state = static_cast<teleop::SupervisorState>(static_cast<int>(state));
    s.engaged = s.state == teleop::SupervisorState::teleoperating;
    s.flags = static_cast<std::uint32_t>(number(c_flags));
    s.position_error_mm = number(c_err) * 1e3;
    s.rotation_error_rad = number(c_rot);
    s.robot_mode = ur::RobotMode::running;
    s.robot_sequence = log.rows.size() + 1;
    if (const auto solution = kinematics.inverse_nearest(math::from_ur_pose(s.tcp_pose), q)) {
      q = *solution;
    } else {
      ++log.unreachable_rows;
    }
    s.q_rad = q;
    derivatives.update(s.robot_sequence, s.time_s, s.tcp_twist);
    s.tcp_speed_mps = derivatives.speed_mps;
    s.tcp_acceleration_mps2 = derivatives.acceleration_mps2;
    s.tcp_jerk_mps3 = derivatives.jerk_mps3;
    if (log.rows.size() >= 1) {
      const double dt = s.time_s - log.rows.back().time_s;
      s.rate_hz = dt > 0.0 ? 1.0 / dt : 0.0;
    }
    log.rows.push_back(s);
  }
  if (log.rows.empty()) throw std::runtime_error("replay: '" + path + "' has a header but no rows");
  log.duration_s = log.rows.back().time_s;
  return log;
}

std::size_t row_at(const ReplayLog& log, double time_s) {
  const auto it = std::upper_bound(log.rows.begin(), log.rows.end(), time_s,
                                   [](double t, const teleop::StatusSnapshot& s) { return t < s.time_s; });
  return it == log.rows.begin() ? 0 : static_cast<std::size_t>(it - log.rows.begin()) - 1;
}

}  // namespace urteleop::view
