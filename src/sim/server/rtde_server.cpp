// RTDE on the simulator: name → value resolution, register writes, and the per-connection
// protocol session (version negotiation, URControl version, setup, start/pause, data packages).

#include "urteleop/sim/server/rtde_server.hpp"

#include "server_internal.hpp"
#include "urteleop/ur/stream_framer.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <unordered_map>

namespace urteleop::sim {

namespace {

// "input_int_register_12" → (int register, 12); the type table has already checked the range.
struct RegisterName {
  bool input{false};
  char kind{0};  // 'i' int, 'd' double, 'b' bit
  std::uint8_t index{0};
};
std::optional<RegisterName> parse_register_name(std::string_view name) {
  RegisterName out{};
  if (name.starts_with("input_")) {
    out.input = true;
    name.remove_prefix(6);
  } else if (name.starts_with("output_")) {
    name.remove_prefix(7);
  } else {
    return std::nullopt;
  }
  constexpr std::array<std::pair<std::string_view, char>, 3> kKinds{
      {{"int_register_", 'i'}, {"double_register_", 'd'}, {"bit_register_", 'b'}}};
  for (const auto& [prefix, kind] : kKinds) {
    if (!name.starts_with(prefix)) continue;
    name.remove_prefix(prefix.size());
    unsigned value = 0;
    const auto [end, error] = std::from_chars(name.data(), name.data() + name.size(), value);
    if (error != std::errc{} || end != name.data() + name.size() || value > 127) return std::nullopt;
    out.kind = kind;
    out.index = static_cast<std::uint8_t>(value);
    return out;
  }
  return std::nullopt;
}

void put6(ur::RtdeValue& out, const std::array<double, 6>& v) { out.real = v; }
void put3(ur::RtdeValue& out, const std::array<double, 3>& v) {
  for (std::size_t i = 0; i < 3; ++i) out.real[i] = v[i];
}
void put(ur::RtdeValue& out, double v) { out.real[0] = v; }
void put_integer(ur::RtdeValue& out, std::uint64_t v) { out.integer[0] = v; }
std::uint64_t signed_bits(std::int32_t v) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(v)); }

bool bit_of(const std::array<std::uint64_t, 2>& bits, std::uint8_t index) { return RtdeRegisters::bit(bits, index); }

std::uint64_t robot_status_bits(const ControllerState& s) {
  // Bit 0 power on, bit 1 program running.
  const bool powered =
      s.robot_mode == RobotMode::idle || s.robot_mode == RobotMode::running || s.robot_mode == RobotMode::power_on;
  return (powered ? 1U : 0U) | (s.program_running ? 2U : 0U);
}

std::uint64_t safety_status_bits(const ControllerState& s) {
  // Bit 0 normal, 1 reduced, 2 protective stop, 3 recovery, 4 safeguard stop, 5 system
  // e-stop, 6 robot e-stop, 7 e-stop (either), 8 violation, 9 fault, 10 stopped due to safety.
  const int mode = static_cast<int>(s.safety_mode);
  std::uint64_t bits = mode >= 1 && mode <= 9 ? (std::uint64_t{1} << (mode < 8 ? mode - 1 : mode)) : 0U;
  if (s.safety_mode == SafetyMode::system_emergency_stop || s.safety_mode == SafetyMode::robot_emergency_stop) {
    bits |= 1U << 7U;
  }
  if (s.safety_mode == SafetyMode::protective_stop) bits |= 1U << 10U;  // stopped due to safety
  return bits;
}

using St = ControllerState;
using Regs = RtdeRegisters;
using Val = ur::RtdeValue;

/// One row per output variable the controller has: a new one is a row here. The type is the
/// protocol's (ur::rtde_output_type); `read` is zeros where the simulator has no model of the
/// quantity; `availability` is which simulated controller has it (docs/SIMULATOR_SERVER.md,
/// "RTDE outputs by version": the RTDE guide's version column; rows marked there as assumed).
struct OutputRow {
  std::string_view name;
  RtdeOutputReader read;
  RtdeAvailability availability;
};

