#include "urteleop/ur/rtde.hpp"

#include <algorithm>
#include <charconv>
#include <cstring>
#include <utility>

namespace urteleop::ur {
namespace {

struct TypeInfo {
  RtdeType type;
  std::string_view name;
  std::size_t element_size;
  std::size_t count;
};

constexpr std::array<TypeInfo, 10> kTypes{{
    {RtdeType::boolean, "BOOL", 1, 1},
    {RtdeType::uint8, "UINT8", 1, 1},
    {RtdeType::uint32, "UINT32", 4, 1},
    {RtdeType::uint64, "UINT64", 8, 1},
    {RtdeType::int32, "INT32", 4, 1},
    {RtdeType::double_, "DOUBLE", 8, 1},
    {RtdeType::vector3d, "VECTOR3D", 8, 3},
    {RtdeType::vector6d, "VECTOR6D", 8, 6},
    {RtdeType::vector6int32, "VECTOR6INT32", 4, 6},
    {RtdeType::vector6uint32, "VECTOR6UINT32", 4, 6},
}};

const TypeInfo& info(RtdeType type) { return kTypes[static_cast<std::size_t>(type)]; }

// Bytes on the wire per type, precomputed: payload_size() runs on every data package.
constexpr std::array<std::size_t, kTypes.size()> kWireSizes = [] {
  std::array<std::size_t, kTypes.size()> sizes{};
  for (std::size_t i = 0; i < kTypes.size(); ++i) {
    sizes[i] = kTypes[i].element_size * kTypes[i].count;
  }
  return sizes;
}();

enum class Direction : std::uint8_t { out = 1, in = 2, both = 3 };

struct Variable {
  std::string_view name;
  RtdeType type;
  Direction direction;
};

// The controller's variables (RTDE guide, CB3 3.x and e-Series 5.x). Registers are matched by
// pattern in register_type() rather than listed one by one.
constexpr Variable kVariables[] = {
    {"timestamp", RtdeType::double_, Direction::out},
    {"target_q", RtdeType::vector6d, Direction::out},
    {"target_qd", RtdeType::vector6d, Direction::out},
    {"target_qdd", RtdeType::vector6d, Direction::out},
    {"target_current", RtdeType::vector6d, Direction::out},
    {"target_moment", RtdeType::vector6d, Direction::out},
    {"actual_q", RtdeType::vector6d, Direction::out},
    {"actual_qd", RtdeType::vector6d, Direction::out},
    {"actual_current", RtdeType::vector6d, Direction::out},
    {"joint_control_output", RtdeType::vector6d, Direction::out},
    {"actual_TCP_pose", RtdeType::vector6d, Direction::out},
    {"actual_TCP_speed", RtdeType::vector6d, Direction::out},
    {"actual_TCP_force", RtdeType::vector6d, Direction::out},
    {"target_TCP_pose", RtdeType::vector6d, Direction::out},
    {"target_TCP_speed", RtdeType::vector6d, Direction::out},
    {"actual_digital_input_bits", RtdeType::uint64, Direction::out},
    {"joint_temperatures", RtdeType::vector6d, Direction::out},
    {"actual_execution_time", RtdeType::double_, Direction::out},
    {"robot_mode", RtdeType::int32, Direction::out},
    {"joint_mode", RtdeType::vector6int32, Direction::out},
    {"safety_mode", RtdeType::int32, Direction::out},
    {"safety_status", RtdeType::int32, Direction::out},
    {"actual_tool_accelerometer", RtdeType::vector3d, Direction::out},
    {"speed_scaling", RtdeType::double_, Direction::out},
    {"target_speed_fraction", RtdeType::double_, Direction::out},
    {"actual_momentum", RtdeType::double_, Direction::out},
    {"actual_main_voltage", RtdeType::double_, Direction::out},
    {"actual_robot_voltage", RtdeType::double_, Direction::out},
    {"actual_robot_current", RtdeType::double_, Direction::out},
    {"actual_joint_voltage", RtdeType::vector6d, Direction::out},
    {"actual_digital_output_bits", RtdeType::uint64, Direction::out},
    {"runtime_state", RtdeType::uint32, Direction::out},
    {"elbow_position", RtdeType::vector3d, Direction::out},
    {"elbow_velocity", RtdeType::vector3d, Direction::out},
    {"robot_status_bits", RtdeType::uint32, Direction::out},
    {"safety_status_bits", RtdeType::uint32, Direction::out},
    {"analog_io_types", RtdeType::uint32, Direction::out},
    {"standard_analog_input0", RtdeType::double_, Direction::out},
    {"standard_analog_input1", RtdeType::double_, Direction::out},
    {"standard_analog_output0", RtdeType::double_, Direction::out},
    {"standard_analog_output1", RtdeType::double_, Direction::out},
    {"io_current", RtdeType::double_, Direction::out},
    {"euromap67_input_bits", RtdeType::uint32, Direction::out},
    {"euromap67_output_bits", RtdeType::uint32, Direction::out},
    {"euromap67_24V_voltage", RtdeType::double_, Direction::out},
    {"euromap67_24V_current", RtdeType::double_, Direction::out},
    {"tool_mode", RtdeType::uint32, Direction::out},
    {"tool_analog_input_types", RtdeType::uint32, Direction::out},
    {"tool_analog_input0", RtdeType::double_, Direction::out},
    {"tool_analog_input1", RtdeType::double_, Direction::out},
    {"tool_output_voltage", RtdeType::int32, Direction::out},
    {"tool_output_current", RtdeType::double_, Direction::out},
    {"tool_temperature", RtdeType::double_, Direction::out},
    {"tcp_force_scalar", RtdeType::double_, Direction::out},
    {"payload", RtdeType::double_, Direction::out},
    {"payload_cog", RtdeType::vector3d, Direction::out},
    {"payload_inertia", RtdeType::vector6d, Direction::out},
    {"script_control_line", RtdeType::uint32, Direction::out},
    {"ft_raw_wrench", RtdeType::vector6d, Direction::out},
    {"joint_position_deviation_ratio", RtdeType::double_, Direction::out},
    {"collision_detection_ratio", RtdeType::double_, Direction::out},
    // Later outputs (the Client Library's exhaustive recipe names them; types from its tables).
    {"actual_current_window", RtdeType::vector6d, Direction::out},
    {"actual_current_as_torque", RtdeType::vector6d, Direction::out},
    {"tcp_offset", RtdeType::vector6d, Direction::out},
    {"actual_TCP_acceleration", RtdeType::vector6d, Direction::out},
    {"target_TCP_acceleration", RtdeType::vector6d, Direction::out},
    {"actual_configurable_digital_input_bits", RtdeType::uint64, Direction::out},
    {"actual_configurable_digital_output_bits", RtdeType::uint64, Direction::out},
    {"target_execution_time", RtdeType::double_, Direction::out},
    {"actual_robot_energy_consumed", RtdeType::double_, Direction::out},
    {"actual_robot_braking_energy_dissipated", RtdeType::double_, Direction::out},
    {"encoder0_raw", RtdeType::int32, Direction::out},
    {"encoder1_raw", RtdeType::int32, Direction::out},
    {"tool_output_mode", RtdeType::uint8, Direction::out},
    {"tool_digital_output0_mode", RtdeType::uint8, Direction::out},
    {"tool_digital_output1_mode", RtdeType::uint8, Direction::out},
    {"wrench_calc_from_currents", RtdeType::vector6d, Direction::out},
    {"time_scale_source", RtdeType::int32, Direction::out},
    {"target_gravity", RtdeType::vector3d, Direction::out},
    {"target_base_acceleration", RtdeType::vector6d, Direction::out},
    {"control_step", RtdeType::uint64, Direction::out},
    {"target_base_wrench", RtdeType::vector6d, Direction::out},
    {"output_bit_registers0_to_31", RtdeType::uint32, Direction::out},
    {"output_bit_registers32_to_63", RtdeType::uint32, Direction::out},
    {"input_bit_registers0_to_31", RtdeType::uint32, Direction::both},
    {"input_bit_registers32_to_63", RtdeType::uint32, Direction::both},
    {"speed_slider_mask", RtdeType::uint32, Direction::in},
    {"speed_slider_fraction", RtdeType::double_, Direction::in},
    {"standard_digital_output_mask", RtdeType::uint8, Direction::in},
    {"standard_digital_output", RtdeType::uint8, Direction::in},
    {"configurable_digital_output_mask", RtdeType::uint8, Direction::in},
    {"configurable_digital_output", RtdeType::uint8, Direction::in},
    {"tool_digital_output_mask", RtdeType::uint8, Direction::in},
    {"tool_digital_output", RtdeType::uint8, Direction::in},
    {"standard_analog_output_mask", RtdeType::uint8, Direction::in},
    {"standard_analog_output_type", RtdeType::uint8, Direction::in},
    {"standard_analog_output_0", RtdeType::double_, Direction::in},
    {"standard_analog_output_1", RtdeType::double_, Direction::in},
    {"external_force_torque", RtdeType::vector6d, Direction::in},
};

// {input,output}_{bit,int,double}_register_N; input registers can also be read as outputs.
std::optional<RtdeType> register_type(std::string_view name, bool as_output) {
  bool input = false;
  if (name.starts_with("input_")) {
    input = true;
    name.remove_prefix(6);
  } else if (name.starts_with("output_")) {
    name.remove_prefix(7);
  } else {
    return std::nullopt;
  }
  if (!input && !as_output) return std::nullopt;  // output registers cannot be written
  struct Kind {
    std::string_view prefix;
    RtdeType type;
    unsigned first;
    unsigned last;
  };
  constexpr std::array<Kind, 3> kKinds{{{"bit_register_", RtdeType::boolean, 64, 127},
                                        {"int_register_", RtdeType::int32, 0, 47},
                                        {"double_register_", RtdeType::double_, 0, 47}}};
  for (const Kind& kind : kKinds) {
    if (!name.starts_with(kind.prefix)) continue;
    const std::string_view digits = name.substr(kind.prefix.size());
    if (digits.empty() || digits.size() > 3 || (digits.size() > 1 && digits[0] == '0')) {
      return std::nullopt;
    }
    unsigned n = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), n);
    if (ec != std::errc{} || end != digits.data() + digits.size()) return std::nullopt;
    if (n < kind.first || n > kind.last) return std::nullopt;
    return kind.type;
  }
  return std::nullopt;
}

