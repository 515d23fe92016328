#pragma once
// RTDE (port 30004): `uint16 size | uint8 type | payload`, every message of protocol version 2
// with the version-1 differences, in both directions (client requests, controller replies),
// the variable type table, recipe setup, and data packages encoded and decoded by recipe into
// fixed-capacity storage (no allocation on the data-package path).

#include "urteleop/ur/byte_cursor.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace urteleop::ur {

enum class RtdeMessageType : std::uint8_t {
  request_protocol_version = 'V',
  get_urcontrol_version = 'v',
  text_message = 'M',
  data_package = 'U',
  setup_outputs = 'O',
  setup_inputs = 'I',
  start = 'S',
  pause = 'P',
};
std::string_view to_string(RtdeMessageType type);

inline constexpr std::uint16_t kRtdeProtocolV1 = 1;
inline constexpr std::uint16_t kRtdeProtocolV2 = 2;
inline constexpr std::size_t kRtdeHeaderSize = 3;
inline constexpr std::size_t kMaxRtdePacket = 65535;

enum class RtdeType : std::uint8_t {
  boolean,
  uint8,
  uint32,
  uint64,
  int32,
  double_,  // NOLINT(readability-identifier-naming): `double` is a keyword
  vector3d,
  vector6d,
  vector6int32,
  vector6uint32,
};
/// "BOOL", "UINT8", ..., "VECTOR6UINT32".
std::string_view to_string(RtdeType type);
std::optional<RtdeType> parse_rtde_type(std::string_view name);
/// Bytes on the wire and number of elements.
std::size_t wire_size(RtdeType type);
std::size_t element_count(RtdeType type);

/// Type of a variable the controller can send (outputs) or accept (inputs); nullopt = NOT_FOUND.
/// Covers the documented outputs and inputs, and the registers: {input,output}_bit_register_N
/// (BOOL, 64..127), {input,output}_int_register_N (INT32, 0..47), {input,output}_double_register_N
/// (DOUBLE, 0..47), and the packed {input,output}_bit_registers0_to_31 / 32_to_63 (UINT32).
std::optional<RtdeType> rtde_output_type(std::string_view name);
std::optional<RtdeType> rtde_input_type(std::string_view name);

// ---- header ------------------------------------------------------------------------------

struct RtdeHeader {
  std::uint16_t size{0};
  RtdeMessageType type{RtdeMessageType::text_message};
};
/// Checks size field == packet.size() and a known type; `payload` views what follows the header.
Result<RtdeHeader> decode_rtde_header(Bytes packet, Bytes* payload = nullptr);

// ---- recipes -----------------------------------------------------------------------------

/// A recipe: id and the types of its variables, in order.
struct RtdeRecipe {
  static constexpr std::size_t kMaxVariables = 128;
  std::uint8_t id{0};
  std::array<RtdeType, kMaxVariables> types{};
  std::size_t count{0};

  /// Appends; false when full.
  bool add(RtdeType type);
  /// Payload bytes of a data package for this recipe (without header and recipe id).
  std::size_t payload_size() const;
  friend bool operator==(const RtdeRecipe&, const RtdeRecipe&) = default;
};

/// Splits the comma-separated name or type lists RTDE uses; a trailing comma (as ur_rtde sends)
/// and surrounding spaces are ignored. Calls `f(index, item)`; returns how many items.
template <typename F>
std::size_t for_each_csv_item(std::string_view csv, F&& f) {
  std::size_t index = 0;
  for (;;) {
    const std::size_t comma = csv.find(',');
    std::string_view item = csv.substr(0, comma);
    while (!item.empty() && (item.front() == ' ' || item.front() == '\t')) item.remove_prefix(1);
    while (!item.empty() && (item.back() == ' ' || item.back() == '\n' || item.back() == '\r')) {
      item.remove_suffix(1);
    }
    const bool last = comma == std::string_view::npos;
    if (last && item.empty()) break;  // "" or a trailing comma
    f(index++, item);
    if (last) break;
    csv.remove_prefix(comma + 1);
  }
  return index;
}