constexpr RtdeAvailability kBoth = RtdeAvailability::both;
constexpr RtdeAvailability kESeries = RtdeAvailability::e_series;
constexpr RtdeAvailability kLater = RtdeAvailability::after_5_9;
constexpr RtdeOutputReader kZero = &read_rtde_zero;

constexpr std::array kOutputs{
    OutputRow{"timestamp", [](const St& s, const Regs&, std::uint8_t, Val& o) { put(o, s.time_s); }, kBoth},
    OutputRow{"target_q", [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.target.q_rad); }, kBoth},
    OutputRow{"target_qd", [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.target.qd_radps); }, kBoth},
    OutputRow{"target_qdd", [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.target.qdd_radps2); },
              kBoth},
    OutputRow{"target_current", [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.current_target_A); },
              kBoth},
    OutputRow{"target_moment", [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.moment_target_Nm); },
              kBoth},
    OutputRow{"actual_q", [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.actual.q_rad); }, kBoth},
    OutputRow{"actual_qd", [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.actual.qd_radps); }, kBoth},
    OutputRow{"actual_current", [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.current_actual_A); },
              kBoth},
    OutputRow{"actual_current_window", kZero, kLater},
    OutputRow{"actual_current_as_torque", kZero, kLater},
    OutputRow{"joint_control_output",
              [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.current_control_A); }, kBoth},
    OutputRow{"actual_TCP_pose", [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.tcp_pose_actual); },
              kBoth},
    OutputRow{"actual_TCP_speed", [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.tcp_speed_actual); },
              kBoth},
    OutputRow{"actual_TCP_force", [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.tcp_force); }, kBoth},
    OutputRow{"target_TCP_pose", [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.tcp_pose_target); },
              kBoth},
    OutputRow{"target_TCP_speed", [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.tcp_speed_target); },
              kBoth},
    OutputRow{"tcp_offset", [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.tcp_offset); }, kBoth},
    OutputRow{"actual_TCP_acceleration", kZero, kLater},
    OutputRow{"target_TCP_acceleration", kZero, kLater},
    OutputRow{"actual_digital_input_bits",
              [](const St& s, const Regs&, std::uint8_t, Val& o) { put_integer(o, s.digital_inputs); }, kBoth},
    OutputRow{"actual_configurable_digital_input_bits", kZero, kLater},
    OutputRow{"actual_digital_output_bits",
              [](const St& s, const Regs&, std::uint8_t, Val& o) { put_integer(o, s.digital_outputs); }, kBoth},
    OutputRow{"actual_configurable_digital_output_bits", kZero, kLater},
    OutputRow{"joint_temperatures",
              [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.motor_temperature_C); }, kBoth},
    OutputRow{"actual_execution_time", kZero, kBoth},
    OutputRow{"target_execution_time", kZero, kLater},
    OutputRow{"robot_mode",
              [](const St& s, const Regs&, std::uint8_t, Val& o) {
                put_integer(o, signed_bits(static_cast<std::int32_t>(s.robot_mode)));
              },
              kBoth},
    OutputRow{"joint_mode",
              [](const St& s, const Regs&, std::uint8_t, Val& o) {
                for (std::size_t i = 0; i < 6; ++i)
                  o.integer[i] = signed_bits(static_cast<std::int32_t>(s.joint_modes[i]));
              },
              kBoth},
    OutputRow{"safety_mode",
              [](const St& s, const Regs&, std::uint8_t, Val& o) {
                put_integer(o, static_cast<std::uint64_t>(s.safety_mode));
              },
              kBoth},
    OutputRow{"safety_status",
              [](const St& s, const Regs&, std::uint8_t, Val& o) {
                put_integer(o, static_cast<std::uint64_t>(s.safety_status));
              },
              kBoth},
    OutputRow{"actual_tool_accelerometer",
              [](const St& s, const Regs&, std::uint8_t, Val& o) { put3(o, s.tool_accelerometer_mps2); }, kBoth},
    OutputRow{"speed_scaling", [](const St& s, const Regs&, std::uint8_t, Val& o) { put(o, s.speed_scaling); }, kBoth},
    OutputRow{"target_speed_fraction",
              [](const St& s, const Regs&, std::uint8_t, Val& o) { put(o, s.target_speed_fraction); }, kBoth},
    OutputRow{"actual_momentum", [](const St& s, const Regs&, std::uint8_t, Val& o) { put(o, s.linear_momentum_norm); },
              kBoth},
    OutputRow{"actual_main_voltage", [](const St& s, const Regs&, std::uint8_t, Val& o) { put(o, s.main_voltage_V); },
              kBoth},
    OutputRow{"actual_robot_voltage", [](const St& s, const Regs&, std::uint8_t, Val& o) { put(o, s.robot_voltage_V); },
              kBoth},
    OutputRow{"actual_robot_current", [](const St& s, const Regs&, std::uint8_t, Val& o) { put(o, s.robot_current_A); },
              kBoth},
    OutputRow{"actual_joint_voltage",
              [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.joint_voltage_V); }, kBoth},
    OutputRow{
        "runtime_state",
        [](const St& s, const Regs&, std::uint8_t, Val& o) { put_integer(o, rtde_runtime_state(s.program_state)); },
        kBoth},
    OutputRow{"elbow_position", [](const St& s, const Regs&, std::uint8_t, Val& o) { put3(o, s.elbow_position_m); },
              kBoth},
    OutputRow{"elbow_velocity", [](const St& s, const Regs&, std::uint8_t, Val& o) { put3(o, s.elbow_velocity_mps); },
              kBoth},
    OutputRow{"robot_status_bits",
              [](const St& s, const Regs&, std::uint8_t, Val& o) { put_integer(o, robot_status_bits(s)); }, kBoth},
    OutputRow{"safety_status_bits",
              [](const St& s, const Regs&, std::uint8_t, Val& o) { put_integer(o, safety_status_bits(s)); }, kBoth},
    OutputRow{"analog_io_types", kZero, kBoth},
    OutputRow{"standard_analog_input0", kZero, kBoth},
    OutputRow{"standard_analog_input1", kZero, kBoth},
    OutputRow{"standard_analog_output0", kZero, kBoth},
    OutputRow{"standard_analog_output1", kZero, kBoth},
    OutputRow{"io_current", kZero, kBoth},
    OutputRow{"euromap67_input_bits", kZero, kBoth},
    OutputRow{"euromap67_output_bits", kZero, kBoth},
    OutputRow{"euromap67_24V_voltage", kZero, kBoth},
    OutputRow{"euromap67_24V_current", kZero, kBoth},
    OutputRow{"tool_mode", [](const St&, const Regs&, std::uint8_t, Val& o) { put_integer(o, 253); }, kBoth},
    OutputRow{"tool_analog_input_types", kZero, kBoth},
    OutputRow{"tool_analog_input0", kZero, kBoth},
    OutputRow{"tool_analog_input1", kZero, kBoth},
    OutputRow{"tool_output_voltage", kZero, kBoth},
    OutputRow{"tool_output_current", kZero, kBoth},
    OutputRow{"tool_temperature", kZero, kBoth},
    OutputRow{"tool_output_mode", kZero, kESeries},
    OutputRow{"tool_digital_output0_mode", kZero, kESeries},
    OutputRow{"tool_digital_output1_mode", kZero, kESeries},
    OutputRow{"tcp_force_scalar",
              [](const St& s, const Regs&, std::uint8_t, Val& o) {
                put(o, std::hypot(s.tcp_force[0], s.tcp_force[1], s.tcp_force[2]));
              },
              kBoth},
    OutputRow{"payload", kZero, kBoth},
    OutputRow{"payload_cog", kZero, kBoth},
    OutputRow{"payload_inertia", kZero, kESeries},
    OutputRow{"script_control_line", kZero, kBoth},
    OutputRow{"ft_raw_wrench", [](const St& s, const Regs&, std::uint8_t, Val& o) { put6(o, s.ft_raw_wrench); },
              kESeries},
    OutputRow{"joint_position_deviation_ratio", kZero, kESeries},
    OutputRow{"collision_detection_ratio", kZero, kESeries},
    OutputRow{"actual_robot_energy_consumed", kZero, kLater},
    OutputRow{"actual_robot_braking_energy_dissipated", kZero, kLater},
    OutputRow{"encoder0_raw", kZero, kLater},
    OutputRow{"encoder1_raw", kZero, kLater},
    OutputRow{"wrench_calc_from_currents", kZero, kLater},
    OutputRow{"time_scale_source", kZero, kLater},
    OutputRow{"target_gravity", kZero, kLater},
    OutputRow{"target_base_acceleration", kZero, kLater},
    OutputRow{"control_step", kZero, kLater},
    OutputRow{"target_base_wrench", kZero, kLater},
    OutputRow{"input_bit_registers0_to_31",
              [](const St&, const Regs& r, std::uint8_t, Val& o) { put_integer(o, r.input_bits[0] & 0xFFFFFFFFU); },
              kBoth},
    OutputRow{"input_bit_registers32_to_63",
              [](const St&, const Regs& r, std::uint8_t, Val& o) { put_integer(o, r.input_bits[0] >> 32U); }, kBoth},
    OutputRow{"output_bit_registers0_to_31",
              [](const St&, const Regs& r, std::uint8_t, Val& o) { put_integer(o, r.output_bits[0] & 0xFFFFFFFFU); },
              kBoth},
    OutputRow{"output_bit_registers32_to_63",
              [](const St&, const Regs& r, std::uint8_t, Val& o) { put_integer(o, r.output_bits[0] >> 32U); }, kBoth},
};