std::optional<RtdeType> variable_type(std::string_view name, Direction direction) {
  for (const Variable& v : kVariables) {
    if (v.name == name) {
      if ((static_cast<unsigned>(v.direction) & static_cast<unsigned>(direction)) == 0) return std::nullopt;
      return v.type;
    }
  }
  return register_type(name, direction == Direction::out);
}

// Writes header + payload via `body(w)`, then patches the size.
template <typename Body>
Result<std::size_t> encode_message(RtdeMessageType type, MutableBytes out, Body&& body) {
  ByteWriter w{out};
  w.write(std::uint16_t{0});
  w.write(type);
  body(w);
  if (!w.ok()) return w.error();
  if (w.size() > kMaxRtdePacket) return WireError{"RTDE message longer than 65535 bytes", 0};
  w.patch(0, static_cast<std::uint16_t>(w.size()));
  return w.size();
}

// decode_rtde_header without the Result: inlined into every decoder (a data package is small,
// so the header is a good part of its cost). Size checks only: h.type is the packet's byte.
[[gnu::always_inline]] inline Status read_sized_header(Bytes packet, RtdeHeader& h) {
  ByteReader r{packet};
  h.size = r.read<std::uint16_t>();
  const auto type = r.read<std::uint8_t>();
  if (!r.ok()) return r.status();
  if (h.size < kRtdeHeaderSize) return WireError{"RTDE size below 3", 0};
  if (h.size > packet.size()) return WireError{"RTDE packet truncated (size field past the end)", 0};
  if (h.size < packet.size()) return WireError{"RTDE size field shorter than the packet", 0};
  h.type = static_cast<RtdeMessageType>(type);
  return {};
}

