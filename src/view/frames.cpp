#include "urteleop/view/frames.hpp"

#include "urteleop/ur/realtime.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>

namespace urteleop::view {

namespace {

// Six significant digits: a micrometre at a metre, a microradian at a radian. Non-finite
// numbers become null (JSON has no NaN), so a bad value never breaks the page's parser.
void put_number(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char text[32];
  const int n = std::snprintf(text, sizeof text, "%.6g", v);
  out.append(text, static_cast<std::size_t>(n));
}

template <std::size_t N>
void put_array(std::string& out, const std::array<double, N>& values) {
  out += '[';
  for (std::size_t i = 0; i < N; ++i) {
    if (i != 0) out += ',';
    put_number(out, values[i]);
  }
  out += ']';
}

void put_key(std::string& out, const char* key) {
  out += ",\"";
  out += key;
  out += "\":";
}

// Text that is ours (names, flag descriptions, static reasons): only quote and backslash need care.
void put_string(std::string& out, std::string_view text) {
  out += '"';
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    out += c;
  }
  out += '"';
}

// Why the arm is not following, in a few words, for the banner.
std::string reason_of(const teleop::StatusSnapshot& s) {
  if (s.safety_mode == ur::SafetyMode::protective_stop) return "protective stop";
  if (s.safety_mode != ur::SafetyMode::normal && s.safety_mode != ur::SafetyMode::reduced) {
    return "safety stop: " + std::string(ur::to_string(s.safety_mode));
  }
  if (s.state == teleop::SupervisorState::invalid_input && s.implausible_reason != nullptr) {
    return std::string("implausible robot state: ") + s.implausible_reason;
  }
  switch (s.state) {
    case teleop::SupervisorState::waiting_for_robot:
      return "waiting for the robot's first state";
    case teleop::SupervisorState::idle:
      return "clutch released";
    case teleop::SupervisorState::teleoperating:
      break;
    case teleop::SupervisorState::device_stale:
      return "the device stopped sending";
    case teleop::SupervisorState::robot_stale:
      return "the robot's state stopped coming";
    case teleop::SupervisorState::robot_not_ready:
      return "robot not ready (" + std::string(ur::to_string(s.robot_mode)) + ")";
    case teleop::SupervisorState::invalid_input:
      return "invalid input (non-finite or implausible)";
    case teleop::SupervisorState::stopped:
      return "stopped";
  }
  char held[160] = "";
  if (teleop::describe_flags(s.flags, held, sizeof held) > 0) return std::string("limited: ") + held;
  return "";
}

}  // namespace

std::string_view to_string(ViewMode mode) {
  switch (mode) {
    case ViewMode::live:
      return "live";
    case ViewMode::robot:
      return "robot";
    case ViewMode::replay:
      return "replay";
  }
  return "live";
}

std::string hello_json(const HelloInfo& info) {
  const kinematics::RobotModel& model = info.kinematics->model();
  const auto finite_or_null = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json q_min = nlohmann::json::array();
  nlohmann::json q_max = nlohmann::json::array();
  for (std::size_t i = 0; i < 6; ++i) {
    q_min.push_back(finite_or_null(model.q_min_rad[i]));
    q_max.push_back(finite_or_null(model.q_max_rad[i]));
  }
  const math::Pose& tcp = info.kinematics->tcp_offset();
  const std::array<double, 6> tcp_offset = math::to_ur_pose(tcp);
  nlohmann::json contacts = nlohmann::json::array();
  for (const ContactShape& c : info.contacts) {
    const char* kind = c.kind == ContactShape::Kind::plane ? "plane"
                       : c.kind == ContactShape::Kind::box ? "box"
                                                           : "sphere";
    contacts.push_back({{"kind", kind}, {"point_m", c.point_m}, {"normal", c.normal}, {"size_m", c.size_m}});
  }
  const teleop::MotionLimits& l = info.limits;
  nlohmann::json hello{
      {"type", "hello"},
      {"version", 1},
      {"mode", to_string(info.mode)},
      {"source", info.source},
      {"model", model.name},
      {"dh", {{"d_m", model.dh.d_m}, {"a_m", model.dh.a_m}, {"alpha_rad", model.dh.alpha_rad}}},
      {"tcp_offset", tcp_offset},
      {"q_min_rad", q_min},
      {"q_max_rad", q_max},
      {"workspace",
       {{"min_m", {info.workspace.min_m.x(), info.workspace.min_m.y(), info.workspace.min_m.z()}},
        {"max_m", {info.workspace.max_m.x(), info.workspace.max_m.y(), info.workspace.max_m.z()}}}},
      {"limits",
       {{"linear_speed_mps", l.linear_speed_mps},
        {"angular_speed_radps", l.angular_speed_radps},
        {"linear_acceleration_mps2", l.linear_acceleration_mps2},
        {"angular_acceleration_radps2", l.angular_acceleration_radps2},
        {"linear_jerk_mps3", info.jerk_limit_mps3 ? nlohmann::json(*info.jerk_limit_mps3) : nlohmann::json()}}},
      {"period_s", info.period_s},
      {"replay_duration_s", info.replay_duration_s},
      {"contacts", contacts},
  };
  return hello.dump();
}

