#pragma once
// Primary / secondary interface (ports 30001 / 30002): `int32 length | uint8 type | body`.
// ROBOT_STATE (16) carries sub-packages `uint32 sublen | uint8 subtype | payload`; ROBOT_MESSAGE
// (20) carries text, key, error-code, runtime-exception and version messages. Both directions
// are here: the client decodes, the simulator encodes exactly what a controller sends.
//
// Sub-packages we do not model (tool communication, masterboard, ...) and the extra bytes of a
// known sub-package longer than our layout are kept as opaque bytes, in their original order,
// so a decoded packet re-encodes byte for byte. Nothing here allocates: text fields are views
// into the decoded bytes (or, when encoding, into the caller's strings).

#include "urteleop/ur/byte_cursor.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string_view>
#include <type_traits>

namespace urteleop::ur {

enum class PrimaryPacketType : std::uint8_t {
  robot_state = 16,
  robot_message = 20,
  program_state_message = 25,
};

enum class RobotStateSubtype : std::uint8_t {
  robot_mode_data = 0,
  joint_data = 1,
  tool_data = 2,
  masterboard_data = 3,
  cartesian_info = 4,
  kinematics_info = 5,
  configuration_data = 6,
  force_mode_data = 7,
  additional_info = 8,
  calibration_data = 9,
  safety_data = 10,
  tool_communication_info = 11,
  tool_mode_info = 12,
};

/// Controller generations whose ROBOT_STATE sub-packages differ in length. 5.x is as 3.5+.
enum class PrimaryVersion : std::uint8_t { v1_x, v3_0, v3_2, v3_5_plus };
std::string_view to_string(PrimaryVersion version);

/// sublen (header included) of robot mode data: 29 / 38 / 46 / 47.
std::size_t robot_mode_data_length(PrimaryVersion version);
/// sublen of cartesian info: 53 on 1.x (no TCP offset), 101 otherwise.
std::size_t cartesian_info_length(PrimaryVersion version);

struct RobotModeData {
  std::uint64_t timestamp{0};
  bool real_robot_connected{false};
  bool real_robot_enabled{false};
  bool power_on{false};
  bool emergency_stopped{false};
  bool protective_stopped{false};
  bool program_running{false};
  bool program_paused{false};
  std::int8_t robot_mode{0};
  std::uint8_t control_mode{0};           // 3.0+
  double target_speed_fraction{0};        // "speed fraction" on 1.x
  double speed_scaling{0};                // 3.0+
  double target_speed_fraction_limit{0};  // 3.2+
  std::uint8_t reserved{0};               // 3.5+ / 5.x

  friend bool operator==(const RobotModeData&, const RobotModeData&) = default;
};

struct JointData {
  std::array<double, 6> q_actual{};
  std::array<double, 6> q_target{};
  std::array<double, 6> qd_actual{};
  std::array<float, 6> current_A{};
  std::array<float, 6> voltage_V{};
  std::array<float, 6> motor_temperature_C{};
  std::array<float, 6> micro_temperature_C{};
  std::array<std::uint8_t, 6> joint_mode{};

  friend bool operator==(const JointData&, const JointData&) = default;
};
inline constexpr std::size_t kJointDataLength = 251;

struct ToolData {
  std::int8_t analog_input_range2{0};
  std::int8_t analog_input_range3{0};
  double analog_input2{0};
  double analog_input3{0};
  float tool_voltage_48V{0};
  std::uint8_t tool_output_voltage{0};
  float tool_current_A{0};
  float tool_temperature_C{0};
  std::uint8_t tool_mode{0};

  friend bool operator==(const ToolData&, const ToolData&) = default;
};
inline constexpr std::size_t kToolDataLength = 37;

struct CartesianInfo {
  std::array<double, 6> tcp_pose{};    // [x, y, z, rx, ry, rz], base frame
  std::array<double, 6> tcp_offset{};  // flange → TCP (3.0+)

  friend bool operator==(const CartesianInfo&, const CartesianInfo&) = default;
};

struct KinematicsInfo {
  std::array<std::uint32_t, 6> checksum{};
  std::array<double, 6> dh_theta{};
  std::array<double, 6> dh_a{};
  std::array<double, 6> dh_d{};
  std::array<double, 6> dh_alpha{};
  std::uint32_t calibration_status{0};