// Whether `type` is one of the message types this codec knows.
bool known_message_type(RtdeMessageType type) {
  switch (type) {
    case RtdeMessageType::request_protocol_version:
    case RtdeMessageType::get_urcontrol_version:
    case RtdeMessageType::text_message:
    case RtdeMessageType::data_package:
    case RtdeMessageType::setup_outputs:
    case RtdeMessageType::setup_inputs:
    case RtdeMessageType::start:
    case RtdeMessageType::pause:
      return true;
  }
  return false;
}

[[gnu::always_inline]] inline Status read_header(Bytes packet, RtdeHeader& h) {
  if (Status s = read_sized_header(packet, h); !s) return s;
  if (!known_message_type(h.type)) return WireError{"unknown RTDE message type", 2};
  return {};
}

// Header check against an expected type; the reader is positioned at the payload.
[[gnu::always_inline]] inline Status expect(Bytes packet, RtdeMessageType type, ByteReader& payload) {
  RtdeHeader header;
  if (Status s = read_sized_header(packet, header); !s) return s;
  // The expected type is a known one, so only a mismatch needs the known-type check.
  if (header.type != type) {
    return WireError{known_message_type(header.type) ? "unexpected RTDE message type" : "unknown RTDE message type", 2};
  }
  payload = ByteReader{packet.subspan(kRtdeHeaderSize), kRtdeHeaderSize};
  return {};
}

