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

struct NamedSource {
  std::string_view name;
  RtdeSource source;
};

constexpr std::array kOutputSources{
    NamedSource{"timestamp", RtdeSource::timestamp},
    NamedSource{"target_q", RtdeSource::target_q},
    NamedSource{"target_qd", RtdeSource::target_qd},
    NamedSource{"target_qdd", RtdeSource::target_qdd},
    NamedSource{"target_current", RtdeSource::target_current},
    NamedSource{"target_moment", RtdeSource::target_moment},
    NamedSource{"actual_q", RtdeSource::actual_q},
    NamedSource{"actual_qd", RtdeSource::actual_qd},
    NamedSource{"actual_current", RtdeSource::actual_current},
    NamedSource{"joint_control_output", RtdeSource::joint_control_output},
    NamedSource{"actual_TCP_pose", RtdeSource::actual_tcp_pose},
    NamedSource{"actual_TCP_speed", RtdeSource::actual_tcp_speed},
    NamedSource{"actual_TCP_force", RtdeSource::actual_tcp_force},
    NamedSource{"target_TCP_pose", RtdeSource::target_tcp_pose},
    NamedSource{"target_TCP_speed", RtdeSource::target_tcp_speed},
    NamedSource{"actual_digital_input_bits", RtdeSource::digital_input_bits},
    NamedSource{"actual_digital_output_bits", RtdeSource::digital_output_bits},
    NamedSource{"joint_temperatures", RtdeSource::joint_temperatures},
    NamedSource{"robot_mode", RtdeSource::robot_mode},
    NamedSource{"joint_mode", RtdeSource::joint_mode},
    NamedSource{"safety_mode", RtdeSource::safety_mode},
    NamedSource{"safety_status", RtdeSource::safety_status},
    NamedSource{"actual_tool_accelerometer", RtdeSource::tool_accelerometer},
    NamedSource{"speed_scaling", RtdeSource::speed_scaling},
    NamedSource{"target_speed_fraction", RtdeSource::target_speed_fraction},
    NamedSource{"actual_momentum", RtdeSource::momentum},
    NamedSource{"actual_main_voltage", RtdeSource::main_voltage},
    NamedSource{"actual_robot_voltage", RtdeSource::robot_voltage},
    NamedSource{"actual_robot_current", RtdeSource::robot_current},
    NamedSource{"actual_joint_voltage", RtdeSource::joint_voltage},
    NamedSource{"runtime_state", RtdeSource::runtime_state},
    NamedSource{"elbow_position", RtdeSource::elbow_position},
    NamedSource{"elbow_velocity", RtdeSource::elbow_velocity},
    NamedSource{"robot_status_bits", RtdeSource::robot_status_bits},
    NamedSource{"safety_status_bits", RtdeSource::safety_status_bits},
    NamedSource{"tool_mode", RtdeSource::tool_mode},
    NamedSource{"input_bit_registers0_to_31", RtdeSource::input_bits_0_31},
    NamedSource{"input_bit_registers32_to_63", RtdeSource::input_bits_32_63},
    NamedSource{"output_bit_registers0_to_31", RtdeSource::output_bits_0_31},
    NamedSource{"output_bit_registers32_to_63", RtdeSource::output_bits_32_63},
};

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

bool bit_of(const std::array<std::uint64_t, 2>& bits, std::uint8_t index) {
  return ((bits[index / 64U] >> (index % 64U)) & 1U) != 0;
}

}  // namespace

std::uint32_t rtde_runtime_state(ProgramState state) {
  switch (state) {
    case ProgramState::stopped: return 1;
    case ProgramState::running: return 2;
    case ProgramState::pausing: return 3;
    case ProgramState::paused: return 4;
  }
  return 1;
}