  friend bool operator==(const KinematicsInfo&, const KinematicsInfo&) = default;
};
inline constexpr std::size_t kKinematicsInfoLength = 225;

struct ConfigurationData {
  std::array<double, 6> joint_min_rad{};
  std::array<double, 6> joint_max_rad{};
  std::array<double, 6> joint_max_speed_radps{};
  std::array<double, 6> joint_max_acceleration_radps2{};
  double v_joint_default{0};
  double a_joint_default{0};
  double v_tool_default{0};
  double a_tool_default{0};
  double eq_radius_m{0};
  std::array<double, 6> dh_a{};
  std::array<double, 6> dh_d{};
  std::array<double, 6> dh_alpha{};
  std::array<double, 6> dh_theta{};
  std::int32_t masterboard_version{0};
  std::int32_t controller_box_type{0};
  std::int32_t robot_type{0};
  std::int32_t robot_subtype{0};

  friend bool operator==(const ConfigurationData&, const ConfigurationData&) = default;
};
inline constexpr std::size_t kConfigurationDataLength = 445;

// The sub-packages below (3, 7–12) have the layout of 3.5+/5.x controllers as a URSim 5.8
// capture shows it (docs/PROTOCOLS.md); where later versions append bytes, or a version's
// layout goes on past the fields here, the rest stays opaque like any unknown tail.

/// Masterboard data (3): the fields every 3.x/5.x layout starts with; the euromap67 block is
/// on the wire only when `euromap67_installed`. 5.x appends 7 bytes (kept opaque).
struct MasterboardData {
  std::uint32_t digital_input_bits{0};
  std::uint32_t digital_output_bits{0};
  std::int8_t analog_input_range0{0};
  std::int8_t analog_input_range1{0};
  double analog_input0{0};
  double analog_input1{0};
  std::int8_t analog_output_domain0{0};
  std::int8_t analog_output_domain1{0};
  double analog_output0{0};
  double analog_output1{0};
  float masterboard_temperature_C{0};
  float robot_voltage_48V{0};
  float robot_current_A{0};
  float master_io_current_A{0};
  std::uint8_t safety_mode{0};
  std::uint8_t in_reduced_mode{0};
  std::uint8_t euromap67_installed{0};
  std::uint32_t euromap67_input_bits{0};  // only with euromap67_installed
  std::uint32_t euromap67_output_bits{0};
  float euromap67_voltage_24V{0};  // RTDE: euromap67_24V_voltage
  float euromap67_current_24V{0};

  friend bool operator==(const MasterboardData&, const MasterboardData&) = default;
};
inline constexpr std::size_t kMasterboardDataMinLength = 68;  // without euromap67 and 5.x tail

/// Force mode data (7): the wrench of force mode and the robot's dexterity.
struct ForceModeData {
  std::array<double, 6> wrench{};
  double robot_dexterity{0};

  friend bool operator==(const ForceModeData&, const ForceModeData&) = default;
};
inline constexpr std::size_t kForceModeDataLength = 61;

/// Additional info (8): teach-pendant freedrive button and freedrive over I/O. 5.x appends one
/// byte (kept opaque).
struct AdditionalInfo {
  std::uint8_t tp_button_state{0};
  bool freedrive_button_enabled{false};
  bool io_enabled_freedrive{false};

  friend bool operator==(const AdditionalInfo&, const AdditionalInfo&) = default;
};
inline constexpr std::size_t kAdditionalInfoMinLength = 8;

/// Calibration data (9): the force calibration values (internal use on a real controller).
struct CalibrationData {
  std::array<double, 6> fcal{};

  friend bool operator==(const CalibrationData&, const CalibrationData&) = default;
};
inline constexpr std::size_t kCalibrationDataLength = 53;

/// Safety data (10): documented only as internal; carried by position. The first word equals
/// the one after the masterboard's euromap block in the capture (a safety checksum).
struct SafetyData {
  std::uint32_t word{0};
  std::array<std::uint8_t, 2> flags{};
  std::array<double, 4> values{};

  friend bool operator==(const SafetyData&, const SafetyData&) = default;
};
inline constexpr std::size_t kSafetyDataLength = 43;

/// Tool communication info (11, e-Series): the tool's RS-485 settings.
struct ToolCommunicationInfo {
  bool enabled{false};
  std::int32_t baud_rate{0};
  std::int32_t parity{0};
  std::int32_t stop_bits{0};
  float rx_idle_chars{0};
  float tx_idle_chars{0};