Status expect_end(const ByteReader& r, std::string_view what) {
  if (!r.ok()) return r.status();
  if (!r.at_end()) return WireError{what, r.offset()};
  return {};
}

}  // namespace

std::string_view to_string(RtdeMessageType type) {
  switch (type) {
    case RtdeMessageType::request_protocol_version:
      return "REQUEST_PROTOCOL_VERSION";
    case RtdeMessageType::get_urcontrol_version:
      return "GET_URCONTROL_VERSION";
    case RtdeMessageType::text_message:
      return "TEXT_MESSAGE";
    case RtdeMessageType::data_package:
      return "DATA_PACKAGE";
    case RtdeMessageType::setup_outputs:
      return "CONTROL_PACKAGE_SETUP_OUTPUTS";
    case RtdeMessageType::setup_inputs:
      return "CONTROL_PACKAGE_SETUP_INPUTS";
    case RtdeMessageType::start:
      return "CONTROL_PACKAGE_START";
    case RtdeMessageType::pause:
      return "CONTROL_PACKAGE_PAUSE";
  }
  return "UNKNOWN";
}

std::string_view to_string(RtdeType type) { return info(type).name; }

std::optional<RtdeType> parse_rtde_type(std::string_view name) {
  for (const TypeInfo& t : kTypes) {
    if (t.name == name) return t.type;
  }
  return std::nullopt;
}

std::size_t wire_size(RtdeType type) { return kWireSizes[static_cast<std::size_t>(type)]; }
std::size_t element_count(RtdeType type) { return info(type).count; }

std::optional<RtdeType> rtde_output_type(std::string_view name) { return variable_type(name, Direction::out); }
std::optional<RtdeType> rtde_input_type(std::string_view name) { return variable_type(name, Direction::in); }

Result<RtdeHeader> decode_rtde_header(Bytes packet, Bytes* payload) {
  RtdeHeader h;
  if (Status s = read_header(packet, h); !s) return s.error();
  if (payload != nullptr) *payload = packet.subspan(kRtdeHeaderSize);
  return h;
}

// ---- recipes -----------------------------------------------------------------------------

bool RtdeRecipe::add(RtdeType type) {
  if (count >= kMaxVariables) return false;
  types[count++] = type;
  return true;
}

std::size_t RtdeRecipe::payload_size() const {
  std::size_t n = 0;
  for (std::size_t i = 0; i < count; ++i) n += kWireSizes[static_cast<std::size_t>(types[i])];
  return n;
}

Result<RtdeRecipe> recipe_from_types(std::uint8_t id, std::string_view types_csv) {
  RtdeRecipe recipe;
  recipe.id = id;
  WireError error{};
  bool failed = false;
  for_each_csv_item(types_csv, [&](std::size_t index, std::string_view item) {
    if (failed) return;
    const auto type = parse_rtde_type(item);
    if (!type) {
      failed = true;
      error = {item == "NOT_FOUND" ? "variable NOT_FOUND"
               : item == "IN_USE"  ? "variable IN_USE"
                                   : "unknown RTDE type",
               index};
      return;
    }
    if (!recipe.add(*type)) {
      failed = true;
      error = {"more variables than a recipe holds", index};
    }
  });
  if (failed) return error;
  return recipe;
}