std::optional<RtdeOutputField> resolve_rtde_output(std::string_view name) {
  const std::optional<ur::RtdeType> type = ur::rtde_output_type(name);
  if (!type) return std::nullopt;
  RtdeOutputField field{RtdeSource::zero, 0, *type};
  for (const NamedSource& entry : kOutputSources) {
    if (entry.name == name) {
      field.source = entry.source;
      return field;
    }
  }
  if (const auto reg = parse_register_name(name)) {
    field.index = reg->index;
    switch (reg->kind) {
      case 'i': field.source = reg->input ? RtdeSource::input_int_register : RtdeSource::output_int_register; break;
      case 'd':
        field.source = reg->input ? RtdeSource::input_double_register : RtdeSource::output_double_register;
        break;
      default: field.source = reg->input ? RtdeSource::input_bit_register : RtdeSource::output_bit_register; break;
    }
  }
  return field;
}

void read_rtde_output(const RtdeOutputField& field, const ControllerState& s, const RtdeRegisters& r,
                      ur::RtdeValue& out) {
  out = {};
  switch (field.source) {
    case RtdeSource::zero: break;
    case RtdeSource::timestamp: put(out, s.time_s); break;
    case RtdeSource::target_q: put6(out, s.target.q_rad); break;
    case RtdeSource::target_qd: put6(out, s.target.qd_radps); break;
    case RtdeSource::target_qdd: put6(out, s.target.qdd_radps2); break;
    case RtdeSource::target_current: put6(out, s.current_target_A); break;
    case RtdeSource::target_moment: put6(out, s.moment_target_Nm); break;
    case RtdeSource::actual_q: put6(out, s.actual.q_rad); break;
    case RtdeSource::actual_qd: put6(out, s.actual.qd_radps); break;
    case RtdeSource::actual_current: put6(out, s.current_actual_A); break;
    case RtdeSource::joint_control_output: put6(out, s.current_control_A); break;
    case RtdeSource::actual_tcp_pose: put6(out, s.tcp_pose_actual); break;
    case RtdeSource::actual_tcp_speed: put6(out, s.tcp_speed_actual); break;
    case RtdeSource::actual_tcp_force: put6(out, s.tcp_force); break;
    case RtdeSource::target_tcp_pose: put6(out, s.tcp_pose_target); break;
    case RtdeSource::target_tcp_speed: put6(out, s.tcp_speed_target); break;
    case RtdeSource::digital_input_bits: put_integer(out, s.digital_inputs); break;
    case RtdeSource::digital_output_bits: put_integer(out, s.digital_outputs); break;
    case RtdeSource::joint_temperatures: put6(out, s.motor_temperature_C); break;
    case RtdeSource::robot_mode: put_integer(out, signed_bits(static_cast<std::int32_t>(s.robot_mode))); break;
    case RtdeSource::joint_mode:
      for (std::size_t i = 0; i < 6; ++i) out.integer[i] = signed_bits(static_cast<std::int32_t>(s.joint_modes[i]));
      break;
    case RtdeSource::safety_mode: put_integer(out, static_cast<std::uint64_t>(s.safety_mode)); break;
    case RtdeSource::safety_status: put_integer(out, static_cast<std::uint64_t>(s.safety_status)); break;
    case RtdeSource::tool_accelerometer: put3(out, s.tool_accelerometer_mps2); break;
    case RtdeSource::speed_scaling: put(out, s.speed_scaling); break;
    case RtdeSource::target_speed_fraction: put(out, s.target_speed_fraction); break;
    case RtdeSource::momentum: put(out, s.linear_momentum_norm); break;
    case RtdeSource::main_voltage: put(out, s.main_voltage_V); break;
    case RtdeSource::robot_voltage: put(out, s.robot_voltage_V); break;
    case RtdeSource::robot_current: put(out, s.robot_current_A); break;
    case RtdeSource::joint_voltage: put6(out, s.joint_voltage_V); break;
    case RtdeSource::runtime_state: put_integer(out, rtde_runtime_state(s.program_state)); break;
    case RtdeSource::elbow_position: put3(out, s.elbow_position_m); break;
    case RtdeSource::elbow_velocity: put3(out, s.elbow_velocity_mps); break;
    case RtdeSource::robot_status_bits: {
      // Bit 0 power on, bit 1 program running.
      const bool powered = s.robot_mode == RobotMode::idle || s.robot_mode == RobotMode::running ||
                           s.robot_mode == RobotMode::power_on;
      put_integer(out, (powered ? 1U : 0U) | (s.program_running ? 2U : 0U));
      break;
    }
    case RtdeSource::safety_status_bits: {
      // Bit 0 normal, 1 reduced, 2 protective stop, 3 recovery, 4 safeguard stop, 5 system
      // e-stop, 6 robot e-stop, 7 e-stop (either), 8 violation, 9 fault.
      const int mode = static_cast<int>(s.safety_mode);
      std::uint64_t bits = mode >= 1 && mode <= 9 ? (std::uint64_t{1} << (mode < 8 ? mode - 1 : mode)) : 0U;
      if (s.safety_mode == SafetyMode::system_emergency_stop || s.safety_mode == SafetyMode::robot_emergency_stop) {
        bits |= 1U << 7U;
      }
      put_integer(out, bits);
      break;
    }
    case RtdeSource::tool_mode: put_integer(out, 253); break;
    case RtdeSource::input_int_register: put_integer(out, signed_bits(r.input_int[field.index])); break;
    case RtdeSource::input_double_register: put(out, r.input_double[field.index]); break;
    case RtdeSource::input_bit_register: put_integer(out, bit_of(r.input_bits, field.index) ? 1 : 0); break;
    case RtdeSource::input_bits_0_31: put_integer(out, r.input_bits[0] & 0xFFFFFFFFU); break;
    case RtdeSource::input_bits_32_63: put_integer(out, r.input_bits[0] >> 32U); break;
    case RtdeSource::output_int_register: put_integer(out, signed_bits(r.output_int[field.index])); break;
    case RtdeSource::output_double_register: put(out, r.output_double[field.index]); break;
    case RtdeSource::output_bit_register: put_integer(out, bit_of(r.output_bits, field.index) ? 1 : 0); break;
    case RtdeSource::output_bits_0_31: put_integer(out, r.output_bits[0] & 0xFFFFFFFFU); break;
    case RtdeSource::output_bits_32_63: put_integer(out, r.output_bits[0] >> 32U); break;
  }
}