  friend bool operator==(const ToolCommunicationInfo&, const ToolCommunicationInfo&) = default;
};
inline constexpr std::size_t kToolCommunicationInfoLength = 26;

/// Tool mode info (12, e-Series): tool output mode and the two digital outputs' modes.
struct ToolModeInfo {
  std::uint8_t output_mode{0};
  std::uint8_t digital_output_mode0{0};
  std::uint8_t digital_output_mode1{0};

  friend bool operator==(const ToolModeInfo&, const ToolModeInfo&) = default;
};
inline constexpr std::size_t kToolModeInfoLength = 8;

// ---- field lists: one per fixed sub-package ------------------------------------------------
// The one description of each layout, in wire order, walked by the decoder, the encoder and
// anything that shows a packet field by field (`urteleop decode --json`): `v(name, member)` per
// field, `s` const or not, names as docs/PROTOCOLS.md and the JSON give them. Per-joint values
// travel joint by joint, so such an array's name comes once per element, in order
// (`v("q_actual", s.q_actual[i])`). "reserved" is a field not for use. The walk ends where the
// layout of `version` does.

template <typename S, typename T>
concept FieldsOf = std::is_same_v<std::remove_const_t<S>, T>;

template <FieldsOf<RobotModeData> S, typename V>
constexpr void visit_fields(S& s, PrimaryVersion version, V& v) {
  v("timestamp", s.timestamp);
  v("real_robot_connected", s.real_robot_connected);
  v("real_robot_enabled", s.real_robot_enabled);
  v("power_on", s.power_on);
  v("emergency_stopped", s.emergency_stopped);
  v("protective_stopped", s.protective_stopped);
  v("program_running", s.program_running);
  v("program_paused", s.program_paused);
  v("robot_mode", s.robot_mode);
  if (version == PrimaryVersion::v1_x) {
    v("target_speed_fraction", s.target_speed_fraction);
    return;
  }
  v("control_mode", s.control_mode);
  v("target_speed_fraction", s.target_speed_fraction);
  v("speed_scaling", s.speed_scaling);
  if (version == PrimaryVersion::v3_0) return;
  v("target_speed_fraction_limit", s.target_speed_fraction_limit);
  if (version == PrimaryVersion::v3_2) return;
  v("reserved", s.reserved);
}

template <FieldsOf<JointData> S, typename V>
constexpr void visit_fields(S& s, V& v) {
  for (std::size_t i = 0; i < 6; ++i) {
    v("q_actual", s.q_actual[i]);
    v("q_target", s.q_target[i]);
    v("qd_actual", s.qd_actual[i]);
    v("current", s.current_A[i]);
    v("voltage", s.voltage_V[i]);
    v("motor_temperature", s.motor_temperature_C[i]);
    v("micro_temperature", s.micro_temperature_C[i]);
    v("joint_mode", s.joint_mode[i]);
  }
}

template <FieldsOf<ToolData> S, typename V>
constexpr void visit_fields(S& s, V& v) {
  v("analog_input_range2", s.analog_input_range2);
  v("analog_input_range3", s.analog_input_range3);
  v("analog_input2", s.analog_input2);
  v("analog_input3", s.analog_input3);
  v("tool_voltage_48V", s.tool_voltage_48V);
  v("tool_output_voltage", s.tool_output_voltage);
  v("tool_current", s.tool_current_A);
  v("tool_temperature", s.tool_temperature_C);
  v("tool_mode", s.tool_mode);
}

template <FieldsOf<CartesianInfo> S, typename V>
constexpr void visit_fields(S& s, PrimaryVersion version, V& v) {
  v("tcp_pose", s.tcp_pose);
  if (version != PrimaryVersion::v1_x) v("tcp_offset", s.tcp_offset);
}

template <FieldsOf<KinematicsInfo> S, typename V>
constexpr void visit_fields(S& s, V& v) {
  v("checksum", s.checksum);
  v("dh_theta", s.dh_theta);
  v("dh_a", s.dh_a);
  v("dh_d", s.dh_d);
  v("dh_alpha", s.dh_alpha);
  v("calibration_status", s.calibration_status);
}

template <FieldsOf<ConfigurationData> S, typename V>
constexpr void visit_fields(S& s, V& v) {
  for (std::size_t i = 0; i < 6; ++i) {
    v("joint_min", s.joint_min_rad[i]);
    v("joint_max", s.joint_max_rad[i]);
  }
  for (std::size_t i = 0; i < 6; ++i) {
    v("joint_max_speed", s.joint_max_speed_radps[i]);
    v("joint_max_acceleration", s.joint_max_acceleration_radps2[i]);
  }
  v("v_joint_default", s.v_joint_default);
  v("a_joint_default", s.a_joint_default);
  v("v_tool_default", s.v_tool_default);
  v("a_tool_default", s.a_tool_default);
  v("eq_radius", s.eq_radius_m);
  v("dh_a", s.dh_a);
  v("dh_d", s.dh_d);
  v("dh_alpha", s.dh_alpha);
  v("dh_theta", s.dh_theta);
  v("masterboard_version", s.masterboard_version);
  v("controller_box_type", s.controller_box_type);
  v("robot_type", s.robot_type);
  v("robot_subtype", s.robot_subtype);
}

// The later sub-packages (3, 7–12); the masterboard's euromap67 block only when installed.
template <FieldsOf<MasterboardData> S, typename V>
constexpr void visit_fields(S& s, V& v) {
  v("digital_input_bits", s.digital_input_bits);
  v("digital_output_bits", s.digital_output_bits);
  v("analog_input_range0", s.analog_input_range0);
  v("analog_input_range1", s.analog_input_range1);
  v("analog_input0", s.analog_input0);
  v("analog_input1", s.analog_input1);
  v("analog_output_domain0", s.analog_output_domain0);
  v("analog_output_domain1", s.analog_output_domain1);
  v("analog_output0", s.analog_output0);
  v("analog_output1", s.analog_output1);
  v("masterboard_temperature", s.masterboard_temperature_C);
  v("robot_voltage_48V", s.robot_voltage_48V);
  v("robot_current", s.robot_current_A);
  v("master_io_current", s.master_io_current_A);
  v("safety_mode", s.safety_mode);
  v("in_reduced_mode", s.in_reduced_mode);
  v("euromap67_installed", s.euromap67_installed);
  if (s.euromap67_installed == 0) return;
  v("euromap67_input_bits", s.euromap67_input_bits);
  v("euromap67_output_bits", s.euromap67_output_bits);
  v("euromap67_24V_voltage", s.euromap67_voltage_24V);
  v("euromap67_24V_current", s.euromap67_current_24V);
}

template <FieldsOf<ForceModeData> S, typename V>
constexpr void visit_fields(S& s, V& v) {
  v("wrench", s.wrench);
  v("robot_dexterity", s.robot_dexterity);
}

template <FieldsOf<AdditionalInfo> S, typename V>
constexpr void visit_fields(S& s, V& v) {
  v("tp_button_state", s.tp_button_state);
  v("freedrive_button_enabled", s.freedrive_button_enabled);
  v("io_enabled_freedrive", s.io_enabled_freedrive);
}

template <FieldsOf<CalibrationData> S, typename V>
constexpr void visit_fields(S& s, V& v) {
  v("fcal", s.fcal);
}

template <FieldsOf<SafetyData> S, typename V>
constexpr void visit_fields(S& s, V& v) {
  v("word", s.word);
  v("flags", s.flags);
  v("values", s.values);
}

template <FieldsOf<ToolCommunicationInfo> S, typename V>
constexpr void visit_fields(S& s, V& v) {
  v("enabled", s.enabled);
  v("baud_rate", s.baud_rate);
  v("parity", s.parity);
  v("stop_bits", s.stop_bits);
  v("rx_idle_chars", s.rx_idle_chars);
  v("tx_idle_chars", s.tx_idle_chars);
}

template <FieldsOf<ToolModeInfo> S, typename V>
constexpr void visit_fields(S& s, V& v) {
  v("output_mode", s.output_mode);
  v("digital_output_mode0", s.digital_output_mode0);
  v("digital_output_mode1", s.digital_output_mode1);
}

/// A decoded ROBOT_STATE. Known sub-packages land in their optionals; `order` records every
/// sub-package in wire order with any bytes we keep opaque (an unknown sub-package's payload, or
/// the tail of a known one longer than our layout) in `opaque`.
struct RobotStatePacket {
  static constexpr std::size_t kMaxSubPackages = 32;
  static constexpr std::size_t kOpaqueCapacity = 4096;