std::optional<SetupAnswer> answer_setup(std::string_view names_csv, SetupLookup lookup, const void* context,
                                        std::uint8_t id, std::span<char> out) {
  SetupAnswer answer;
  answer.recipe.id = id;
  std::size_t n = 0;
  bool fits = true;
  for_each_csv_item(names_csv, [&](std::size_t index, std::string_view name) {
    const SetupVerdict verdict = lookup(context, name);
    std::string_view text = verdict.type ? to_string(*verdict.type) : std::string_view{"NOT_FOUND"};
    if (verdict.type && verdict.in_use) text = "IN_USE";
    if (!verdict.type || verdict.in_use) {
      answer.all_found = false;
    } else if (!answer.recipe.add(*verdict.type)) {
      fits = false;
    }
    const std::size_t need = text.size() + (index > 0 ? 1 : 0);
    if (n + need > out.size()) {
      fits = false;
      return;
    }
    if (index > 0) out[n++] = ',';
    std::memcpy(out.data() + n, text.data(), text.size());
    n += text.size();
  });
  if (!fits) return std::nullopt;
  answer.text_length = n;
  return answer;
}

std::optional<SetupAnswer> answer_setup(std::string_view names_csv, bool inputs, std::uint8_t id, std::span<char> out,
                                        bool (*in_use)(std::string_view name)) {
  struct Context {
    bool inputs;
    bool (*in_use)(std::string_view);
  };
  const Context context{inputs, in_use};
  const SetupLookup lookup = [](const void* c, std::string_view name) {
    const auto& ctx = *static_cast<const Context*>(c);
    SetupVerdict verdict{ctx.inputs ? rtde_input_type(name) : rtde_output_type(name), false};
    verdict.in_use = verdict.type && ctx.inputs && ctx.in_use != nullptr && ctx.in_use(name);
    return verdict;
  };
  return answer_setup(names_csv, lookup, &context, id, out);
}

// ---- data packages -----------------------------------------------------------------------

namespace {
// N big-endian values of type Wire at p into out[0..N), converted to the storage type, unrolled.
template <typename Wire, std::size_t N, typename Out>
[[gnu::always_inline]] inline void load_values(const std::uint8_t* p, std::array<Out, 6>& out) {
  [&]<std::size_t... K>(std::index_sequence<K...>) {
    ((out[K] = static_cast<Out>(detail::load_big_endian<Wire>(p + K * sizeof(Wire)))), ...);
  }
  (std::make_index_sequence<N>{});
}

// `n` consecutive variables of one wire type (N elements of Wire each) into v[0..n), the
// elements into the RtdeValue array `field` names: one tight loop per run, no dispatch inside.
template <typename Wire, std::size_t N, auto Field>
[[gnu::always_inline]] inline void load_run(const std::uint8_t* p, RtdeValue* v, std::size_t n) {
  // n >= 1: a run holds at least one variable.
  do {
    load_values<Wire, N>(p, v->*Field);
    p += N * sizeof(Wire);
    ++v;
  } while (--n != 0);
}
}  // namespace

RtdeDecodePlan make_decode_plan(const RtdeRecipe& recipe) {
  RtdeDecodePlan plan;
  plan.recipe_id = recipe.id;
  plan.count = recipe.count;
  std::size_t offset = 0;
  for (std::size_t i = 0; i < recipe.count; ++i) {
    plan.steps[i] = {static_cast<std::uint16_t>(offset), recipe.types[i]};
    if (plan.run_count > 0 && plan.runs[plan.run_count - 1].type == recipe.types[i]) {
      ++plan.runs[plan.run_count - 1].count;
    } else {
      plan.runs[plan.run_count++] = {static_cast<std::uint16_t>(offset), static_cast<std::uint16_t>(i), 1,
                                     recipe.types[i]};
    }
    offset += kWireSizes[static_cast<std::size_t>(recipe.types[i])];  // 128 × 48 bytes at most
  }
  plan.payload_size = offset;
  return plan;
}