bool available_on(RtdeAvailability availability, ControllerSeries series) {
  switch (availability) {
    case RtdeAvailability::both:
      return true;
    case RtdeAvailability::e_series:
      return series == ControllerSeries::e_series;
    case RtdeAvailability::after_5_9:
      return false;
  }
  return false;
}

// The numbered registers ("input_int_register_12"), by direction and kind; index: the number.
void read_input_int(const St&, const Regs& r, std::uint8_t i, Val& o) { put_integer(o, signed_bits(r.input_int[i])); }
void read_input_double(const St&, const Regs& r, std::uint8_t i, Val& o) { put(o, r.input_double[i]); }
void read_input_bit(const St&, const Regs& r, std::uint8_t i, Val& o) {
  put_integer(o, bit_of(r.input_bits, i) ? 1 : 0);
}
void read_output_int(const St&, const Regs& r, std::uint8_t i, Val& o) { put_integer(o, signed_bits(r.output_int[i])); }
void read_output_double(const St&, const Regs& r, std::uint8_t i, Val& o) { put(o, r.output_double[i]); }
void read_output_bit(const St&, const Regs& r, std::uint8_t i, Val& o) {
  put_integer(o, bit_of(r.output_bits, i) ? 1 : 0);
}

}  // namespace

std::uint32_t rtde_runtime_state(ProgramState state) {
  switch (state) {
    case ProgramState::stopped:
      return 1;
    case ProgramState::running:
      return 2;
    case ProgramState::pausing:
      return 3;
    case ProgramState::paused:
      return 4;
  }
  return 1;
}