  struct SubPackage {
    std::uint8_t subtype{0};
    std::uint16_t opaque_offset{0};
    std::uint16_t opaque_length{0};
    // A sub-package of a modelled subtype kept whole as bytes (a layout of older firmware, or a
    // second copy): its fields are not written, only the bytes.
    bool opaque_only{false};
    friend bool operator==(const SubPackage&, const SubPackage&) = default;
  };

  // From the robot mode data length (without robot mode data: 1.x for a 53-100-byte cartesian
  // info, else 3.5+). Decoding and encoding lay out every sub-package by it.
  PrimaryVersion version{PrimaryVersion::v3_5_plus};
  std::optional<RobotModeData> robot_mode_data;
  std::optional<JointData> joint_data;
  std::optional<ToolData> tool_data;
  std::optional<CartesianInfo> cartesian_info;
  std::optional<KinematicsInfo> kinematics_info;
  std::optional<ConfigurationData> configuration_data;
  std::optional<MasterboardData> masterboard_data;
  std::optional<ForceModeData> force_mode_data;
  std::optional<AdditionalInfo> additional_info;
  std::optional<CalibrationData> calibration_data;
  std::optional<SafetyData> safety_data;
  std::optional<ToolCommunicationInfo> tool_communication_info;
  std::optional<ToolModeInfo> tool_mode_info;

