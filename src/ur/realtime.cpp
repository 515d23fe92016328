#include "urteleop/ur/realtime.hpp"

#include <limits>

namespace urteleop::ur {
namespace {

struct LayoutInfo {
  RealtimeLayout layout;
  std::size_t length;
  std::string_view name;
};

constexpr std::array<LayoutInfo, 8> kLayouts{{
    {RealtimeLayout::v1_6, 756, "1.6"},
    {RealtimeLayout::v1_7, 764, "1.7"},
    {RealtimeLayout::v1_8, 812, "1.8"},
    {RealtimeLayout::v3_0, 1044, "3.0-3.1"},
    {RealtimeLayout::v3_2, 1060, "3.2-3.4"},
    {RealtimeLayout::v3_5, 1108, "3.5+"},
    {RealtimeLayout::v5_9, 1116, "5.9"},
    {RealtimeLayout::v5_later, 1220, "5.x"},
}};

const LayoutInfo& info(RealtimeLayout layout) {
  return kLayouts[static_cast<std::size_t>(layout)];
}

bool is_1x(RealtimeLayout layout) { return layout <= RealtimeLayout::v1_8; }

// The one description of the packet, walked by both the decoder and the encoder, so the two
// cannot disagree about an offset. Returning early = the layout ends here.
template <typename State, typename Visitor>
void visit_fields(State& s, RealtimeLayout layout, Visitor& v) {
  v.number(s.time_s);
  v.numbers(s.q_target);
  v.numbers(s.qd_target);
  v.numbers(s.qdd_target);
  v.numbers(s.current_target_A);
  v.numbers(s.moment_target_Nm);
  v.numbers(s.q_actual);
  v.numbers(s.qd_actual);
  v.numbers(s.current_actual_A);
  if (is_1x(layout)) {
    v.numbers(s.tool_accelerometer);
    v.numbers(s.unused_1x);
    v.numbers(s.tcp_force);
    v.numbers(s.tcp_pose_actual);
    v.numbers(s.tcp_speed_actual);
  } else {
    v.numbers(s.current_control);
    v.numbers(s.tcp_pose_actual);
    v.numbers(s.tcp_speed_actual);
    v.numbers(s.tcp_force);
    v.numbers(s.tcp_pose_target);
    v.numbers(s.tcp_speed_target);
  }
  v.bits(s.digital_input_bits, "digital input bits are neither a non-negative integer nor raw bits");
  v.numbers(s.motor_temperatures_C);
  v.number(s.controller_timer);
  v.number(s.test_value);
  if (layout == RealtimeLayout::v1_6) return;
  v.mode(s.robot_mode, "robot mode is not an integer");
  if (layout == RealtimeLayout::v1_7) return;
  for (auto& joint_mode : s.joint_modes) v.mode(joint_mode, "joint mode is not an integer");
  if (layout == RealtimeLayout::v1_8) return;
  v.mode(s.safety_mode, "safety mode is not an integer");
  v.numbers(s.reserved_820);
  v.numbers(s.tool_accelerometer);
  v.numbers(s.reserved_892);
  v.number(s.speed_scaling);
  v.number(s.linear_momentum_norm);
  v.number(s.software_only_1);
  v.number(s.software_only_2);
  v.number(s.v_main_V);
  v.number(s.v_robot_V);
  v.number(s.i_robot_A);
  v.numbers(s.v_actual_V);
  if (layout == RealtimeLayout::v3_0) return;
  v.bits(s.digital_outputs, "digital outputs are neither a non-negative integer nor raw bits");
  v.mode(s.program_state, "program state is not an integer");
  if (layout == RealtimeLayout::v3_2) return;
  v.numbers(s.elbow_position_m);
  v.numbers(s.elbow_velocity_mps);
  if (layout == RealtimeLayout::v3_5) return;
  v.number(s.safety_status);
  if (layout == RealtimeLayout::v5_9) return;
  v.numbers(s.reserved_1116);
  v.number(s.payload_mass_kg);
  v.numbers(s.payload_cog_m);
  v.numbers(s.payload_inertia);
}

// decode_bit_field, inlined into the decoder.
[[gnu::always_inline]] inline std::optional<std::uint64_t> bit_field(std::uint64_t raw_pattern) {
  constexpr std::uint64_t kSignAndExponent = 0xFFF0'0000'0000'0000ULL;
  if ((raw_pattern & kSignAndExponent) == 0) return raw_pattern;  // raw uint64 (or +0.0)
  const double x = std::bit_cast<double>(raw_pattern);
  constexpr double kTwoTo64 = 18446744073709551616.0;
  if (!(x >= 0 && x < kTwoTo64)) return std::nullopt;
  // In range the conversion truncates and round-trips exactly iff x is an integer (x >= 2^52
  // always is), as x == trunc(x) without the libm call.
  const auto value = static_cast<std::uint64_t>(x);
  if (static_cast<double>(value) != x) return std::nullopt;
  return value;
}

struct RealtimeFieldReader {
  ByteReader& r;