std::optional<RtdeAvailability> rtde_output_availability(std::string_view name) {
  if (!ur::rtde_output_type(name)) return std::nullopt;
  for (const OutputRow& row : kOutputs) {
    if (row.name == name) return row.availability;
  }
  if (parse_register_name(name)) return RtdeAvailability::both;
  return std::nullopt;  // a name the protocol table knows but this one lacks: a test catches it
}

std::optional<RtdeOutputField> resolve_rtde_output(std::string_view name, ControllerSeries series) {
  const std::optional<ur::RtdeType> type = ur::rtde_output_type(name);
  if (!type) return std::nullopt;
  RtdeOutputField field{&read_rtde_zero, 0, *type};
  for (const OutputRow& row : kOutputs) {
    if (row.name == name) {
      if (!available_on(row.availability, series)) return std::nullopt;
      field.read = row.read;
      return field;
    }
  }
  const auto reg = parse_register_name(name);
  if (!reg) return std::nullopt;
  field.index = reg->index;
  switch (reg->kind) {
    case 'i':
      field.read = reg->input ? &read_input_int : &read_output_int;
      break;
    case 'd':
      field.read = reg->input ? &read_input_double : &read_output_double;
      break;
    default:
      field.read = reg->input ? &read_input_bit : &read_output_bit;
      break;
  }
  return field;
}

