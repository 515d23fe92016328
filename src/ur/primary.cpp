#include "urteleop/ur/primary.hpp"

#include <algorithm>
#include <cstring>
#include <type_traits>

namespace urteleop::ur {
namespace {

constexpr std::size_t kSubHeader = 5;     // uint32 sublen + uint8 subtype
constexpr std::size_t kPacketHeader = 5;  // int32 length + uint8 type

// The field lists (visit_fields in primary.hpp) name their fields; the cursor's FieldReader
// and FieldWriter take the value alone.
template <typename V>
struct IgnoreNames {
  V v;
  template <typename T>
  void operator()(std::string_view, T& x) {
    v(x);
  }
};

// ---- fixed layouts read from one checked block ---------------------------------------------

// Wire bytes of a field list, counted at compile time.
struct FieldSizer {
  std::size_t size{0};
  template <typename T>
  constexpr void operator()(std::string_view, const T& x) {
    if constexpr (requires {
                    x.size();
                    x[0];
                  }) {
      size += sizeof(x[0]) * x.size();
    } else {
      size += sizeof(T);
    }
  }
};

template <typename S, typename Fields>
constexpr std::size_t wire_size_of(Fields fields) {
  S s{};
  FieldSizer sizer;
  fields(s, sizer);
  return sizer.size;
}

// Reads a field list from a block the cursor has already bounds-checked for the list's whole
// size: one check per sub-package instead of one per field. A boolean byte other than 0 or 1
// is only noted (no branch per field); first_bad_boolean then reads the block again field by
// field for the cursor's exact error.
struct BlockFieldReader {
  const std::uint8_t* p;
  bool bad_boolean{false};
  template <typename T>
  void operator()(std::string_view, T& x) {
    if constexpr (requires {
                    x.size();
                    x[0];
                  }) {
      detail::load_big_endian_array(p, x);
      p += sizeof(x[0]) * x.size();
    } else if constexpr (std::is_same_v<T, bool>) {
      bad_boolean |= *p > 1;
      x = *p != 0;
      ++p;
    } else {
      x = detail::load_big_endian<T>(p);
      p += sizeof(T);
    }
  }
};

constexpr auto kJointFields = [](auto& s, auto& v) { visit_fields(s, v); };
constexpr auto kToolFields = [](auto& s, auto& v) { visit_fields(s, v); };
constexpr auto kConfigurationFields = [](auto& s, auto& v) { visit_fields(s, v); };
constexpr std::size_t kJointWire = wire_size_of<JointData>(kJointFields);
constexpr std::size_t kToolWire = wire_size_of<ToolData>(kToolFields);
constexpr std::size_t kConfigurationWire = wire_size_of<ConfigurationData>(kConfigurationFields);
constexpr auto kKinematicsFields = [](auto& s, auto& v) { visit_fields(s, v); };
constexpr auto kForceModeFields = [](auto& s, auto& v) { visit_fields(s, v); };
constexpr auto kCalibrationFields = [](auto& s, auto& v) { visit_fields(s, v); };
constexpr auto kAdditionalInfoFields = [](auto& s, auto& v) { visit_fields(s, v); };
constexpr auto kSafetyFields = [](auto& s, auto& v) { visit_fields(s, v); };
constexpr auto kToolCommunicationFields = [](auto& s, auto& v) { visit_fields(s, v); };
constexpr auto kToolModeFields = [](auto& s, auto& v) { visit_fields(s, v); };
constexpr auto kMasterboardFields = [](auto& s, auto& v) { visit_fields(s, v); };
constexpr auto kMasterboardEuromapFields = [](auto& s, auto& v) {
  s.euromap67_installed = 1;
  visit_fields(s, v);
};
constexpr std::size_t kMasterboardWire = wire_size_of<MasterboardData>(kMasterboardFields);
constexpr std::size_t kMasterboardEuromapWire = wire_size_of<MasterboardData>(kMasterboardEuromapFields);
constexpr std::size_t kKinematicsWire = wire_size_of<KinematicsInfo>(kKinematicsFields);
constexpr std::size_t kForceModeWire = wire_size_of<ForceModeData>(kForceModeFields);
constexpr std::size_t kCalibrationWire = wire_size_of<CalibrationData>(kCalibrationFields);
constexpr std::size_t kAdditionalInfoWire = wire_size_of<AdditionalInfo>(kAdditionalInfoFields);
constexpr std::size_t kSafetyWire = wire_size_of<SafetyData>(kSafetyFields);
constexpr std::size_t kToolCommunicationWire = wire_size_of<ToolCommunicationInfo>(kToolCommunicationFields);
constexpr std::size_t kToolModeWire = wire_size_of<ToolModeInfo>(kToolModeFields);
template <PrimaryVersion Version>
constexpr auto kVersionFields = [](auto& s, auto& v) { visit_fields(s, Version, v); };
// Robot mode data and cartesian info by generation (v1_x, v3_0, v3_2, v3_5_plus).
constexpr std::array<std::size_t, 4> kRobotModeWire{
    wire_size_of<RobotModeData>(kVersionFields<PrimaryVersion::v1_x>),
    wire_size_of<RobotModeData>(kVersionFields<PrimaryVersion::v3_0>),
    wire_size_of<RobotModeData>(kVersionFields<PrimaryVersion::v3_2>),
    wire_size_of<RobotModeData>(kVersionFields<PrimaryVersion::v3_5_plus>)};
constexpr std::array<std::size_t, 4> kCartesianWire{
    wire_size_of<CartesianInfo>(kVersionFields<PrimaryVersion::v1_x>),
    wire_size_of<CartesianInfo>(kVersionFields<PrimaryVersion::v3_0>),
    wire_size_of<CartesianInfo>(kVersionFields<PrimaryVersion::v3_2>),
    wire_size_of<CartesianInfo>(kVersionFields<PrimaryVersion::v3_5_plus>)};
// The length checks of the walk (kSubLayouts) guarantee these many bytes.
static_assert(kRobotModeWire == std::array<std::size_t, 4>{29 - 5, 38 - 5, 46 - 5, 47 - 5});  // robot_mode_data_length
static_assert(kCartesianWire ==
              std::array<std::size_t, 4>{53 - 5, 101 - 5, 101 - 5, 101 - 5});  // cartesian_info_length
static_assert(kKinematicsWire == kKinematicsInfoLength - kSubHeader);
// The flag is the last byte of the short layout (later_layout_fits reads it there too).
static_assert(kMasterboardWire == kMasterboardDataMinLength - kSubHeader);
static_assert(kMasterboardEuromapWire == kMasterboardWire + 16);
static_assert(kForceModeWire == kForceModeDataLength - kSubHeader);
static_assert(kCalibrationWire == kCalibrationDataLength - kSubHeader);
static_assert(kAdditionalInfoWire == kAdditionalInfoMinLength - kSubHeader);
static_assert(kSafetyWire == kSafetyDataLength - kSubHeader);
static_assert(kToolCommunicationWire == kToolCommunicationInfoLength - kSubHeader);
static_assert(kToolModeWire == kToolModeInfoLength - kSubHeader);
static_assert(kJointWire == kJointDataLength - kSubHeader);
static_assert(kToolWire == kToolDataLength - kSubHeader);
static_assert(kConfigurationWire == kConfigurationDataLength - kSubHeader);

constexpr std::array<PrimaryVersion, 4> kVersionsLongestFirst{PrimaryVersion::v3_5_plus, PrimaryVersion::v3_2,
                                                              PrimaryVersion::v3_0, PrimaryVersion::v1_x};

// Subtypes 0-12 are modelled; 0-6 except 3 are the core ones (see is_core). Bit masks: the
// encoder asks both for every sub-package.
constexpr std::size_t kModelledSubtypes = 13;
constexpr std::uint32_t kKnownSubtypes = (1U << kModelledSubtypes) - 1;
constexpr std::uint32_t kCoreSubtypes = 0b111'0111U;
static_assert(static_cast<unsigned>(RobotStateSubtype::tool_mode_info) == kModelledSubtypes - 1);

bool is_known(std::uint8_t subtype) { return subtype < 32 && ((kKnownSubtypes >> subtype) & 1U) != 0; }

// Sub-packages 3 and 7–12 are decoded only where their 3.5+/5.x layout fits (older firmware lays
// them out differently, and their booleans must be 0 or 1): otherwise the whole payload stays
// opaque, as before the simulator modelled them. An absent one in `order` is replayed opaque.
bool is_core(std::uint8_t subtype) { return subtype < 32 && ((kCoreSubtypes >> subtype) & 1U) != 0; }

// ---- the decoding walk's table: one row per modelled subtype and generation ---------------
// core: decoded, an error when shorter than its layout or sent twice. later: decoded when it is
// at least min_length long and later_layout_fits, else kept whole. opaque: a later subtype in a
// packet older than 3.5 (another layout), always kept whole.
enum class SubKind : std::uint8_t { core, later, opaque };

struct SubLayout {
  SubKind kind{SubKind::opaque};
  std::uint32_t min_length{0};   // sublen, header included
  std::string_view too_short{};  // the error of a core one below min_length
};
using SubLayouts = std::array<SubLayout, kModelledSubtypes>;

constexpr SubLayouts sub_layouts_of(PrimaryVersion version) {
  const auto row = [](RobotStateSubtype t) { return static_cast<std::size_t>(t); };
  SubLayouts l{};
  // robot_mode_data_length(v1_x): the generation was read from this length, so the
  // generation's own layout fits whenever the shortest one does.
  l[row(RobotStateSubtype::robot_mode_data)] = {SubKind::core, 29, "robot mode data shorter than any layout"};
  l[row(RobotStateSubtype::joint_data)] = {SubKind::core, kJointDataLength, "joint data shorter than 251 bytes"};
  l[row(RobotStateSubtype::tool_data)] = {SubKind::core, kToolDataLength, "tool data shorter than 37 bytes"};
  // The packet's generation, not this length, picks the layout: the encoder writes it by the
  // same rule, so a 1.x packet's longer cartesian info keeps its extra bytes opaque.
  l[row(RobotStateSubtype::cartesian_info)] =
      version == PrimaryVersion::v1_x
          ? SubLayout{SubKind::core, 53, "cartesian info shorter than 53 bytes"}
          : SubLayout{SubKind::core, 101, "cartesian info shorter than 101 bytes (3.0+ layout)"};
  l[row(RobotStateSubtype::kinematics_info)] = {SubKind::core, kKinematicsInfoLength,
                                                "kinematics info shorter than 225 bytes"};
  l[row(RobotStateSubtype::configuration_data)] = {SubKind::core, kConfigurationDataLength,
                                                   "configuration data shorter than 445 bytes"};
  const SubKind later = version == PrimaryVersion::v3_5_plus ? SubKind::later : SubKind::opaque;
  l[row(RobotStateSubtype::masterboard_data)] = {later, kMasterboardDataMinLength};
  l[row(RobotStateSubtype::force_mode_data)] = {later, kForceModeDataLength};
  l[row(RobotStateSubtype::additional_info)] = {later, kAdditionalInfoMinLength};
  l[row(RobotStateSubtype::calibration_data)] = {later, kCalibrationDataLength};
  l[row(RobotStateSubtype::safety_data)] = {later, kSafetyDataLength};
  l[row(RobotStateSubtype::tool_communication_info)] = {later, kToolCommunicationInfoLength};
  l[row(RobotStateSubtype::tool_mode_info)] = {later, kToolModeInfoLength};
  return l;
}
// By PrimaryVersion (v1_x, v3_0, v3_2, v3_5_plus).
constexpr std::array<SubLayouts, 4> kSubLayouts{
    sub_layouts_of(PrimaryVersion::v1_x), sub_layouts_of(PrimaryVersion::v3_0), sub_layouts_of(PrimaryVersion::v3_2),
    sub_layouts_of(PrimaryVersion::v3_5_plus)};
static_assert(kSubLayouts[0][0].min_length == kRobotModeWire[0] + kSubHeader);
static_assert(kSubLayouts[0][4].min_length == kCartesianWire[0] + kSubHeader);
static_assert(kSubLayouts[3][4].min_length == kCartesianWire[3] + kSubHeader);

// What a later sub-package needs beyond its length (min_length checked): the euromap67 block
// when its flag says so, and booleans of 0 or 1.
bool later_layout_fits(std::uint8_t subtype, const std::uint8_t* payload, std::size_t sublen) {
  switch (static_cast<RobotStateSubtype>(subtype)) {
    case RobotStateSubtype::masterboard_data:
      return payload[kMasterboardWire - 1] == 0 || sublen >= kMasterboardDataMinLength + 16;
    case RobotStateSubtype::additional_info:
      return payload[1] <= 1 && payload[2] <= 1;
    case RobotStateSubtype::tool_communication_info:
      return payload[0] <= 1;
    default:
      return true;
  }
}

// The optional's value for a fixed layout, engaged without value-initialising it again when the
// last decode left one: the field lists of these layouts overwrite every member. `filled` notes
// it, and the decoder disengages whatever this packet did not fill.
template <typename T>
T& refill(std::optional<T>& o, std::uint8_t subtype, std::uint32_t& filled) {
  filled |= 1U << subtype;
  return o ? *o : o.emplace();
}

constexpr std::size_t kReadFailed = ~std::size_t{0};

// Rare: a boolean byte other than 0 or 1 somewhere in `block`. Checked reads name the first one
// and where it is, as field-by-field decoding would.
template <typename S, typename Fields>
[[gnu::cold, gnu::noinline]] WireError first_bad_boolean(Bytes block, std::size_t at, S& s, Fields fields) {
  ByteReader again{block, at};
  IgnoreNames<FieldReader> checked{FieldReader{again}};
  fields(s, checked);
  return again.error();
}

// Reads `fields` (`size` wire bytes, which the walk's length checks guarantee) from `payload`.
// Returns the bytes read, or kReadFailed with `error` set.
template <typename S, typename Fields>
std::size_t read_layout(Bytes payload, std::size_t at, std::size_t size, S& s, Fields fields, WireError& error) {
  BlockFieldReader v{payload.data()};
  fields(s, v);
  if (v.bad_boolean) [[unlikely]] {
    error = first_bad_boolean(payload.first(size), at, s, fields);
    return kReadFailed;
  }
  return size;
}

// Decodes the known layout at the start of `payload` (at absolute offset `at`), which the walk
// has checked against kSubLayouts. Returns the bytes read, or kReadFailed with `error` set.
std::size_t decode_known(std::uint8_t subtype, Bytes payload, std::size_t at, RobotStatePacket& out,
                         std::uint32_t& filled, WireError& error) {
  switch (static_cast<RobotStateSubtype>(subtype)) {
    case RobotStateSubtype::robot_mode_data: {
      RobotModeData& m = out.robot_mode_data.emplace();
      switch (out.version) {
        case PrimaryVersion::v1_x:
          return read_layout(payload, at, kRobotModeWire[0], m, kVersionFields<PrimaryVersion::v1_x>, error);
        case PrimaryVersion::v3_0:
          return read_layout(payload, at, kRobotModeWire[1], m, kVersionFields<PrimaryVersion::v3_0>, error);
        case PrimaryVersion::v3_2:
          return read_layout(payload, at, kRobotModeWire[2], m, kVersionFields<PrimaryVersion::v3_2>, error);
        case PrimaryVersion::v3_5_plus:
          return read_layout(payload, at, kRobotModeWire[3], m, kVersionFields<PrimaryVersion::v3_5_plus>, error);
      }
      return 0;
    }
    case RobotStateSubtype::joint_data:
      return read_layout(payload, at, kJointWire, refill(out.joint_data, subtype, filled), kJointFields, error);
    case RobotStateSubtype::tool_data:
      return read_layout(payload, at, kToolWire, refill(out.tool_data, subtype, filled), kToolFields, error);
    case RobotStateSubtype::cartesian_info:
      if (out.version == PrimaryVersion::v1_x) {
        return read_layout(payload, at, kCartesianWire[0], out.cartesian_info.emplace(),
                           kVersionFields<PrimaryVersion::v1_x>, error);
      }
      return read_layout(payload, at, kCartesianWire[3], out.cartesian_info.emplace(),
                         kVersionFields<PrimaryVersion::v3_5_plus>, error);
    case RobotStateSubtype::kinematics_info:
      return read_layout(payload, at, kKinematicsWire, refill(out.kinematics_info, subtype, filled), kKinematicsFields,
                         error);
    case RobotStateSubtype::configuration_data:
      return read_layout(payload, at, kConfigurationWire, refill(out.configuration_data, subtype, filled),
                         kConfigurationFields, error);
    case RobotStateSubtype::masterboard_data: {
      // later_layout_fits made sure the euromap67 block is there when the flag says so.
      const std::size_t size = payload[kMasterboardWire - 1] == 0 ? kMasterboardWire : kMasterboardEuromapWire;
      return read_layout(payload, at, size, out.masterboard_data.emplace(), kMasterboardFields, error);
    }
    case RobotStateSubtype::force_mode_data:
      return read_layout(payload, at, kForceModeWire, out.force_mode_data.emplace(), kForceModeFields, error);
    case RobotStateSubtype::additional_info:
      return read_layout(payload, at, kAdditionalInfoWire, out.additional_info.emplace(), kAdditionalInfoFields, error);
    case RobotStateSubtype::calibration_data:
      return read_layout(payload, at, kCalibrationWire, out.calibration_data.emplace(), kCalibrationFields, error);
    case RobotStateSubtype::safety_data:
      return read_layout(payload, at, kSafetyWire, out.safety_data.emplace(), kSafetyFields, error);
    case RobotStateSubtype::tool_communication_info:
      return read_layout(payload, at, kToolCommunicationWire, out.tool_communication_info.emplace(),
                         kToolCommunicationFields, error);
    case RobotStateSubtype::tool_mode_info:
      return read_layout(payload, at, kToolModeWire, out.tool_mode_info.emplace(), kToolModeFields, error);
  }
  return 0;
}

// The controller generation of a ROBOT_STATE body, read before decoding because two layouts
// depend on it and robot mode data need not come first: the longest robot mode data layout not
// longer than its sublen; without robot mode data, a cartesian info of 53-100 bytes means 1.x;
// otherwise 3.5+. Stops at the first malformed header (the decoding walk reports it).
PrimaryVersion generation_of(ByteReader r) {
  std::optional<std::uint32_t> cartesian_length;
  while (r.remaining() >= kSubHeader) {
    const auto sublen = r.read<std::uint32_t>();
    const auto subtype = static_cast<RobotStateSubtype>(r.read<std::uint8_t>());
    if (sublen < kSubHeader || sublen - kSubHeader > r.remaining()) break;
    if (subtype == RobotStateSubtype::robot_mode_data) {
      for (PrimaryVersion candidate : kVersionsLongestFirst) {
        if (robot_mode_data_length(candidate) <= sublen) return candidate;
      }
      break;  // too short for any layout: an error when decoded
    }
    if (subtype == RobotStateSubtype::cartesian_info && !cartesian_length) cartesian_length = sublen;
    r.skip(sublen - kSubHeader);
  }
  if (cartesian_length && *cartesian_length >= cartesian_info_length(PrimaryVersion::v1_x) &&
      *cartesian_length < cartesian_info_length(PrimaryVersion::v3_5_plus)) {
    return PrimaryVersion::v1_x;
  }
  return PrimaryVersion::v3_5_plus;
}

bool has_sub_package(const RobotStatePacket& state, RobotStateSubtype subtype) {
  bool has = false;
  visit_sub_packages(state, [&](RobotStateSubtype t, std::string_view, const auto& o) {
    if (t == subtype) has = o.has_value();
  });
  return has;
}

// Writes the fields of a known sub-package; false when `state` does not hold it.
bool encode_known(std::uint8_t subtype, const RobotStatePacket& state, PrimaryVersion version, ByteWriter& w) {
  IgnoreNames<FieldWriter> v{FieldWriter{w}};
  bool written = false;
  visit_sub_packages(state, [&](RobotStateSubtype t, std::string_view, const auto& o) {
    if (static_cast<std::uint8_t>(t) != subtype || !o) return;
    visit_layout(*o, version, v);
    written = true;
  });
  return written;
}

}  // namespace

std::string_view to_string(PrimaryVersion version) {
  switch (version) {
    case PrimaryVersion::v1_x:
      return "1.x";
    case PrimaryVersion::v3_0:
      return "3.0-3.1";
    case PrimaryVersion::v3_2:
      return "3.2-3.4";
    case PrimaryVersion::v3_5_plus:
      return "3.5+/5.x";
  }
  return "unknown";
}

std::size_t robot_mode_data_length(PrimaryVersion version) {
  switch (version) {
    case PrimaryVersion::v1_x:
      return 29;
    case PrimaryVersion::v3_0:
      return 38;
    case PrimaryVersion::v3_2:
      return 46;
    case PrimaryVersion::v3_5_plus:
      return 47;
  }
  return 47;
}

std::size_t cartesian_info_length(PrimaryVersion version) { return version == PrimaryVersion::v1_x ? 53 : 101; }

Bytes RobotStatePacket::opaque_bytes(std::size_t i) const {
  if (i >= sub_package_count) return {};
  const SubPackage& s = order[i];
  if (s.opaque_offset + s.opaque_length > opaque_size) return {};
  return Bytes{opaque.data() + s.opaque_offset, s.opaque_length};
}

Result<PrimaryHeader> decode_primary_header(Bytes packet) {
  ByteReader r{packet};
  PrimaryHeader h;
  h.length = r.read<std::uint32_t>();
  h.type = r.read<std::uint8_t>();
  if (!r.ok()) return r.error();
  if (h.length < kPacketHeader) return WireError{"packet length below 5", 0};
  if (h.length > packet.size()) return WireError{"packet truncated (length field past the end)", 0};
  if (h.length < packet.size()) return WireError{"length field shorter than the packet", 0};
  return h;
}

namespace {
// out = RobotStatePacket{} without rewriting all 4 KB of opaque storage on every packet: of
// the entries and bytes the last decode used, clear_unused clears those this decode did not
// overwrite (the rest is still zero from the construction or the decode before, as long as
// nobody wrote past the counts). Returns the last decode's counts.
struct UsedStorage {
  std::size_t entries{0};
  std::size_t bytes{0};
};
UsedStorage reset_for_decode(RobotStatePacket& out) {
  const UsedStorage used{std::min(out.sub_package_count, RobotStatePacket::kMaxSubPackages),
                         std::min(out.opaque_size, RobotStatePacket::kOpaqueCapacity)};
  out.sub_package_count = 0;
  out.opaque_size = 0;
  out.version = PrimaryVersion::v3_5_plus;  // the member's default
  out.robot_mode_data.reset();
  out.cartesian_info.reset();
  out.masterboard_data.reset();
  out.force_mode_data.reset();
  out.additional_info.reset();
  out.calibration_data.reset();
  out.safety_data.reset();
  out.tool_communication_info.reset();
  out.tool_mode_info.reset();
  // joint, tool, kinematics and configuration data: refilled or dropped by the decoder.
  return used;
}

void clear_unused(RobotStatePacket& out, UsedStorage before) {
  if (before.entries > out.sub_package_count) {
    std::fill(out.order.begin() + static_cast<std::ptrdiff_t>(out.sub_package_count),
              out.order.begin() + static_cast<std::ptrdiff_t>(before.entries), RobotStatePacket::SubPackage{});
  }
  if (before.bytes > out.opaque_size) {
    std::memset(out.opaque.data() + out.opaque_size, 0, before.bytes - out.opaque_size);
  }
}

void drop_unfilled(RobotStatePacket& out, std::uint32_t filled) {
  const auto has = [&](RobotStateSubtype t) { return (filled & (1U << static_cast<unsigned>(t))) != 0; };
  if (!has(RobotStateSubtype::joint_data)) out.joint_data.reset();
  if (!has(RobotStateSubtype::tool_data)) out.tool_data.reset();
  if (!has(RobotStateSubtype::kinematics_info)) out.kinematics_info.reset();
  if (!has(RobotStateSubtype::configuration_data)) out.configuration_data.reset();
}
}  // namespace

Status decode_robot_state(Bytes packet, RobotStatePacket& out) {
  const auto header = decode_primary_header(packet);
  if (!header) return header.error();
  if (header->type != static_cast<std::uint8_t>(PrimaryPacketType::robot_state)) {
    return WireError{"not a ROBOT_STATE packet", 4};
  }
  const UsedStorage before = reset_for_decode(out);
  ByteReader r{packet};
  r.skip(kPacketHeader);
  out.version = generation_of(r);
  std::uint32_t seen_known = 0;
  std::uint32_t filled = 0;
  // `order` and `opaque` are filled with the counts kept in locals until the walk ends: the
  // byte stores of the decoded fields may alias `out`, so members would be reloaded each time.
  std::size_t count = 0;
  std::size_t opaque_size = 0;
  const auto keep = [&](std::uint8_t subtype, Bytes bytes, bool opaque_only) {
    if (count >= RobotStatePacket::kMaxSubPackages || bytes.size() > RobotStatePacket::kOpaqueCapacity - opaque_size) {
      return false;
    }
    out.order[count++] = {subtype, static_cast<std::uint16_t>(opaque_size), static_cast<std::uint16_t>(bytes.size()),
                          opaque_only};
    if (!bytes.empty()) std::memcpy(out.opaque.data() + opaque_size, bytes.data(), bytes.size());
    opaque_size += bytes.size();
    return true;
  };
  // The walk reads the packet's bytes directly: each sub-package header and payload is
  // bounds-checked once, then kSubLayouts says how to treat it (one row per subtype).
  const SubLayouts& layouts = kSubLayouts[static_cast<std::size_t>(out.version)];
  const std::uint8_t* const data = packet.data();
  const std::size_t end = packet.size();
  const Status status = [&]() -> Status {
    std::size_t at = kPacketHeader;
    while (at != end) {
      const std::size_t start = at;
      if (end - at < kSubHeader) return WireError{"sub-package header truncated", start};
      const auto sublen = detail::load_big_endian<std::uint32_t>(data + at);
      const std::uint8_t subtype = data[at + 4];
      at += kSubHeader;
      if (sublen < kSubHeader) return WireError{"sub-package length below 5", start};
      if (sublen - kSubHeader > end - at) return WireError{"sub-package length past the end of the packet", start};
      const std::size_t payload_at = at;
      const Bytes payload{data + at, sublen - kSubHeader};
      at += payload.size();
      Bytes tail = payload;
      if (subtype < layouts.size()) {
        const SubLayout& layout = layouts[subtype];
        const auto bit = static_cast<std::uint32_t>(1U << subtype);
        if (layout.kind == SubKind::core) {
          // A controller sends each at most once; a second copy would make the packet ambiguous.
          if ((seen_known & bit) != 0) return WireError{"duplicate sub-package", start};
          if (sublen < layout.min_length) return WireError{layout.too_short, payload_at};
        } else if (layout.kind == SubKind::opaque || (seen_known & bit) != 0 || sublen < layout.min_length ||
                   !later_layout_fits(subtype, payload.data(), sublen)) {
          // Of the later ones the first that fits is decoded, the rest kept whole.
          if (!keep(subtype, payload, true)) {
            return WireError{"more sub-packages or opaque bytes than RobotStatePacket holds", start};
          }
          continue;
        }
        seen_known |= bit;
        WireError error;
        const std::size_t used = decode_known(subtype, payload, payload_at, out, filled, error);
        if (used == kReadFailed) return error;
        tail = payload.subspan(used);  // bytes newer firmware appended
      }
      if (!keep(subtype, tail, false)) {
        return WireError{"more sub-packages or opaque bytes than RobotStatePacket holds", start};
      }
    }
    return Status{};
  }();
  out.sub_package_count = count;
  out.opaque_size = opaque_size;
  clear_unused(out, before);
  drop_unfilled(out, filled);
  return status;
}

Result<std::size_t> encode_robot_state(const RobotStatePacket& state, PrimaryVersion version, MutableBytes out) {
  ByteWriter w{out};
  w.write(std::uint32_t{0});  // length, patched below
  w.write(static_cast<std::uint8_t>(PrimaryPacketType::robot_state));

  auto write_sub = [&](std::uint8_t subtype, Bytes opaque, bool opaque_only) -> bool {
    const std::size_t start = w.size();
    w.write(std::uint32_t{0});
    w.write(subtype);
    if (!opaque_only && is_known(subtype) && !encode_known(subtype, state, version, w) && is_core(subtype)) {
      return false;
    }
    w.write_bytes(opaque);
    w.patch(start, static_cast<std::uint32_t>(w.size() - start));
    return true;
  };

  if (state.sub_package_count == 0) {
    // A URSim 5.8 first ROBOT_STATE's order.
    constexpr std::array<RobotStateSubtype, 13> kDefaultOrder{
        RobotStateSubtype::robot_mode_data,  RobotStateSubtype::joint_data,
        RobotStateSubtype::cartesian_info,   RobotStateSubtype::kinematics_info,
        RobotStateSubtype::calibration_data, RobotStateSubtype::masterboard_data,
        RobotStateSubtype::tool_data,        RobotStateSubtype::configuration_data,
        RobotStateSubtype::force_mode_data,  RobotStateSubtype::additional_info,
        RobotStateSubtype::safety_data,      RobotStateSubtype::tool_communication_info,
        RobotStateSubtype::tool_mode_info};
    for (RobotStateSubtype subtype : kDefaultOrder) {
      // Absent optionals are simply not sent (kinematics/configuration: first packet only).
      if (has_sub_package(state, subtype)) (void)write_sub(static_cast<std::uint8_t>(subtype), {}, false);
    }
  } else {
    for (std::size_t i = 0; i < state.sub_package_count; ++i) {
      const std::size_t at = w.size();
      if (!write_sub(state.order[i].subtype, state.opaque_bytes(i), state.order[i].opaque_only)) {
        return WireError{"order names a known sub-package that is absent", at};
      }
    }
  }
  w.patch(0, static_cast<std::uint32_t>(w.size()));
  if (!w.ok()) return w.error();
  return w.size();
}

// ---- ROBOT_MESSAGE ------------------------------------------------------------------------

std::string_view to_string(RobotMessageType type) {
  switch (type) {
    case RobotMessageType::text:
      return "text";
    case RobotMessageType::program_label:
      return "program_label";
    case RobotMessageType::variable_update:
      return "variable_update";
    case RobotMessageType::version:
      return "version";
    case RobotMessageType::safety_mode:
      return "safety_mode";
    case RobotMessageType::error_code:
      return "error_code";
    case RobotMessageType::key:
      return "key";
    case RobotMessageType::request_value:
      return "request_value";
    case RobotMessageType::runtime_exception:
      return "runtime_exception";
  }
  return "unknown";
}

RobotMessage RobotMessage::make_text(std::uint64_t timestamp, std::int8_t source, std::string_view text) {
  RobotMessage m;
  m.timestamp = timestamp;
  m.source = source;
  m.type = RobotMessageType::text;
  m.text = text;
  return m;
}

RobotMessage RobotMessage::make_key(std::uint64_t timestamp, std::int8_t source, std::int32_t code,
                                    std::int32_t argument, std::string_view title, std::string_view text) {
  RobotMessage m;
  m.timestamp = timestamp;
  m.source = source;
  m.type = RobotMessageType::key;
  m.code = code;
  m.argument = argument;
  m.title = title;
  m.text = text;
  return m;
}

RobotMessage RobotMessage::make_runtime_exception(std::uint64_t timestamp, std::int8_t source, std::int32_t line,
                                                  std::int32_t column, std::string_view text) {
  RobotMessage m;
  m.timestamp = timestamp;
  m.source = source;
  m.type = RobotMessageType::runtime_exception;
  m.line = line;
  m.column = column;
  m.text = text;
  return m;
}

RobotMessage RobotMessage::make_version(std::uint64_t timestamp, const VersionInfo& version) {
  RobotMessage m;
  m.timestamp = timestamp;
  m.source = kVersionMessageSource;
  m.type = RobotMessageType::version;
  m.version = version;
  return m;
}

Status decode_robot_message(Bytes packet, RobotMessage& out) {
  const auto header = decode_primary_header(packet);
  if (!header) return header.error();
  if (header->type != static_cast<std::uint8_t>(PrimaryPacketType::robot_message)) {
    return WireError{"not a ROBOT_MESSAGE packet", 4};
  }
  out = RobotMessage{};
  ByteReader r{packet};
  r.skip(kPacketHeader);
  out.timestamp = r.read<std::uint64_t>();
  out.source = r.read<std::int8_t>();
  out.type = r.read<RobotMessageType>();
  if (!r.ok()) return r.status();
  switch (out.type) {
    case RobotMessageType::text:
      out.text = r.take_text(r.remaining());
      break;
    case RobotMessageType::key: {
      out.code = r.read<std::int32_t>();
      out.argument = r.read<std::int32_t>();
      const std::size_t at = r.offset();
      const auto title_length = r.read<std::uint8_t>();
      if (r.ok() && title_length > r.remaining()) {
        return WireError{"key message title longer than the packet", at};
      }
      out.title = r.take_text(title_length);
      out.text = r.take_text(r.remaining());
      break;
    }
    case RobotMessageType::error_code:
      out.code = r.read<std::int32_t>();
      out.argument = r.read<std::int32_t>();
      out.report_level = r.read<std::int32_t>();
      out.data_type = r.read<std::uint8_t>();
      out.data = r.read<std::uint32_t>();
      out.text = r.take_text(r.remaining());
      break;
    case RobotMessageType::runtime_exception:
      out.line = r.read<std::int32_t>();
      out.column = r.read<std::int32_t>();
      out.text = r.take_text(r.remaining());
      break;
    case RobotMessageType::version: {
      const std::size_t at = r.offset();
      const auto name_length = r.read<std::int8_t>();
      if (r.ok() && (name_length < 0 || static_cast<std::size_t>(name_length) > r.remaining())) {
        return WireError{"version message name length invalid", at};
      }
      out.version.project_name = r.take_text(static_cast<std::size_t>(name_length));
      out.version.major = r.read<std::uint8_t>();
      out.version.minor = r.read<std::uint8_t>();
      out.version.bugfix = r.read<std::int32_t>();
      out.version.build = r.read<std::int32_t>();
      out.version.build_date = r.take_text(r.remaining());
      break;
    }
    default:
      out.payload = r.take_rest();
      break;
  }
  return r.status();
}

Result<RobotMessage> decode_robot_message(Bytes packet) {
  RobotMessage m;
  if (Status s = decode_robot_message(packet, m); !s) return s.error();
  return m;
}

Result<std::size_t> encode_robot_message(const RobotMessage& m, MutableBytes out) {
  ByteWriter w{out};
  w.write(std::uint32_t{0});
  w.write(static_cast<std::uint8_t>(PrimaryPacketType::robot_message));
  w.write(m.timestamp);
  w.write(m.source);
  w.write(m.type);
  switch (m.type) {
    case RobotMessageType::text:
      w.write_text(m.text);
      break;
    case RobotMessageType::key:
      if (m.title.size() > 255) return WireError{"key message title longer than 255 bytes", w.size()};
      w.write(m.code);
      w.write(m.argument);
      w.write(static_cast<std::uint8_t>(m.title.size()));
      w.write_text(m.title);
      w.write_text(m.text);
      break;
    case RobotMessageType::error_code:
      w.write(m.code);
      w.write(m.argument);
      w.write(m.report_level);
      w.write(m.data_type);
      w.write(m.data);
      w.write_text(m.text);
      break;
    case RobotMessageType::runtime_exception:
      w.write(m.line);
      w.write(m.column);
      w.write_text(m.text);
      break;
    case RobotMessageType::version:
      if (m.version.project_name.size() > 127) {
        return WireError{"version project name longer than 127 bytes", w.size()};
      }
      w.write(static_cast<std::int8_t>(m.version.project_name.size()));
      w.write_text(m.version.project_name);
      w.write(m.version.major);
      w.write(m.version.minor);
      w.write(m.version.bugfix);
      w.write(m.version.build);
      w.write_text(m.version.build_date);
      break;
    default:
      w.write_bytes(m.payload);
      break;
  }
  w.patch(0, static_cast<std::uint32_t>(w.size()));
  if (!w.ok()) return w.error();
  return w.size();
}

}  // namespace urteleop::ur