namespace {
// The one decoding loop: `run_at(j)` gives run j (a plan's, or a one-variable run made on the
// way from a recipe), in payload order.
template <typename RunAt>
[[gnu::always_inline]] inline Status decode_runs(Bytes packet, std::uint8_t recipe_id, std::size_t payload_size,
                                                 std::size_t count, std::size_t run_count, RunAt&& run_at,
                                                 std::uint16_t protocol, RtdeDataPackage& out) {
  ByteReader r{Bytes{}};
  if (Status s = expect(packet, RtdeMessageType::data_package, r); !s) return s;
  out.count = 0;
  if (protocol >= kRtdeProtocolV2) {
    out.recipe_id = r.read<std::uint8_t>();
    if (!r.ok()) return r.status();
    if (out.recipe_id != recipe_id) return WireError{"data package for another recipe", kRtdeHeaderSize};
  } else {
    out.recipe_id = recipe_id;
  }
  const std::size_t start = r.offset();
  if (r.remaining() != payload_size) {
    return WireError{
        r.remaining() < payload_size ? "data package shorter than its recipe" : "data package longer than its recipe",
        start};
  }
  // The size matched, so every run's bytes are there: no check per value.
  const std::uint8_t* payload = packet.data() + start;
  constexpr auto kReal = &RtdeValue::real;
  constexpr auto kInteger = &RtdeValue::integer;
  for (std::size_t j = 0; j < run_count; ++j) {
    const RtdeDecodePlan::Run run = run_at(j);
    const std::uint8_t* p = payload + run.offset;
    RtdeValue* v = out.values.data() + run.first;
    const std::size_t n = run.count;
    switch (run.type) {
      case RtdeType::double_:
        load_run<double, 1, kReal>(p, v, n);
        break;
      case RtdeType::vector3d:
        load_run<double, 3, kReal>(p, v, n);
        break;
      case RtdeType::vector6d:
        load_run<double, 6, kReal>(p, v, n);
        break;
      case RtdeType::boolean:
        for (std::size_t k = 0; k < n; ++k) {
          if (p[k] > 1) return WireError{"BOOL value other than 0 or 1", start + run.offset + k};
          v[k].integer[0] = p[k];
        }
        break;
      case RtdeType::uint8:
        load_run<std::uint8_t, 1, kInteger>(p, v, n);
        break;
      case RtdeType::uint32:
        load_run<std::uint32_t, 1, kInteger>(p, v, n);
        break;
      case RtdeType::vector6uint32:
        load_run<std::uint32_t, 6, kInteger>(p, v, n);
        break;
      case RtdeType::uint64:
        load_run<std::uint64_t, 1, kInteger>(p, v, n);
        break;
      // Converting int32 to uint64 sign-extends (INT32 values are kept sign-extended).
      case RtdeType::int32:
        load_run<std::int32_t, 1, kInteger>(p, v, n);
        break;
      case RtdeType::vector6int32:
        load_run<std::int32_t, 6, kInteger>(p, v, n);
        break;
      default:
        __builtin_unreachable();  // plans and recipes hold only RtdeType values
    }
  }
  out.count = count;
  return {};
}
}  // namespace

Status decode_data_package(Bytes packet, const RtdeDecodePlan& plan, std::uint16_t protocol, RtdeDataPackage& out) {
  return decode_runs(
      packet, plan.recipe_id, plan.payload_size, plan.count, plan.run_count,
      [&](std::size_t j) { return plan.runs[j]; }, protocol, out);
}

Status decode_data_package(Bytes packet, const RtdeRecipe& recipe, std::uint16_t protocol, RtdeDataPackage& out) {
  // One-variable runs made on the way (sizes summed again per package: the convenience path).
  std::size_t offset = 0;
  const auto run_at = [&](std::size_t i) {
    const RtdeDecodePlan::Run run{static_cast<std::uint16_t>(offset), static_cast<std::uint16_t>(i), 1,
                                  recipe.types[i]};
    offset += kWireSizes[static_cast<std::size_t>(recipe.types[i])];
    return run;
  };
  return decode_runs(packet, recipe.id, recipe.payload_size(), recipe.count, recipe.count, run_at, protocol, out);
}

Result<std::size_t> encode_data_package(const RtdeRecipe& recipe, const RtdeDataPackage& data, std::uint16_t protocol,
                                        MutableBytes out) {
  if (data.count != recipe.count) return WireError{"value count differs from the recipe", 0};
  return encode_message(RtdeMessageType::data_package, out, [&](ByteWriter& w) {
    if (protocol >= kRtdeProtocolV2) w.write(recipe.id);
    for (std::size_t i = 0; i < recipe.count; ++i) {
      const RtdeValue& v = data.values[i];
      const RtdeType type = recipe.types[i];
      for (std::size_t k = 0; k < element_count(type); ++k) {
        switch (type) {
          case RtdeType::double_:
          case RtdeType::vector3d:
          case RtdeType::vector6d:
            w.write(v.real[k]);
            break;
          case RtdeType::boolean:
            w.write(static_cast<std::uint8_t>(v.integer[k] != 0 ? 1 : 0));
            break;
          case RtdeType::uint8:
            w.write(static_cast<std::uint8_t>(v.integer[k]));
            break;
          case RtdeType::uint32:
          case RtdeType::vector6uint32:
            w.write(static_cast<std::uint32_t>(v.integer[k]));
            break;
          case RtdeType::uint64:
            w.write(v.integer[k]);
            break;
          case RtdeType::int32:
          case RtdeType::vector6int32:
            w.write(static_cast<std::int32_t>(v.integer[k]));
            break;
        }
      }
    }
  });
}