void read_rtde_zero(const ControllerState&, const RtdeRegisters&, std::uint8_t, ur::RtdeValue&) {}

void read_rtde_output(const RtdeOutputField& field, const ControllerState& s, const RtdeRegisters& r,
                      ur::RtdeValue& out) {
  out = {};
  field.read(s, r, field.index, out);
}

std::optional<RtdeInputField> resolve_rtde_input(std::string_view name) {
  const std::optional<ur::RtdeType> type = ur::rtde_input_type(name);
  if (!type) return std::nullopt;
  const std::optional<std::uint16_t> slot = rtde_input_slot(name);
  if (!slot) return std::nullopt;
  RtdeInputField field{RtdeInputField::Target::ignored, 0, *type, *slot};
  if (name == "input_bit_registers0_to_31") {
    field.target = RtdeInputField::Target::bits_0_31;
  } else if (name == "input_bit_registers32_to_63") {
    field.target = RtdeInputField::Target::bits_32_63;
  } else if (const auto reg = parse_register_name(name); reg && reg->input) {
    field.index = reg->index;
    field.target = reg->kind == 'i'   ? RtdeInputField::Target::int_register
                   : reg->kind == 'd' ? RtdeInputField::Target::double_register
                                      : RtdeInputField::Target::bit_register;
  }
  return field;
}

void write_rtde_input(const RtdeInputField& field, const ur::RtdeValue& value, RtdeInputs& in) {
  using Target = RtdeInputField::Target;
  switch (field.target) {
    case Target::ignored:
      break;
    case Target::int_register:
      if (field.index < in.int_registers.size()) in.int_registers[field.index] = value.as_int32();
      break;
    case Target::double_register:
      if (field.index < in.double_registers.size()) in.double_registers[field.index] = value.as_double();
      break;
    case Target::bit_register:
      RtdeRegisters::set_bit(in.bits, field.index, value.as_bool());
      break;
    case Target::bits_0_31:
      in.bits[0] = (in.bits[0] & 0xFFFFFFFF00000000ULL) | value.as_uint32();
      break;
    case Target::bits_32_63:
      in.bits[0] = (in.bits[0] & 0xFFFFFFFFULL) | (std::uint64_t{value.as_uint32()} << 32U);
      break;
  }
  if (field.slot < in.refreshed.size()) ++in.refreshed[field.slot];
}

// ---- The RTDE session ------------------------------------------------------------------------

namespace detail {
namespace {

constexpr std::size_t kMaxOutputRecipes = 8;
constexpr std::size_t kMaxInputRecipes = 16;

struct OutputRecipe {
  ur::RtdeRecipe recipe{};
  std::array<RtdeOutputField, ur::RtdeRecipe::kMaxVariables> fields{};
  std::uint64_t every_cycles{1};
};

struct InputRecipe {
  ur::RtdeRecipe recipe{};
  std::array<RtdeInputField, ur::RtdeRecipe::kMaxVariables> fields{};
};

class RtdeSession final : public Session {
 public:
  RtdeSession(ServerCore& core, asio::ip::tcp::socket socket, std::uint64_t id)
      : Session(core, std::move(socket), ServerPort::rtde, id) {}