  std::array<SubPackage, kMaxSubPackages> order{};
  std::size_t sub_package_count{0};
  std::array<std::uint8_t, kOpaqueCapacity> opaque{};
  std::size_t opaque_size{0};

  /// Appends an opaque sub-package (payload without the 5-byte header) to `order`.
  /// Returns false when `order` or `opaque` is full.
  /// Inline: the decoder calls it for every sub-package, mostly with an empty payload.
  bool add_opaque(std::uint8_t subtype, Bytes payload) {
    if (sub_package_count >= kMaxSubPackages || payload.size() > kOpaqueCapacity - opaque_size) {
      return false;
    }
    order[sub_package_count++] = {subtype, static_cast<std::uint16_t>(opaque_size),
                                  static_cast<std::uint16_t>(payload.size())};
    if (!payload.empty()) std::memcpy(opaque.data() + opaque_size, payload.data(), payload.size());
    opaque_size += payload.size();
    return true;
  }
  /// The opaque bytes kept for entry i of `order`.
  Bytes opaque_bytes(std::size_t i) const;

  friend bool operator==(const RobotStatePacket&, const RobotStatePacket&) = default;
};

/// Calls `f(subtype, name, optional)` for each modelled sub-package member of `s` (const or not),
/// in member order: the one list of them the codec and `urteleop decode --json` walk. Names as
/// docs/PROTOCOLS.md and the JSON give them.
template <FieldsOf<RobotStatePacket> P, typename F>
constexpr void visit_sub_packages(P& s, F&& f) {
  f(RobotStateSubtype::robot_mode_data, "robot_mode_data", s.robot_mode_data);
  f(RobotStateSubtype::joint_data, "joint_data", s.joint_data);
  f(RobotStateSubtype::tool_data, "tool_data", s.tool_data);
  f(RobotStateSubtype::cartesian_info, "cartesian_info", s.cartesian_info);
  f(RobotStateSubtype::kinematics_info, "kinematics_info", s.kinematics_info);
  f(RobotStateSubtype::configuration_data, "configuration_data", s.configuration_data);
  f(RobotStateSubtype::masterboard_data, "masterboard_data", s.masterboard_data);
  f(RobotStateSubtype::force_mode_data, "force_mode_data", s.force_mode_data);
  f(RobotStateSubtype::additional_info, "additional_info", s.additional_info);
  f(RobotStateSubtype::calibration_data, "calibration_data", s.calibration_data);
  f(RobotStateSubtype::safety_data, "safety_data", s.safety_data);
  f(RobotStateSubtype::tool_communication_info, "tool_communication_info", s.tool_communication_info);
  f(RobotStateSubtype::tool_mode_info, "tool_mode_info", s.tool_mode_info);
}

/// visit_fields of any sub-package, with `version` for the layouts that depend on it.
template <typename S, typename V>
constexpr void visit_layout(S& s, PrimaryVersion version, V& v) {
  if constexpr (requires { visit_fields(s, version, v); }) {
    visit_fields(s, version, v);
  } else {
    visit_fields(s, v);
  }
}

/// Header of any primary packet; checks that the length field equals packet.size().
struct PrimaryHeader {
  std::uint32_t length{0};
  std::uint8_t type{0};
};
Result<PrimaryHeader> decode_primary_header(Bytes packet);

/// Decodes a whole ROBOT_STATE packet (header included). Errors: truncated packet or
/// sub-package, a sub-package length below 5 or past the packet end, a known sub-package shorter
/// than its layout in the packet's generation, a known sub-package sent twice, more
/// sub-packages or opaque bytes than RobotStatePacket holds. What decodes re-encodes, with
/// `out.version`, to exactly `packet`.
Status decode_robot_state(Bytes packet, RobotStatePacket& out);

/// Encodes a ROBOT_STATE. When `state.order` is empty the present known sub-packages are
/// written in the controller's order (0, 1, 4, 5, 9, 3, 2, 6, 7, 8, 10, 11, 12); otherwise `order` is followed and
/// opaque bytes are replayed. Sub-package layouts follow `version`.
Result<std::size_t> encode_robot_state(const RobotStatePacket& state, PrimaryVersion version, MutableBytes out);

// ---- ROBOT_MESSAGE (type 20) -------------------------------------------------------------

enum class RobotMessageType : std::uint8_t {
  text = 0,
  program_label = 1,
  variable_update = 2,
  version = 3,
  safety_mode = 5,
  error_code = 6,
  key = 7,
  request_value = 9,
  runtime_exception = 10,
};
std::string_view to_string(RobotMessageType type);

inline constexpr std::int8_t kVersionMessageSource = -2;

struct VersionInfo {
  std::string_view project_name{};  // "URControl"
  std::uint8_t major{0};
  std::uint8_t minor{0};
  std::int32_t bugfix{0};  // "svn revision" on older controllers
  std::int32_t build{0};
  std::string_view build_date{};