  void number(double& x) { x = r.read<double>(); }
  template <std::size_t N>
  void numbers(std::array<double, N>& xs) { r.read_into(xs); }
  void bits(std::uint64_t& out, std::string_view error) {
    const std::size_t at = r.offset();
    const auto decoded = bit_field(r.read<std::uint64_t>());
    if (decoded) {
      out = *decoded;
    } else {
      r.fail_at(error, at);
    }
  }
  template <typename Enum>
  void mode(Enum& out, std::string_view error) {
    const std::size_t at = r.offset();
    const double x = r.read<double>();
    // Modes are small integers sent as doubles; anything else means a misread layout. Within
    // the int32 range the conversion truncates, so it round-trips exactly when x is an integer
    // (the same test as x == trunc(x), without a libm call per field).
    if (!(x >= std::numeric_limits<std::int32_t>::min() &&
          x <= std::numeric_limits<std::int32_t>::max())) {
      r.fail_at(error, at);
      return;
    }
    const auto value = static_cast<std::int32_t>(x);
    if (static_cast<double>(value) != x) {
      r.fail_at(error, at);
      return;
    }
    out = static_cast<Enum>(value);
  }
};

struct RealtimeFieldWriter {
  ByteWriter& w;

  void number(const double& x) { w.write(x); }
  template <std::size_t N>
  void numbers(const std::array<double, N>& xs) { w.write(xs); }
  void bits(const std::uint64_t& value, std::string_view) { w.write(static_cast<double>(value)); }
  template <typename Enum>
  void mode(const Enum& value, std::string_view) {
    w.write(static_cast<double>(static_cast<std::int32_t>(value)));
  }
};

}  // namespace

std::size_t realtime_packet_length(RealtimeLayout layout) { return info(layout).length; }

std::optional<RealtimeLayout> realtime_layout_for_length(std::size_t length) {
  for (const LayoutInfo& l : kLayouts) {
    if (l.length == length) return l.layout;
  }
  return std::nullopt;
}

std::string_view to_string(RealtimeLayout layout) { return info(layout).name; }

std::optional<RealtimeLayout> parse_realtime_layout(std::string_view name) {
  for (const LayoutInfo& l : kLayouts) {
    if (l.name == name) return l.layout;
  }
  return std::nullopt;
}

std::optional<std::uint64_t> decode_bit_field(std::uint64_t raw_pattern) {
  return bit_field(raw_pattern);
}

Status decode_realtime(Bytes packet, RealtimeState& out) {
  ByteReader r{packet};
  const auto length = r.read<std::int32_t>();
  if (!r.ok()) return r.status();
  if (length < 0 || static_cast<std::size_t>(length) != packet.size()) {
    return WireError{static_cast<std::size_t>(length) < packet.size()
                         ? "length field shorter than the packet"
                         : "length field longer than the packet (truncated)",
                     0};
  }
  const auto layout = realtime_layout_for_length(packet.size());
  if (!layout) return WireError{"length is not that of any known realtime layout", 0};
  out = RealtimeState{};
  out.layout = *layout;
  RealtimeFieldReader reader{r};
  visit_fields(out, *layout, reader);
  if (r.ok() && !r.at_end()) r.fail("layout table does not cover the packet");
  return r.status();
}

Result<RealtimeState> decode_realtime(Bytes packet) {
  RealtimeState state;
  if (Status s = decode_realtime(packet, state); !s) return s.error();
  return state;
}

Result<std::size_t> encode_realtime(const RealtimeState& state, RealtimeLayout layout,
                                    MutableBytes out) {
  ByteWriter w{out};
  const std::size_t length = realtime_packet_length(layout);
  if (out.size() < length) return WireError{"output buffer too small", 0};
  w.write(static_cast<std::int32_t>(length));
  RealtimeFieldWriter writer{w};
  visit_fields(state, layout, writer);
  if (!w.ok()) return w.error();
  if (w.size() != length) return WireError{"layout table does not cover the packet", w.size()};
  return w.size();
}

std::string_view to_string(RobotMode mode) {
  switch (mode) {
    case RobotMode::no_controller: return "NO_CONTROLLER";
    case RobotMode::disconnected: return "DISCONNECTED";
    case RobotMode::confirm_safety: return "CONFIRM_SAFETY";
    case RobotMode::booting: return "BOOTING";
    case RobotMode::power_off: return "POWER_OFF";
    case RobotMode::power_on: return "POWER_ON";
    case RobotMode::idle: return "IDLE";
    case RobotMode::backdrive: return "BACKDRIVE";
    case RobotMode::running: return "RUNNING";
    case RobotMode::updating_firmware: return "UPDATING_FIRMWARE";
  }
  return "UNKNOWN";
}

std::string_view to_string(SafetyMode mode) {
  switch (mode) {
    case SafetyMode::normal: return "NORMAL";
    case SafetyMode::reduced: return "REDUCED";
    case SafetyMode::protective_stop: return "PROTECTIVE_STOP";
    case SafetyMode::recovery: return "RECOVERY";
    case SafetyMode::safeguard_stop: return "SAFEGUARD_STOP";
    case SafetyMode::system_emergency_stop: return "SYSTEM_EMERGENCY_STOP";
    case SafetyMode::robot_emergency_stop: return "ROBOT_EMERGENCY_STOP";
    case SafetyMode::violation: return "VIOLATION";
    case SafetyMode::fault: return "FAULT";
  }
  return "UNKNOWN";
}

std::string_view to_string(JointMode mode) {
  switch (mode) {
    case JointMode::shutting_down: return "SHUTTING_DOWN";
    case JointMode::part_d_calibration: return "PART_D_CALIBRATION";
    case JointMode::backdrive: return "BACKDRIVE";
    case JointMode::power_off: return "POWER_OFF";
    case JointMode::not_responding: return "NOT_RESPONDING";
    case JointMode::motor_initialisation: return "MOTOR_INITIALISATION";
    case JointMode::booting: return "BOOTING";
    case JointMode::part_d_calibration_error: return "PART_D_CALIBRATION_ERROR";
    case JointMode::bootloader: return "BOOTLOADER";
    case JointMode::calibration: return "CALIBRATION";
    case JointMode::violation: return "VIOLATION";
    case JointMode::fault: return "FAULT";
    case JointMode::running: return "RUNNING";
    case JointMode::idle: return "IDLE";
  }
  return "UNKNOWN";
}

std::string_view to_string(ProgramState state) {
  switch (state) {
    case ProgramState::stopped: return "STOPPED";
    case ProgramState::running: return "RUNNING";
    case ProgramState::pausing: return "PAUSING";
    case ProgramState::paused: return "PAUSED";
  }
  return "UNKNOWN";
}

}  // namespace urteleop::ur