// ---- requests ----------------------------------------------------------------------------

Result<std::size_t> encode_request_protocol_version(std::uint16_t version, MutableBytes out) {
  return encode_message(RtdeMessageType::request_protocol_version, out, [&](ByteWriter& w) { w.write(version); });
}

Result<std::uint16_t> decode_request_protocol_version(Bytes packet) {
  ByteReader r{Bytes{}};
  if (Status s = expect(packet, RtdeMessageType::request_protocol_version, r); !s) return s;
  const auto version = r.read<std::uint16_t>();
  if (Status s = expect_end(r, "protocol version request longer than 5 bytes"); !s) return s;
  return version;
}

Result<std::size_t> encode_empty_request(RtdeMessageType type, MutableBytes out) {
  return encode_message(type, out, [](ByteWriter&) {});
}

Result<std::size_t> encode_get_urcontrol_version(MutableBytes out) {
  return encode_empty_request(RtdeMessageType::get_urcontrol_version, out);
}

Status decode_empty_request(Bytes packet, RtdeMessageType type) {
  ByteReader r{Bytes{}};
  if (Status s = expect(packet, type, r); !s) return s;
  return expect_end(r, "request carries an unexpected payload");
}

Result<std::size_t> encode_setup_outputs(const RtdeSetupOutputsRequest& request, std::uint16_t protocol,
                                         MutableBytes out) {
  return encode_message(RtdeMessageType::setup_outputs, out, [&](ByteWriter& w) {
    if (protocol >= kRtdeProtocolV2) w.write(request.frequency_hz);
    w.write_text(request.names);
  });
}

Result<RtdeSetupOutputsRequest> decode_setup_outputs(Bytes packet, std::uint16_t protocol) {
  ByteReader r{Bytes{}};
  if (Status s = expect(packet, RtdeMessageType::setup_outputs, r); !s) return s;
  RtdeSetupOutputsRequest request;
  if (protocol >= kRtdeProtocolV2) {
    const std::size_t at = r.offset();
    request.frequency_hz = r.read<double>();
    if (r.ok() && !(request.frequency_hz > 0 && request.frequency_hz <= 1000)) {
      return WireError{"setup outputs frequency not within (0, 1000] Hz", at};
    }
  }
  request.names = r.take_text(r.remaining());
  if (!r.ok()) return r.error();
  return request;
}

Result<std::size_t> encode_setup_inputs(std::string_view names, MutableBytes out) {
  return encode_message(RtdeMessageType::setup_inputs, out, [&](ByteWriter& w) { w.write_text(names); });
}

Result<std::string_view> decode_setup_inputs(Bytes packet) {
  ByteReader r{Bytes{}};
  if (Status s = expect(packet, RtdeMessageType::setup_inputs, r); !s) return s;
  return r.take_text(r.remaining());
}

// ---- replies -----------------------------------------------------------------------------

Result<std::size_t> encode_accepted_reply(RtdeMessageType type, bool accepted, MutableBytes out) {
  return encode_message(type, out, [&](ByteWriter& w) { w.write(static_cast<std::uint8_t>(accepted ? 1 : 0)); });
}

Result<bool> decode_accepted_reply(Bytes packet, RtdeMessageType type) {
  ByteReader r{Bytes{}};
  if (Status s = expect(packet, type, r); !s) return s;
  const auto accepted = r.read<std::uint8_t>();
  if (Status s = expect_end(r, "reply longer than 4 bytes"); !s) return s;
  return accepted != 0;
}