std::optional<RtdeInputField> resolve_rtde_input(std::string_view name) {
  const std::optional<ur::RtdeType> type = ur::rtde_input_type(name);
  if (!type) return std::nullopt;
  RtdeInputField field{RtdeInputField::Target::ignored, 0, *type};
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

void write_rtde_input(const RtdeInputField& field, const ur::RtdeValue& value, RtdeRegisters& r) {
  using Target = RtdeInputField::Target;
  switch (field.target) {
    case Target::ignored: break;
    case Target::int_register:
      if (field.index < r.input_int.size()) r.input_int[field.index] = value.as_int32();
      break;
    case Target::double_register:
      if (field.index < r.input_double.size()) r.input_double[field.index] = value.as_double();
      break;
    case Target::bit_register: {
      const std::uint64_t mask = std::uint64_t{1} << (field.index % 64U);
      std::uint64_t& word = r.input_bits[(field.index / 64U) % 2U];
      word = value.as_bool() ? (word | mask) : (word & ~mask);
      break;
    }
    case Target::bits_0_31:
      r.input_bits[0] = (r.input_bits[0] & 0xFFFFFFFF00000000ULL) | value.as_uint32();
      break;
    case Target::bits_32_63:
      r.input_bits[0] = (r.input_bits[0] & 0xFFFFFFFFULL) | (std::uint64_t{value.as_uint32()} << 32U);
      break;
  }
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
      case ur::RtdeMessageType::setup_outputs: return setup_outputs(packet);
      case ur::RtdeMessageType::setup_inputs: return setup_inputs(packet);
      case ur::RtdeMessageType::start:
      case ur::RtdeMessageType::pause: {
        if (const ur::Status s = ur::decode_empty_request(packet, header->type); !s.ok()) {
          return refuse(s.error().what);
        }
        started_ = header->type == ur::RtdeMessageType::start;
        return reply(ur::encode_accepted_reply(header->type, true, buffer_));
      }
      case ur::RtdeMessageType::data_package: return apply_inputs(packet);
    }
  }

  void setup_outputs(ur::Bytes packet) {
    const auto request = ur::decode_setup_outputs(packet, protocol_);
    if (!request.ok()) return refuse(request.error().what);
    if (started_) return reply_setup(ur::RtdeMessageType::setup_outputs, 0, "", "setup while started");
    const std::uint8_t recipe_id = protocol_ == ur::kRtdeProtocolV1 ? 1 : next_recipe_id();
    std::array<char, 4096> types{};
    const auto answer = ur::answer_setup(request->names, false, recipe_id, types);
    if (!answer) return reply_setup(ur::RtdeMessageType::setup_outputs, 0, "", "recipe too long");
    const std::string_view types_text{types.data(), answer->text_length};
    if (answer->all_found && recipe_id != 0) {
      // Protocol 1 has one output recipe (its packages carry no id): a new setup replaces it.
      const std::size_t slot = protocol_ == ur::kRtdeProtocolV1 ? 0 : output_count_;
      if (slot < kMaxOutputRecipes) {
        OutputRecipe& out = outputs_[slot];
        out.recipe = answer->recipe;
        ur::for_each_csv_item(request->names, [&](std::size_t i, std::string_view name) {
          if (i < out.fields.size()) out.fields[i] = resolve_rtde_output(name).value_or(RtdeOutputField{});
        });
        out.every_cycles = every_cycles(protocol_ == ur::kRtdeProtocolV1 ? 0.0 : request->frequency_hz);
        output_count_ = std::max(output_count_, slot + 1);
      }
    }
    reply_setup(ur::RtdeMessageType::setup_outputs, recipe_id, types_text, nullptr);
  }

  void setup_inputs(ur::Bytes packet) {
    const auto names = ur::decode_setup_inputs(packet);
    if (!names.ok()) return refuse(names.error().what);
    if (started_) return reply_setup(ur::RtdeMessageType::setup_inputs, 0, "", "setup while started");
    const std::uint8_t recipe_id = next_recipe_id();
    std::array<char, 4096> types{};
    // answer_setup asks through a plain function pointer; the I/O thread is the only caller.
    claims_for_check_ = &core_.rtde_input_claims();
    checking_session_ = id();
    const auto answer = ur::answer_setup(*names, true, recipe_id, types, &in_use_by_other);
    if (!answer) return reply_setup(ur::RtdeMessageType::setup_inputs, 0, "", "recipe too long");
    const std::string_view types_text{types.data(), answer->text_length};
    if (answer->all_found && input_count_ < kMaxInputRecipes && recipe_id != 0) {
      InputRecipe& in = inputs_[input_count_++];
      in.recipe = answer->recipe;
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
    InboxItem item{};
    item.kind = InboxItem::Kind::register_writes;
    item.port = ServerPort::rtde;
    item.connection = id();
    item.writes.reserve(data_.count);
    for (std::size_t i = 0; i < data_.count; ++i) item.writes.push_back({in->fields[i], data_.values[i]});
    (void)core_.to_cycle(std::move(item));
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

  std::uint8_t next_recipe_id() { return next_recipe_id_ == 255 ? 0 : ++next_recipe_id_; }

  static inline thread_local const std::unordered_map<std::string, std::uint64_t>* claims_for_check_ = nullptr;
  static inline thread_local std::uint64_t checking_session_ = 0;
  static bool in_use_by_other(std::string_view name) {
    if (claims_for_check_ == nullptr) return false;
    const auto found = claims_for_check_->find(std::string(name));
    return found != claims_for_check_->end() && found->second != checking_session_;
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
  std::uint8_t next_recipe_id_{0};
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