void frame_json(const teleop::StatusSnapshot& s, const FrameExtras& extras, std::string& out) {
  out.clear();
  out += "{\"type\":\"frame\"";
  put_key(out, "t");
  put_number(out, s.time_s);
  put_key(out, "robot_seq");
  out += std::to_string(s.robot_sequence);
  put_key(out, "cycles");
  out += std::to_string(s.cycles);
  put_key(out, "rate_hz");
  put_number(out, s.rate_hz);
  put_key(out, "cycle_us");
  put_number(out, s.cycle_time_us);
  put_key(out, "missed");
  out += std::to_string(s.missed_deadlines);
  put_key(out, "q");
  put_array(out, s.q_rad);
  put_key(out, "tcp");
  put_array(out, s.tcp_pose);
  put_key(out, "tcp_v");
  put_array(out, s.tcp_twist);
  put_key(out, "speed");
  put_number(out, s.tcp_speed_mps);
  put_key(out, "acc");
  put_number(out, s.tcp_acceleration_mps2);
  put_key(out, "jerk");
  put_number(out, s.tcp_jerk_mps3);
  if (extras.has_target) {
    put_key(out, "target");
    put_array(out, s.target_pose);
    put_key(out, "target_f");
    put_array(out, s.filtered_target_pose);
    put_key(out, "err_mm");
    put_number(out, s.position_error_mm);
    put_key(out, "err_mrad");
    put_number(out, s.rotation_error_rad * 1e3);
  }
  put_key(out, "engaged");
  out += s.engaged ? "true" : "false";
  put_key(out, "state");
  put_string(out, teleop::to_string(s.state));
  put_key(out, "flags");
  out += std::to_string(s.flags);
  char held[160] = "";
  teleop::describe_flags(s.flags, held, sizeof held);
  put_key(out, "limited");
  put_string(out, held);
  put_key(out, "robot_mode");
  put_string(out, ur::to_string(s.robot_mode));
  put_key(out, "safety_mode");
  put_string(out, ur::to_string(s.safety_mode));
  put_key(out, "reason");
  put_string(out, extras.has_target ? reason_of(s) : "read-only view: no operator target");
  if (extras.contact_wrench) {
    put_key(out, "wrench");
    put_array(out, *extras.contact_wrench);
  }
  if (extras.feedback_force_n) {
    put_key(out, "feedback_n");
    put_array(out, *extras.feedback_force_n);
  }
  if (extras.replay_playing) {
    put_key(out, "playing");
    out += "true";
  }
  out += '}';
}

teleop::StatusSnapshot snapshot_of_robot(const ur::RobotState& state, double time_s) {
  teleop::StatusSnapshot s;
  s.time_s = time_s;
  s.robot_sequence = state.sequence;
  s.q_rad = state.q;
  s.tcp_pose = state.tcp_pose;
  s.tcp_twist = state.tcp_twist;
  s.target_pose = state.tcp_pose;
  s.filtered_target_pose = state.tcp_pose;
  s.tcp_speed_mps = std::sqrt(state.tcp_twist[0] * state.tcp_twist[0] + state.tcp_twist[1] * state.tcp_twist[1] +
                              state.tcp_twist[2] * state.tcp_twist[2]);
  s.robot_mode = state.robot_mode;
  s.safety_mode = state.safety_mode;
  s.state = state.sequence == 0 ? teleop::SupervisorState::waiting_for_robot : teleop::SupervisorState::idle;
  return s;
}

}  // namespace urteleop::view