Result<std::size_t> encode_urcontrol_version_reply(const UrControlVersion& v, MutableBytes out) {
  return encode_message(RtdeMessageType::get_urcontrol_version, out, [&](ByteWriter& w) {
    w.write(v.major);
    w.write(v.minor);
    w.write(v.bugfix);
    w.write(v.build);
  });
}

Result<UrControlVersion> decode_urcontrol_version_reply(Bytes packet) {
  ByteReader r{Bytes{}};
  if (Status s = expect(packet, RtdeMessageType::get_urcontrol_version, r); !s) return s;
  UrControlVersion v;
  v.major = r.read<std::uint32_t>();
  v.minor = r.read<std::uint32_t>();
  v.bugfix = r.read<std::uint32_t>();
  v.build = r.read<std::uint32_t>();
  if (Status s = expect_end(r, "version reply longer than 19 bytes"); !s) return s;
  return v;
}

Result<std::size_t> encode_setup_reply(RtdeMessageType type, const RtdeSetupReply& reply, std::uint16_t protocol,
                                       MutableBytes out) {
  if (type != RtdeMessageType::setup_outputs && type != RtdeMessageType::setup_inputs) {
    return WireError{"setup reply must be 'O' or 'I'", 2};
  }
  return encode_message(type, out, [&](ByteWriter& w) {
    if (type == RtdeMessageType::setup_inputs || protocol >= kRtdeProtocolV2) w.write(reply.recipe_id);
    w.write_text(reply.types);
  });
}

Result<RtdeSetupReply> decode_setup_reply(Bytes packet, RtdeMessageType type, std::uint16_t protocol) {
  ByteReader r{Bytes{}};
  if (Status s = expect(packet, type, r); !s) return s;
  if (type != RtdeMessageType::setup_outputs && type != RtdeMessageType::setup_inputs) {
    return WireError{"setup reply must be 'O' or 'I'", 2};
  }
  RtdeSetupReply reply;
  if (type == RtdeMessageType::setup_inputs || protocol >= kRtdeProtocolV2) {
    reply.recipe_id = r.read<std::uint8_t>();
  }
  reply.types = r.take_text(r.remaining());
  if (!r.ok()) return r.error();
  return reply;
}

// ---- text message ------------------------------------------------------------------------

Result<std::size_t> encode_text_message(const RtdeTextMessage& m, std::uint16_t protocol, MutableBytes out) {
  if (protocol >= kRtdeProtocolV2 && (m.message.size() > 255 || m.source.size() > 255)) {
    return WireError{"text message or source longer than 255 bytes", kRtdeHeaderSize};
  }
  return encode_message(RtdeMessageType::text_message, out, [&](ByteWriter& w) {
    if (protocol >= kRtdeProtocolV2) {
      w.write(static_cast<std::uint8_t>(m.message.size()));
      w.write_text(m.message);
      w.write(static_cast<std::uint8_t>(m.source.size()));
      w.write_text(m.source);
      w.write(m.level);
    } else {
      w.write(m.level);
      w.write_text(m.message);
    }
  });
}

Result<RtdeTextMessage> decode_text_message(Bytes packet, std::uint16_t protocol) {
  ByteReader r{Bytes{}};
  if (Status s = expect(packet, RtdeMessageType::text_message, r); !s) return s;
  RtdeTextMessage m;
  auto level = [&](std::size_t at) -> Status {
    const auto value = r.read<std::uint8_t>();
    if (r.ok() && value > static_cast<std::uint8_t>(RtdeMessageLevel::info)) {
      return WireError{"text message level above 3", at};
    }
    m.level = static_cast<RtdeMessageLevel>(value);
    return r.status();
  };
  if (protocol >= kRtdeProtocolV2) {
    auto counted = [&](std::string_view& text) -> Status {
      const std::size_t at = r.offset();
      const auto n = r.read<std::uint8_t>();
      if (r.ok() && n > r.remaining()) return WireError{"text length past the end", at};
      text = r.take_text(n);
      return r.status();
    };
    if (Status s = counted(m.message); !s) return s;
    if (Status s = counted(m.source); !s) return s;
    if (Status s = level(r.offset()); !s) return s;
    if (Status s = expect_end(r, "text message longer than its fields"); !s) return s;
  } else {
    if (Status s = level(r.offset()); !s) return s;
    m.message = r.take_text(r.remaining());
  }
  return m;
}

}  // namespace urteleop::ur