/// The recipe a setup reply describes. Errors: a NOT_FOUND or IN_USE entry (offset = index of
/// the variable in the list), an unknown type name, more variables than kMaxVariables.
Result<RtdeRecipe> recipe_from_types(std::uint8_t id, std::string_view types_csv);

/// What a controller answers to a setup request: the comma-separated types, NOT_FOUND for
/// unknown names (and, for inputs, IN_USE for variables another client controls — `in_use`
/// decides). Writes into `out`; returns the text length, or nullopt when it does not fit.
/// Also fills `recipe` with the types (the recipe is usable only when every name was found).
struct SetupAnswer {
  std::size_t text_length{0};
  bool all_found{true};
  RtdeRecipe recipe{};
};
std::optional<SetupAnswer> answer_setup(std::string_view names_csv, bool inputs, std::uint8_t id, std::span<char> out,
                                        bool (*in_use)(std::string_view name) = nullptr);
/// The same with the controller's own verdict per name (a controller whose variables differ by
/// version, or that knows which inputs other clients hold): its type (nullopt: NOT_FOUND), or
/// IN_USE.
struct SetupVerdict {
  std::optional<RtdeType> type{};
  bool in_use{false};
};
using SetupLookup = SetupVerdict (*)(const void* context, std::string_view name);
std::optional<SetupAnswer> answer_setup(std::string_view names_csv, SetupLookup lookup, const void* context,
                                        std::uint8_t id, std::span<char> out);

// ---- data packages -----------------------------------------------------------------------

/// One value of a data package. Doubles (DOUBLE, VECTOR3D, VECTOR6D) live in `real`, integer
/// kinds in `integer` (INT32 sign-extended, UINT64 as is; BOOL 0 or 1).
struct RtdeValue {
  std::array<double, 6> real{};
  std::array<std::uint64_t, 6> integer{};

  double as_double(std::size_t i = 0) const { return real[i]; }
  std::int32_t as_int32(std::size_t i = 0) const { return static_cast<std::int32_t>(integer[i]); }
  std::uint32_t as_uint32(std::size_t i = 0) const { return static_cast<std::uint32_t>(integer[i]); }
  std::uint64_t as_uint64(std::size_t i = 0) const { return integer[i]; }
  bool as_bool() const { return integer[0] != 0; }
  friend bool operator==(const RtdeValue&, const RtdeValue&) = default;
};

struct RtdeDataPackage {
  std::uint8_t recipe_id{0};
  std::array<RtdeValue, RtdeRecipe::kMaxVariables> values{};
  std::size_t count{0};
  friend bool operator==(const RtdeDataPackage&, const RtdeDataPackage&) = default;
};

/// A recipe resolved once for decoding: one step per variable (where its bytes start in the
/// payload, its wire type, which value it fills: steps[i] fills values[i]) and the payload size.
/// Consecutive variables of one type are also merged into runs, which the decoder walks: one
/// type dispatch per run instead of per variable (a typical recipe's 8 variables are 4 runs).
/// Made when the recipe is set up, it leaves a data package only the runs to decode.
struct RtdeDecodePlan {
  struct Step {
    std::uint16_t offset{0};  // bytes after the recipe id (the payload's first value byte)
    RtdeType type{RtdeType::double_};
  };
  struct Run {
    std::uint16_t offset{0};  // of the run's first variable, as Step::offset
    std::uint16_t first{0};   // index of the run's first variable
    std::uint16_t count{0};   // variables in the run, all of `type`
    RtdeType type{RtdeType::double_};
  };
  std::uint8_t recipe_id{0};
  std::size_t payload_size{0};
  std::size_t count{0};
  std::array<Step, RtdeRecipe::kMaxVariables> steps{};
  std::size_t run_count{0};
  std::array<Run, RtdeRecipe::kMaxVariables> runs{};
};
RtdeDecodePlan make_decode_plan(const RtdeRecipe& recipe);