  void on_bytes(ur::Bytes bytes) override {
    if (!headers_plausible(bytes)) {
      refuse("not an RTDE message type");
      return;
    }
    while (!bytes.empty() && !closed()) {
      const std::size_t taken = framer_.push(bytes);
      bytes = bytes.subspan(taken);
      for (;;) {
        const ur::FramerOutput out = framer_.next();
        if (out.event == ur::FramerEvent::need_more) break;
        if (out.event == ur::FramerEvent::error) {
          refuse(out.error.what);
          return;
        }
        handle(out.packet);
        if (closed()) return;
      }
    }
  }

  void on_state(PublishCache& cache) override {
    if (!started_) return;
    const Snapshot& snapshot = *cache.snapshot;
    for (std::size_t r = 0; r < output_count_; ++r) {
      OutputRecipe& out = outputs_[r];
      if (snapshot.state.cycle % out.every_cycles != 0) continue;
      data_.recipe_id = out.recipe.id;
      data_.count = out.recipe.count;
      for (std::size_t i = 0; i < out.recipe.count; ++i) {
        read_rtde_output(out.fields[i], snapshot.state, snapshot.registers, data_.values[i]);
      }
      const auto n = ur::encode_data_package(out.recipe, data_, protocol_, buffer_);
      if (n.ok()) send({buffer_.data(), *n}, true);
    }
  }

  void on_close() override {
    auto& claims = core_.rtde_input_claims();
    std::erase_if(claims, [this](const auto& entry) { return entry.second == id(); });
  }

 private:
  void handle(ur::Bytes packet) {
    ur::Bytes payload{};
    const auto header = ur::decode_rtde_header(packet, &payload);
    if (!header.ok()) {
      refuse(header.error().what);
      return;
    }
    switch (header->type) {
      case ur::RtdeMessageType::request_protocol_version: {
        const auto version = ur::decode_request_protocol_version(packet);
        if (!version.ok()) return refuse(version.error().what);
        const bool accepted = *version == ur::kRtdeProtocolV1 || *version == ur::kRtdeProtocolV2;
        if (accepted) protocol_ = *version;
        return reply(ur::encode_accepted_reply(header->type, accepted, buffer_));
      }
      case ur::RtdeMessageType::get_urcontrol_version: {
        if (const ur::Status s = ur::decode_empty_request(packet, header->type); !s.ok()) {
          return refuse(s.error().what);
        }
        const SoftwareVersion v = simulated_software(core_.config().controller.series);
        const ur::UrControlVersion version{static_cast<std::uint32_t>(v.major), static_cast<std::uint32_t>(v.minor),
                                           static_cast<std::uint32_t>(v.bugfix), static_cast<std::uint32_t>(v.build)};
        return reply(ur::encode_urcontrol_version_reply(version, buffer_));
      }
      case ur::RtdeMessageType::text_message: {
        const auto message = ur::decode_text_message(packet, protocol_);
        if (!message.ok()) return refuse(message.error().what);
        return;  // a controller logs client messages and does not answer them
      }
      case ur::RtdeMessageType::setup_outputs:
        return setup_outputs(packet);
      case ur::RtdeMessageType::setup_inputs:
        return setup_inputs(packet);
      case ur::RtdeMessageType::start:
      case ur::RtdeMessageType::pause: {
        if (const ur::Status s = ur::decode_empty_request(packet, header->type); !s.ok()) {
          return refuse(s.error().what);
        }
        started_ = header->type == ur::RtdeMessageType::start;
        return reply(ur::encode_accepted_reply(header->type, true, buffer_));
      }
      case ur::RtdeMessageType::data_package:
        return apply_inputs(packet);
    }
  }