  friend bool operator==(const VersionInfo&, const VersionInfo&) = default;
};

/// One ROBOT_MESSAGE. Which fields are meaningful depends on `type`:
/// text: text. key: code, argument, title, text (titles like PROGRAM_XXX_STARTED).
/// error_code: code, argument, report_level, data_type, data, text.
/// runtime_exception: line, column, text (script syntax and runtime errors).
/// version: version. Other types: `payload` holds the bytes after the message type.
struct RobotMessage {
  std::uint64_t timestamp{0};
  std::int8_t source{0};
  RobotMessageType type{RobotMessageType::text};
  std::int32_t code{0};
  std::int32_t argument{0};
  std::int32_t report_level{0};
  std::uint8_t data_type{0};
  std::uint32_t data{0};
  std::int32_t line{0};
  std::int32_t column{0};
  std::string_view title{};
  std::string_view text{};
  VersionInfo version{};
  Bytes payload{};

  static RobotMessage make_text(std::uint64_t timestamp, std::int8_t source, std::string_view text);
  static RobotMessage make_key(std::uint64_t timestamp, std::int8_t source, std::int32_t code, std::int32_t argument,
                               std::string_view title, std::string_view text);
  static RobotMessage make_runtime_exception(std::uint64_t timestamp, std::int8_t source, std::int32_t line,
                                             std::int32_t column, std::string_view text);
  static RobotMessage make_version(std::uint64_t timestamp, const VersionInfo& version);
};

Status decode_robot_message(Bytes packet, RobotMessage& out);
Result<RobotMessage> decode_robot_message(Bytes packet);
Result<std::size_t> encode_robot_message(const RobotMessage& message, MutableBytes out);

/// Title text of the KEY messages a controller sends when a program starts or stops
/// ("PROGRAM_XXX_STARTED" / "PROGRAM_XXX_STOPPED").
inline constexpr std::string_view kProgramStartedTitle = "PROGRAM_XXX_STARTED";
inline constexpr std::string_view kProgramStoppedTitle = "PROGRAM_XXX_STOPPED";

}  // namespace urteleop::ur
