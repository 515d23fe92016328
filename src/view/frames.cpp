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

// The fields after the first: `,"key":value`, each value written as above.
class JsonFields {
 public:
  explicit JsonFields(std::string& out) : out_(&out) {}
  void number(const char* key, double v) {
    put_key(*out_, key);
    put_number(*out_, v);
  }
  void integer(const char* key, std::uint64_t v) {
    put_key(*out_, key);
    *out_ += std::to_string(v);
  }
  void boolean(const char* key, bool v) {
    put_key(*out_, key);
    *out_ += v ? "true" : "false";
  }
  void text(const char* key, std::string_view v) {
    put_key(*out_, key);
    put_string(*out_, v);
  }
  template <std::size_t N>
  void array(const char* key, const std::array<double, N>& v) {
    put_key(*out_, key);
    put_array(*out_, v);
  }

 private:
  std::string* out_;
};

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
    case teleop::SupervisorState::device_gap:
      return "the device is silent: holding the last target";
    case teleop::SupervisorState::robot_gap:
      return "the robot's state is late: holding the last target";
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
  JsonFields f(out);
  f.number("t", s.time_s);
  f.integer("robot_seq", s.robot_sequence);
  f.integer("cycles", s.cycles);
  f.number("rate_hz", s.rate_hz);
  f.number("cycle_us", s.cycle_time_us);
  f.integer("missed", s.missed_deadlines);
  f.array("q", s.q_rad);
  f.array("tcp", s.tcp_pose);
  f.array("tcp_v", s.tcp_twist);
  f.number("speed", s.tcp_speed_mps);
  f.number("acc", s.tcp_acceleration_mps2);
  f.number("jerk", s.tcp_jerk_mps3);
  if (extras.has_target) {
    f.array("target", s.target_pose);
    f.array("target_f", s.filtered_target_pose);
    f.number("err_mm", s.position_error_mm);
    f.number("err_mrad", s.rotation_error_rad * 1e3);
  }
  f.boolean("engaged", s.engaged);
  f.text("state", teleop::to_string(s.state));
  f.integer("flags", s.flags);
  char held[160] = "";
  teleop::describe_flags(s.flags, held, sizeof held);
  f.text("limited", held);
  f.text("robot_mode", ur::to_string(s.robot_mode));
  f.text("safety_mode", ur::to_string(s.safety_mode));
  f.text("reason", extras.has_target ? reason_of(s) : "read-only view: no operator target");
  if (extras.has_wrench) f.array("wrench", s.contact_wrench);
  if (s.has_feedback_force) f.array("feedback_n", s.feedback_force_n);
  if (extras.replay_playing) {
    f.boolean("playing", true);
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
  s.contact_wrench = state.tcp_force;
  s.tcp_speed_mps = std::sqrt(state.tcp_twist[0] * state.tcp_twist[0] + state.tcp_twist[1] * state.tcp_twist[1] +
                              state.tcp_twist[2] * state.tcp_twist[2]);
  s.robot_mode = state.robot_mode;
  s.safety_mode = state.safety_mode;
  s.state = state.sequence == 0 ? teleop::SupervisorState::waiting_for_robot : teleop::SupervisorState::idle;
  return s;
}

}  // namespace urteleop::view