  // Output and input recipes are numbered apart, each 1, 2, 3, ... in the order they are set up
  // (ur_rtde counts on its first input recipe being 1 whatever outputs came first); a setup
  // with a NOT_FOUND or IN_USE answer gets id 0 and uses up no number.
  void setup_outputs(ur::Bytes packet) {
    const auto request = ur::decode_setup_outputs(packet, protocol_);
    if (!request.ok()) return refuse(request.error().what);
    if (started_) return reply_setup(ur::RtdeMessageType::setup_outputs, 0, "", "setup while started");
    std::array<char, 4096> types{};
    const ControllerSeries series = core_.config().controller.series;
    const ur::SetupLookup lookup = [](const void* context, std::string_view name) {
      const auto& on = *static_cast<const ControllerSeries*>(context);
      const auto field = resolve_rtde_output(name, on);
      return ur::SetupVerdict{field ? std::optional<ur::RtdeType>{field->type} : std::nullopt, false};
    };
    const auto answer = ur::answer_setup(request->names, lookup, &series, 0, types);
    if (!answer) return reply_setup(ur::RtdeMessageType::setup_outputs, 0, "", "recipe too long");
    const std::string_view types_text{types.data(), answer->text_length};
    // Protocol 1 has one output recipe (its packages carry no id): a new setup replaces it.
    const bool v1 = protocol_ == ur::kRtdeProtocolV1;
    const std::size_t slot = v1 ? 0 : output_count_;
    std::uint8_t recipe_id = 0;
    if (answer->all_found && slot < kMaxOutputRecipes) {
      recipe_id = v1 ? 1 : static_cast<std::uint8_t>(output_count_ + 1);
      OutputRecipe& out = outputs_[slot];
      out.recipe = answer->recipe;
      out.recipe.id = recipe_id;
      ur::for_each_csv_item(request->names, [&](std::size_t i, std::string_view name) {
        if (i < out.fields.size()) out.fields[i] = resolve_rtde_output(name, series).value_or(RtdeOutputField{});
      });
      out.every_cycles = every_cycles(v1 ? 0.0 : request->frequency_hz);
      output_count_ = std::max(output_count_, slot + 1);
    }
    reply_setup(ur::RtdeMessageType::setup_outputs, recipe_id, types_text, nullptr);
  }

  void setup_inputs(ur::Bytes packet) {
    const auto names = ur::decode_setup_inputs(packet);
    if (!names.ok()) return refuse(names.error().what);
    if (started_) return reply_setup(ur::RtdeMessageType::setup_inputs, 0, "", "setup while started");
    std::array<char, 4096> types{};
    struct Claims {
      const std::unordered_map<std::string, std::uint64_t>* held;
      std::uint64_t session;
    };
    const Claims claims{&core_.rtde_input_claims(), id()};
    const ur::SetupLookup lookup = [](const void* context, std::string_view name) {
      const auto& c = *static_cast<const Claims*>(context);
      const auto field = resolve_rtde_input(name);
      ur::SetupVerdict verdict{field ? std::optional<ur::RtdeType>{field->type} : std::nullopt, false};
      if (field) {
        const auto found = c.held->find(std::string(name));
        verdict.in_use = found != c.held->end() && found->second != c.session;
      }
      return verdict;
    };
    const auto answer = ur::answer_setup(*names, lookup, &claims, 0, types);
    if (!answer) return reply_setup(ur::RtdeMessageType::setup_inputs, 0, "", "recipe too long");
    const std::string_view types_text{types.data(), answer->text_length};
    std::uint8_t recipe_id = 0;
    if (answer->all_found && input_count_ < kMaxInputRecipes) {
      recipe_id = static_cast<std::uint8_t>(input_count_ + 1);
      InputRecipe& in = inputs_[input_count_++];
      in.recipe = answer->recipe;
      in.recipe.id = recipe_id;
      ur::for_each_csv_item(*names, [&](std::size_t i, std::string_view name) {
        if (i >= in.fields.size()) return;
        in.fields[i] = resolve_rtde_input(name).value_or(RtdeInputField{});
        core_.rtde_input_claims()[std::string(name)] = id();
      });
    }
    reply_setup(ur::RtdeMessageType::setup_inputs, recipe_id, types_text, nullptr);
  }