/// Decodes a data package ('U') by recipe. Protocol 2: recipe id, then the values; it must
/// equal recipe.id. Protocol 1 output packages carry no recipe id (see docs/PROTOCOLS.md).
/// Errors: wrong type, wrong recipe id, size not matching the recipe, a BOOL other than 0/1.
/// The plan overload is the per-package path (the client's); the recipe one makes a plan first.
Status decode_data_package(Bytes packet, const RtdeDecodePlan& plan, std::uint16_t protocol, RtdeDataPackage& out);
Status decode_data_package(Bytes packet, const RtdeRecipe& recipe, std::uint16_t protocol, RtdeDataPackage& out);
Result<std::size_t> encode_data_package(const RtdeRecipe& recipe, const RtdeDataPackage& data, std::uint16_t protocol,
                                        MutableBytes out);

// ---- requests (client → controller) ------------------------------------------------------

Result<std::size_t> encode_request_protocol_version(std::uint16_t version, MutableBytes out);
Result<std::uint16_t> decode_request_protocol_version(Bytes packet);

Result<std::size_t> encode_get_urcontrol_version(MutableBytes out);
/// Start and pause requests (empty payload), also used for get_urcontrol_version.
Result<std::size_t> encode_empty_request(RtdeMessageType type, MutableBytes out);
Status decode_empty_request(Bytes packet, RtdeMessageType type);

struct RtdeSetupOutputsRequest {
  double frequency_hz{0};    // protocol 2 only
  std::string_view names{};  // comma-separated
};
Result<std::size_t> encode_setup_outputs(const RtdeSetupOutputsRequest& request, std::uint16_t protocol,
                                         MutableBytes out);
Result<RtdeSetupOutputsRequest> decode_setup_outputs(Bytes packet, std::uint16_t protocol);
Result<std::size_t> encode_setup_inputs(std::string_view names, MutableBytes out);
Result<std::string_view> decode_setup_inputs(Bytes packet);

// ---- replies (controller → client) -------------------------------------------------------

/// Replies to 'V', 'S' and 'P': one byte, accepted or not.
Result<std::size_t> encode_accepted_reply(RtdeMessageType type, bool accepted, MutableBytes out);
Result<bool> decode_accepted_reply(Bytes packet, RtdeMessageType type);

struct UrControlVersion {
  std::uint32_t major{0};
  std::uint32_t minor{0};
  std::uint32_t bugfix{0};
  std::uint32_t build{0};
  friend bool operator==(const UrControlVersion&, const UrControlVersion&) = default;
};
Result<std::size_t> encode_urcontrol_version_reply(const UrControlVersion& version, MutableBytes out);
Result<UrControlVersion> decode_urcontrol_version_reply(Bytes packet);

/// Reply to setup outputs ('O') or inputs ('I'): recipe id (outputs: protocol 2 only) and the
/// comma-separated types.
struct RtdeSetupReply {
  std::uint8_t recipe_id{0};
  std::string_view types{};
};
Result<std::size_t> encode_setup_reply(RtdeMessageType type, const RtdeSetupReply& reply, std::uint16_t protocol,
                                       MutableBytes out);
Result<RtdeSetupReply> decode_setup_reply(Bytes packet, RtdeMessageType type, std::uint16_t protocol);

// ---- text message (either direction) -----------------------------------------------------

enum class RtdeMessageLevel : std::uint8_t { exception = 0, error = 1, warning = 2, info = 3 };
struct RtdeTextMessage {
  std::string_view message{};
  std::string_view source{};  // protocol 2 only
  RtdeMessageLevel level{RtdeMessageLevel::info};
  friend bool operator==(const RtdeTextMessage&, const RtdeTextMessage&) = default;
};
/// Protocol 2: uint8 length + message, uint8 length + source, uint8 level.
/// Protocol 1: uint8 level, then the message to the end.
Result<std::size_t> encode_text_message(const RtdeTextMessage& message, std::uint16_t protocol, MutableBytes out);
Result<RtdeTextMessage> decode_text_message(Bytes packet, std::uint16_t protocol);

}  // namespace urteleop::ur