  void apply_inputs(ur::Bytes packet) {
    // The recipe id follows the header; find the recipe, then decode by it.
    if (packet.size() < ur::kRtdeHeaderSize + 1) return refuse("data package without a recipe id");
    const std::uint8_t recipe_id = packet[ur::kRtdeHeaderSize];
    const InputRecipe* in = nullptr;
    for (std::size_t i = 0; i < input_count_; ++i) {
      if (inputs_[i].recipe.id == recipe_id) in = &inputs_[i];
    }
    if (in == nullptr) return refuse("data package for a recipe that was not set up");
    const ur::Status status = ur::decode_data_package(packet, in->recipe, ur::kRtdeProtocolV2, data_);
    if (!status.ok()) return refuse(status.error().what);
    // Written into the I/O thread's copy and published whole: the cycle takes the newest.
    RtdeInputs& inputs = core_.rtde_inputs();
    for (std::size_t i = 0; i < data_.count; ++i) write_rtde_input(in->fields[i], data_.values[i], inputs);
    core_.publish_rtde_inputs();
  }

  // Looks at each header as soon as its 3 bytes are in, so a stream of garbage whose first
  // "size" is large is refused at once instead of being waited on.
  bool headers_plausible(ur::Bytes bytes) {
    for (const std::uint8_t b : bytes) {
      if (until_next_header_ > 0) {
        --until_next_header_;
        continue;
      }
      header_[header_fill_++] = b;
      if (header_fill_ < ur::kRtdeHeaderSize) continue;
      header_fill_ = 0;
      const std::size_t size = (std::size_t{header_[0]} << 8U) | header_[1];
      constexpr std::string_view kTypes = "VvMUOISP";
      if (size < ur::kRtdeHeaderSize || kTypes.find(static_cast<char>(header_[2])) == std::string_view::npos) {
        return false;
      }
      until_next_header_ = size - ur::kRtdeHeaderSize;
    }
    return true;
  }

  std::uint64_t every_cycles(double frequency_hz) const {
    // Frequency → every k-th cycle; 0 (protocol 1) or above the cycle rate → every cycle.
    const double cycle_hz = 1.0 / core_.cycle_period_s();
    if (!(frequency_hz > 0.0) || frequency_hz >= cycle_hz) return 1;
    return std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(cycle_hz / frequency_hz)));
  }

  void reply(const ur::Result<std::size_t>& encoded) {
    if (encoded.ok()) send({buffer_.data(), *encoded}, false);
  }

  void reply_setup(ur::RtdeMessageType type, std::uint8_t recipe_id, std::string_view types, const char* problem) {
    if (problem != nullptr) send_text(problem, ur::RtdeMessageLevel::error);
    reply(ur::encode_setup_reply(type, {recipe_id, types}, protocol_, buffer_));
  }

  void send_text(std::string_view text, ur::RtdeMessageLevel level) {
    const auto n = ur::encode_text_message({text, "RTDE", level}, protocol_, buffer_);
    if (n.ok()) send({buffer_.data(), *n}, false);
  }

  // A packet the server cannot take: say why (as a text message) and close the connection.
  void refuse(std::string_view why) {
    send_text(why, ur::RtdeMessageLevel::error);
    close("malformed RTDE packet");
  }

  ur::StreamFramer framer_{ur::StreamFramer::Protocol::rtde};
  std::array<std::uint8_t, ur::kRtdeHeaderSize> header_{};
  std::size_t header_fill_{0};
  std::size_t until_next_header_{0};
  std::uint16_t protocol_{ur::kRtdeProtocolV1};
  bool started_{false};
  std::array<OutputRecipe, kMaxOutputRecipes> outputs_{};
  std::size_t output_count_{0};
  std::array<InputRecipe, kMaxInputRecipes> inputs_{};
  std::size_t input_count_{0};
  ur::RtdeDataPackage data_{};
  std::array<std::uint8_t, ur::kMaxRtdePacket> buffer_{};
};

}  // namespace

std::shared_ptr<Session> make_rtde_session(ServerCore& core, asio::ip::tcp::socket socket, std::uint64_t id) {
  return std::make_shared<RtdeSession>(core, std::move(socket), id);
}

}  // namespace detail
}  // namespace urteleop::sim
