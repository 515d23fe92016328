#include "urteleop/ur/primary.hpp"

#include "urteleop/kinematics/kinematics.hpp"
#include "urteleop/kinematics/model.hpp"
#include "urteleop/math/pose.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace urteleop::ur {
namespace {

std::vector<std::uint8_t> read_fixture(const std::string& name) {
  std::ifstream in(std::string(URTELEOP_TEST_DATA_DIR) + "/primary/" + name, std::ios::binary);
  EXPECT_TRUE(in.good()) << name;
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Rounds to the number of decimals PROTOCOLS.md prints.
double rounded(double x, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::round(x * scale) / scale;
}

class FirstRobotState : public ::testing::Test {
 public:
  void SetUp() override {
    bytes = read_fixture("ur5e-ursim-5.8-first-robot-state.bin");
    ASSERT_EQ(bytes.size(), 1386U);
    const Status s = decode_robot_state(bytes, state);
    ASSERT_TRUE(s.ok()) << s.error().what << " at " << s.error().offset;
  }
  std::vector<std::uint8_t> bytes;
  RobotStatePacket state;
};

TEST_F(FirstRobotState, HasThirteenSubPackagesInWireOrder) {
  EXPECT_EQ(state.sub_package_count, 13U);
  const std::array<int, 13> order{0, 1, 4, 5, 9, 3, 2, 6, 7, 8, 10, 11, 12};
  for (std::size_t i = 0; i < order.size(); ++i) EXPECT_EQ(state.order[i].subtype, order[i]);
  EXPECT_EQ(state.version, PrimaryVersion::v3_5_plus);
  EXPECT_TRUE(state.robot_mode_data && state.joint_data && state.cartesian_info && state.kinematics_info &&
              state.configuration_data && state.tool_data);
}

TEST_F(FirstRobotState, JointPositionsAndTcpPoseMatchTheDocumentedValues) {
  const std::array<double, 6> q{-1.6007, -1.7271, -2.2030, -0.8080, 1.5951, -0.0310};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(rounded(state.joint_data->q_actual[i], 4), q[i]) << i;
    EXPECT_EQ(state.joint_data->joint_mode[i], 253);
  }
  const std::array<double, 6> pose{-0.143969, -0.435620, 0.202030, -0.001221, 3.116277, 0.038892};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(rounded(state.cartesian_info->tcp_pose[i], 6), pose[i]) << i;
  }
  EXPECT_EQ(state.cartesian_info->tcp_offset, (std::array<double, 6>{}));
  EXPECT_EQ(state.robot_mode_data->robot_mode, 7);  // running
  EXPECT_TRUE(state.robot_mode_data->real_robot_enabled);
  EXPECT_TRUE(state.robot_mode_data->power_on);
  EXPECT_FALSE(state.robot_mode_data->protective_stopped);
}

TEST_F(FirstRobotState, KinematicsAndConfigurationCarryTheUr5eModel) {
  const auto& dh = kinematics::model(kinematics::ModelId::ur5e).dh;
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_DOUBLE_EQ(state.kinematics_info->dh_a[i], dh.a_m[i]);
    EXPECT_DOUBLE_EQ(state.kinematics_info->dh_d[i], dh.d_m[i]);
    EXPECT_NEAR(state.kinematics_info->dh_alpha[i], dh.alpha_rad[i], 1e-9);
    EXPECT_DOUBLE_EQ(state.configuration_data->dh_a[i], dh.a_m[i]);
    EXPECT_DOUBLE_EQ(state.configuration_data->dh_d[i], dh.d_m[i]);
    EXPECT_NEAR(state.configuration_data->joint_max_rad[i], 6.3355, 1e-4);
    EXPECT_NEAR(state.configuration_data->joint_min_rad[i], -6.3355, 1e-4);
    EXPECT_NEAR(state.configuration_data->joint_max_speed_radps[i], 3.14159 + 0.2, 1e-4);
  }
}

TEST_F(FirstRobotState, ForwardKinematicsOfTheDecodedJointsGivesTheDecodedTcpPose) {
  const kinematics::Kinematics kin{kinematics::model(kinematics::ModelId::ur5e),
                                   math::from_ur_pose(state.cartesian_info->tcp_offset)};
  const math::Pose fk = kin.forward(state.joint_data->q_actual);
  const math::Pose reported = math::from_ur_pose(state.cartesian_info->tcp_pose);
  EXPECT_LT(math::position_distance(fk, reported), 1e-5);
  EXPECT_LT(math::rotation_distance(fk, reported), 1e-5);
}

TEST_F(FirstRobotState, ReEncodesByteForByte) {
  std::vector<std::uint8_t> out(4096);
  const auto n = encode_robot_state(state, state.version, out);
  ASSERT_TRUE(n.ok()) << n.error().what;
  out.resize(*n);
  EXPECT_EQ(out, bytes);
}

TEST_F(FirstRobotState, TruncationAndCorruptionGiveErrorsWithOffsets) {
  // Cut anywhere: an error, never a crash; the length check names offset 0.
  for (std::size_t cut = 0; cut < bytes.size(); cut += 37) {
    RobotStatePacket s;
    EXPECT_FALSE(decode_robot_state(Bytes{bytes.data(), cut}, s).ok()) << cut;
  }
  // A consistent packet whose joint-data sub-package claims to run past the end.
  std::vector<std::uint8_t> bad = bytes;
  ByteWriter w{MutableBytes{bad}.subspan(52, 4)};
  w.write(std::uint32_t{5000});
  RobotStatePacket s;
  Status st = decode_robot_state(bad, s);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().offset, 52U);
  EXPECT_EQ(st.error().what, "sub-package length past the end of the packet");
  // Joint data shorter than its layout (and the rest re-split accordingly).
  bad = bytes;
  ByteWriter w2{MutableBytes{bad}.subspan(52, 4)};
  w2.write(std::uint32_t{200});
  st = decode_robot_state(bad, s);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().offset, 57U);
  EXPECT_EQ(st.error().what, "joint data shorter than 251 bytes");
  // A sub-package length below its own header.
  bad = bytes;
  ByteWriter w3{MutableBytes{bad}.subspan(303, 4)};
  w3.write(std::uint32_t{2});
  st = decode_robot_state(bad, s);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().offset, 303U);
  // A robot mode boolean that is neither 0 nor 1 (would not re-encode as sent).
  bad = bytes;
  bad[18] = 0xF9;  // is_real_robot_connected, after the 8-byte timestamp at 10
  st = decode_robot_state(bad, s);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error(), (WireError{"boolean other than 0 or 1", 18}));
  // Not a ROBOT_STATE.
  bad = bytes;
  bad[4] = 20;
  st = decode_robot_state(bad, s);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().offset, 4U);
}

// Robot mode data is read as one block; a bad boolean deep in it, after a good decode into the
// same packet, is still named at its own byte, and of two the first one.
TEST_F(FirstRobotState, TheFirstBadRobotModeBooleanIsNamedAtItsByte) {
  std::vector<std::uint8_t> bad = bytes;
  bad[22] = 2;     // protective_stopped (booleans from 18 on, after the timestamp at 10)
  bad[24] = 0xFF;  // program_paused
  const Status st = decode_robot_state(bad, state);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error(), (WireError{"boolean other than 0 or 1", 22}));
  RobotStatePacket fresh;
  EXPECT_EQ(decode_robot_state(bad, fresh).error(), st.error());
  // And the packet decodes as before once the bytes are good again.
  ASSERT_TRUE(decode_robot_state(bytes, state).ok());
  RobotStatePacket again;
  ASSERT_TRUE(decode_robot_state(bytes, again).ok());
  EXPECT_EQ(state, again);
}

TEST(RobotStateCodec, LongerKnownSubPackagesAreDecodedAndTheirTailKept) {
  RobotStatePacket s;
  s.cartesian_info = CartesianInfo{{1, 2, 3, 4, 5, 6}, {0, 0, 0.1, 0, 0, 0}};
  std::vector<std::uint8_t> out(512);
  auto n = encode_robot_state(s, PrimaryVersion::v3_5_plus, out);
  ASSERT_TRUE(n.ok());
  ASSERT_EQ(*n, 5U + 101U);
  // Newer firmware appends 8 bytes to cartesian info: patch sublen and packet length.
  out.resize(*n);
  out.insert(out.end(), {1, 2, 3, 4, 5, 6, 7, 8});
  ByteWriter w{out};
  w.write(static_cast<std::uint32_t>(out.size()));
  w.write(std::uint8_t{16});
  w.write(std::uint32_t{109});
  RobotStatePacket decoded;
  ASSERT_TRUE(decode_robot_state(out, decoded).ok());
  EXPECT_EQ(decoded.cartesian_info, s.cartesian_info);
  EXPECT_EQ(decoded.opaque_bytes(0).size(), 8U);
  std::vector<std::uint8_t> again(512);
  n = encode_robot_state(decoded, decoded.version, again);
  ASSERT_TRUE(n.ok());
  again.resize(*n);
  EXPECT_EQ(again, out);
}

TEST(RobotStateCodec, DecodingIntoAReusedPacketEqualsDecodingIntoAFreshOne) {
  const std::vector<std::uint8_t> first = read_fixture("ur5e-ursim-5.8-first-robot-state.bin");
  RobotStatePacket small;
  small.cartesian_info = CartesianInfo{{1, 2, 3, 4, 5, 6}, {0, 0, 0.1, 0, 0, 0}};
  std::vector<std::uint8_t> second(512);
  const auto n = encode_robot_state(small, PrimaryVersion::v3_5_plus, second);
  ASSERT_TRUE(n.ok());
  second.resize(*n);
  std::vector<std::uint8_t> truncated_joints = first;
  truncated_joints.resize(200);  // inside the joint data
  ByteWriter{truncated_joints}.write(static_cast<std::uint32_t>(truncated_joints.size()));

  const std::vector<std::uint8_t>& reduced = second;
  const std::vector<std::uint8_t>& broken = truncated_joints;
  for (const std::vector<std::uint8_t>* next : {&reduced, &broken, &first}) {
    auto reused = std::make_unique<RobotStatePacket>();
    ASSERT_TRUE(decode_robot_state(first, *reused).ok());
    auto fresh = std::make_unique<RobotStatePacket>();
    const Status a = decode_robot_state(*next, *reused);
    const Status b = decode_robot_state(*next, *fresh);
    EXPECT_EQ(a.ok(), b.ok());
    EXPECT_EQ(a.error(), b.error());
    EXPECT_TRUE(*reused == *fresh) << "next packet of " << next->size() << " bytes";
  }
}

TEST(RobotStateCodec, EverySubPackageRoundTripsInEveryVersion) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> d(-5, 5);
  auto vec = [&] {
    std::array<double, 6> v{};
    for (double& x : v) x = d(rng);
    return v;
  };
  for (PrimaryVersion version :
       {PrimaryVersion::v1_x, PrimaryVersion::v3_0, PrimaryVersion::v3_2, PrimaryVersion::v3_5_plus}) {
    RobotStatePacket s;
    RobotModeData mode;
    mode.timestamp = rng();
    mode.power_on = true;
    mode.program_running = true;
    mode.robot_mode = 7;
    mode.target_speed_fraction = 0.5;
    if (version != PrimaryVersion::v1_x) {
      mode.control_mode = 1;
      mode.speed_scaling = 0.25;
    }
    if (version == PrimaryVersion::v3_2 || version == PrimaryVersion::v3_5_plus) {
      mode.target_speed_fraction_limit = 1.0;
    }
    if (version == PrimaryVersion::v3_5_plus) mode.reserved = 9;
    s.robot_mode_data = mode;
    JointData joints;
    joints.q_actual = vec();
    joints.q_target = vec();
    joints.qd_actual = vec();
    joints.current_A = {1.5F, 2, 3, 4, 5, 6};
    joints.voltage_V = {48, 48, 48, 48, 48, 48};
    joints.motor_temperature_C = {30, 31, 32, 33, 34, 35.5F};
    joints.micro_temperature_C = {40, 41, 42, 43, 44, 45};
    joints.joint_mode = {253, 253, 253, 253, 253, 255};
    s.joint_data = joints;
    s.tool_data = ToolData{1, 0, 0.5, 0.25, 24.0F, 12, 0.1F, 33.0F, 253};
    s.cartesian_info = CartesianInfo{vec(), version == PrimaryVersion::v1_x ? std::array<double, 6>{} : vec()};
    KinematicsInfo kin;
    kin.checksum = {1, 2, 3, 4, 5, 0xFFFFFFFFU};
    kin.dh_theta = vec();
    kin.dh_a = vec();
    kin.dh_d = vec();
    kin.dh_alpha = vec();
    kin.calibration_status = 2;
    s.kinematics_info = kin;
    ConfigurationData cfg;
    cfg.joint_min_rad = vec();
    cfg.joint_max_rad = vec();
    cfg.joint_max_speed_radps = vec();
    cfg.joint_max_acceleration_radps2 = vec();
    cfg.v_joint_default = 1.05;
    cfg.a_joint_default = 1.4;
    cfg.v_tool_default = 0.25;
    cfg.a_tool_default = 1.2;
    cfg.eq_radius_m = 0.1;
    cfg.dh_a = vec();
    cfg.dh_d = vec();
    cfg.dh_alpha = vec();
    cfg.dh_theta = vec();
    cfg.masterboard_version = 6;
    cfg.controller_box_type = 4;
    cfg.robot_type = 1;
    cfg.robot_subtype = 3;
    s.configuration_data = cfg;

    std::vector<std::uint8_t> out(4096);
    const auto n = encode_robot_state(s, version, out);
    ASSERT_TRUE(n.ok());
    out.resize(*n);
    EXPECT_EQ(*n, 5 + robot_mode_data_length(version) + kJointDataLength + cartesian_info_length(version) +
                      kKinematicsInfoLength + kToolDataLength + kConfigurationDataLength);
    RobotStatePacket decoded;
    const Status st = decode_robot_state(out, decoded);
    ASSERT_TRUE(st.ok()) << st.error().what;
    EXPECT_EQ(decoded.version, version);
    EXPECT_EQ(decoded.robot_mode_data, s.robot_mode_data) << to_string(version);
    EXPECT_EQ(decoded.joint_data, s.joint_data);
    EXPECT_EQ(decoded.tool_data, s.tool_data);
    EXPECT_EQ(decoded.cartesian_info, s.cartesian_info);
    EXPECT_EQ(decoded.kinematics_info, s.kinematics_info);
    EXPECT_EQ(decoded.configuration_data, s.configuration_data);
    EXPECT_EQ(decoded.sub_package_count, 6U);
  }
}

TEST(RobotStateCodec, OpaqueSubPackagesReplayInOrder) {
  RobotStatePacket s;
  s.joint_data = JointData{};
  const std::array<std::uint8_t, 3> masterboard{1, 2, 3};
  ASSERT_TRUE(s.add_opaque(static_cast<std::uint8_t>(RobotStateSubtype::joint_data), {}));
  ASSERT_TRUE(s.add_opaque(static_cast<std::uint8_t>(RobotStateSubtype::masterboard_data), masterboard));
  std::vector<std::uint8_t> out(1024);
  const auto n = encode_robot_state(s, PrimaryVersion::v3_5_plus, out);
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(*n, 5U + 251U + 8U);
  EXPECT_EQ(out[5 + 251 + 4], 3);  // subtype of the opaque one
  EXPECT_EQ(out[5 + 251 + 7], 3);  // its last payload byte
  // An order that names a known sub-package which is absent is refused.
  RobotStatePacket broken;
  ASSERT_TRUE(broken.add_opaque(static_cast<std::uint8_t>(RobotStateSubtype::cartesian_info), {}));
  EXPECT_FALSE(encode_robot_state(broken, PrimaryVersion::v3_5_plus, out).ok());
}

// ---- one generation per packet: decode then encode gives the bytes back ----------------

// Appends one sub-package `sublen | subtype | payload` to a packet under construction.
void append_sub_package(std::vector<std::uint8_t>& packet, std::uint8_t subtype,
                        const std::vector<std::uint8_t>& payload) {
  std::array<std::uint8_t, 5> header{};
  ByteWriter w{header};
  w.write(static_cast<std::uint32_t>(payload.size() + 5));
  w.write(subtype);
  packet.insert(packet.end(), header.begin(), header.end());
  packet.insert(packet.end(), payload.begin(), payload.end());
}

// A ROBOT_STATE of the given sub-packages, header and length included.
std::vector<std::uint8_t> robot_state_of(const std::vector<std::pair<std::uint8_t, std::vector<std::uint8_t>>>& subs) {
  std::vector<std::uint8_t> packet(5);
  for (const auto& [subtype, payload] : subs) append_sub_package(packet, subtype, payload);
  ByteWriter w{packet};
  w.write(static_cast<std::uint32_t>(packet.size()));
  w.write(static_cast<std::uint8_t>(PrimaryPacketType::robot_state));
  return packet;
}

// Payload bytes 0, 1, 2, ... (all-zero robot mode booleans come first only where asked).
std::vector<std::uint8_t> counting_payload(std::size_t n, std::uint8_t first = 0) {
  std::vector<std::uint8_t> payload(n);
  for (std::size_t i = 0; i < n; ++i) payload[i] = static_cast<std::uint8_t>(first + i);
  return payload;
}

// A robot mode data payload of `length - 5` bytes whose booleans are valid (0/1).
std::vector<std::uint8_t> robot_mode_payload(std::size_t sublen) {
  std::vector<std::uint8_t> payload(sublen - 5, 0);
  payload[7] = 0x12;  // timestamp
  payload[10] = 1;    // power on
  payload[15] = 7;    // robot mode: running
  return payload;
}

std::vector<std::uint8_t> re_encoded(const RobotStatePacket& state) {
  std::vector<std::uint8_t> out(70000);
  const auto n = encode_robot_state(state, state.version, out);
  EXPECT_TRUE(n.ok()) << (n.ok() ? "" : n.error().what);
  out.resize(n.ok() ? *n : 0);
  return out;
}

std::string decode_error(const std::vector<std::uint8_t>& bytes) {
  RobotStatePacket s;
  const Status st = decode_robot_state(bytes, s);
  return st.ok() ? "decoded" : std::string(st.error().what) + " at " + std::to_string(st.error().offset);
}

// The fuzzer's finding (issue 19): a 1.x robot mode data beside a cartesian info of 101 bytes
// or more. Cartesian info used to be read with the 3.x layout (pose + TCP offset) and written
// with the packet's 1.x layout (pose only), so the offset bytes were lost and every further
// round shortened the sub-package again.
TEST(RobotStateFuzzFindings, Every1xNotFixedPointInputReEncodesByteForByte) {
  const std::filesystem::path dir =
      std::filesystem::path(URTELEOP_TEST_DATA_DIR) / "fuzz" / "primary-1x-not-fixed-point";
  std::vector<std::filesystem::path> inputs;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) inputs.push_back(entry.path());
  std::sort(inputs.begin(), inputs.end());
  ASSERT_EQ(inputs.size(), 19U) << dir;
  for (const auto& path : inputs) {
    std::ifstream in(path, std::ios::binary);
    const std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    ASSERT_EQ(bytes.size(), 510U) << path;
    auto state = std::make_unique<RobotStatePacket>();
    const Status st = decode_robot_state(bytes, *state);
    ASSERT_TRUE(st.ok()) << path << ": " << st.error().what << " at " << st.error().offset;
    EXPECT_EQ(state->version, PrimaryVersion::v1_x) << path;
    const std::vector<std::uint8_t> first = re_encoded(*state);
    EXPECT_EQ(first, bytes) << path;
    auto again = std::make_unique<RobotStatePacket>();
    ASSERT_TRUE(decode_robot_state(first, *again).ok()) << path;
    EXPECT_EQ(re_encoded(*again), first) << path;
  }
}

TEST(RobotStateCodec, OneXCartesianInfoLongerThan53BytesKeepsTheRestOpaque) {
  // Pose only on 1.x: 48 bytes of pose, then 48 more that must not be taken for a TCP offset.
  std::vector<std::uint8_t> cartesian(96, 0);
  ByteWriter w{cartesian};
  for (double x : {0.1, 0.2, 0.3, 1.0, 2.0, 3.0}) w.write(x);
  for (double x : {9.0, 9.0, 9.0, 9.0, 9.0, 9.0}) w.write(x);
  const auto bytes = robot_state_of({{0, robot_mode_payload(29)}, {4, cartesian}});
  RobotStatePacket state;
  const Status st = decode_robot_state(bytes, state);
  ASSERT_TRUE(st.ok()) << st.error().what;
  EXPECT_EQ(state.version, PrimaryVersion::v1_x);
  ASSERT_TRUE(state.cartesian_info);
  EXPECT_EQ(state.cartesian_info->tcp_pose, (std::array<double, 6>{0.1, 0.2, 0.3, 1.0, 2.0, 3.0}));
  EXPECT_EQ(state.cartesian_info->tcp_offset, (std::array<double, 6>{}));
  EXPECT_EQ(state.opaque_bytes(1).size(), 48U);
  EXPECT_EQ(re_encoded(state), bytes);
}

TEST(RobotStateCodec, CartesianInfoShorterThanThe3xLayoutIsAnErrorIn3xPackets) {
  for (std::size_t robot_mode_length : {38U, 46U, 47U, 60U}) {
    const auto bytes = robot_state_of({{0, robot_mode_payload(robot_mode_length)}, {4, counting_payload(48)}});
    EXPECT_EQ(decode_error(bytes),
              "cartesian info shorter than 101 bytes (3.0+ layout) at " + std::to_string(5 + robot_mode_length + 5))
        << robot_mode_length;
  }
}

TEST(RobotStateCodec, RobotModeDataAfterCartesianInfoStillSetsTheGeneration) {
  // A 1.x pose-only cartesian info first, robot mode data last: one generation for both.
  const auto bytes = robot_state_of({{4, counting_payload(48)}, {0, robot_mode_payload(29)}});
  RobotStatePacket state;
  ASSERT_TRUE(decode_robot_state(bytes, state).ok());
  EXPECT_EQ(state.version, PrimaryVersion::v1_x);
  EXPECT_EQ(re_encoded(state), bytes);
  // The same cartesian info before a 3.5 robot mode data is too short for that generation.
  EXPECT_EQ(decode_error(robot_state_of({{4, counting_payload(48)}, {0, robot_mode_payload(47)}})),
            "cartesian info shorter than 101 bytes (3.0+ layout) at 10");
}

TEST(RobotStateCodec, WithoutRobotModeDataTheCartesianInfoLengthSetsTheGeneration) {
  for (std::size_t payload : {48U, 95U}) {
    const auto bytes = robot_state_of({{4, counting_payload(payload)}});
    RobotStatePacket state;
    ASSERT_TRUE(decode_robot_state(bytes, state).ok()) << payload;
    EXPECT_EQ(state.version, PrimaryVersion::v1_x);
    EXPECT_EQ(re_encoded(state), bytes);
  }
  const auto bytes = robot_state_of({{4, counting_payload(96)}});
  RobotStatePacket state;
  ASSERT_TRUE(decode_robot_state(bytes, state).ok());
  EXPECT_EQ(state.version, PrimaryVersion::v3_5_plus);
  EXPECT_EQ(re_encoded(state), bytes);
}

// Seeded property: sub-packages of every generation and length, spliced in random order with
// random tails; whatever decodes must re-encode to exactly the bytes it came from.
TEST(RobotStateCodec, EveryAcceptedSplicedPacketReEncodesByteForByte) {
  std::mt19937_64 rng(19);
  const std::array<std::size_t, 5> robot_mode_lengths{29, 38, 46, 47, 52};
  const std::array<std::size_t, 5> cartesian_lengths{53, 77, 101, 149, 251};
  std::size_t decoded = 0;
  std::size_t mixed = 0;
  for (int round = 0; round < 2000; ++round) {
    std::vector<std::pair<std::uint8_t, std::vector<std::uint8_t>>> subs;
    const std::size_t robot_mode_length = robot_mode_lengths[rng() % 5];
    const std::size_t cartesian_length = cartesian_lengths[rng() % 5];
    if (rng() % 8 != 0) subs.emplace_back(0, robot_mode_payload(robot_mode_length));
    if (rng() % 8 != 0) subs.emplace_back(4, counting_payload(cartesian_length - 5, 3));
    if (rng() % 2 != 0) subs.emplace_back(1, counting_payload(kJointDataLength - 5 + rng() % 9));
    if (rng() % 2 != 0) subs.emplace_back(2, std::vector<std::uint8_t>(kToolDataLength - 5 + rng() % 4, 1));
    if (rng() % 2 != 0) subs.emplace_back(3, counting_payload(rng() % 40));
    std::shuffle(subs.begin(), subs.end(), rng);
    const auto bytes = robot_state_of(subs);
    auto state = std::make_unique<RobotStatePacket>();
    if (!decode_robot_state(bytes, *state).ok()) continue;
    ++decoded;
    // The issue-19 family: a 1.x packet whose cartesian info is as long as a 3.x one.
    if (state->version == PrimaryVersion::v1_x && state->cartesian_info && cartesian_length >= 101) {
      ++mixed;
    }
    ASSERT_EQ(re_encoded(*state), bytes) << "round " << round;
  }
  EXPECT_GT(decoded, 500U);  // the property was exercised, not skipped
  EXPECT_GT(mixed, 20U);
}

// ---- ROBOT_MESSAGE ------------------------------------------------------------------------

TEST(RobotMessageCodec, DecodesTheRealVersionMessage) {
  const auto bytes = read_fixture("ur-5.24-version-message.bin");
  ASSERT_EQ(bytes.size(), 55U);
  const auto m = decode_robot_message(bytes);
  ASSERT_TRUE(m.ok()) << m.error().what;
  EXPECT_EQ(m->type, RobotMessageType::version);
  EXPECT_EQ(m->source, kVersionMessageSource);
  EXPECT_EQ(m->version.project_name, "URControl");
  EXPECT_EQ(m->version.major, 5);
  EXPECT_EQ(m->version.minor, 24);
  EXPECT_EQ(m->version.bugfix, 0);
  EXPECT_EQ(m->version.build, 0);
  EXPECT_EQ(m->version.build_date, "04-10-2025, 00:25:33");
  std::vector<std::uint8_t> out(64);
  const auto n = encode_robot_message(*m, out);
  ASSERT_TRUE(n.ok());
  out.resize(*n);
  EXPECT_EQ(out, bytes);
}

std::vector<std::uint8_t> round_trip(const RobotMessage& m, RobotMessage& decoded) {
  std::vector<std::uint8_t> out(512);
  const auto n = encode_robot_message(m, out);
  EXPECT_TRUE(n.ok());
  out.resize(n.ok() ? *n : 0);
  EXPECT_TRUE(decode_robot_message(out, decoded).ok());
  return out;
}

TEST(RobotMessageCodec, KeyTextErrorCodeAndRuntimeExceptionRoundTrip) {
  RobotMessage d;
  auto bytes = round_trip(RobotMessage::make_key(123, 12, 0, 0, kProgramStartedTitle, "prog"), d);
  EXPECT_EQ(d.type, RobotMessageType::key);
  EXPECT_EQ(d.title, "PROGRAM_XXX_STARTED");
  EXPECT_EQ(d.text, "prog");
  EXPECT_EQ(d.timestamp, 123U);
  EXPECT_EQ(d.source, 12);
  // Literal layout: len | 20 | ts8 | src | 7 | code4 | arg4 | titlelen | title | text
  ASSERT_EQ(bytes.size(), 5U + 8 + 1 + 1 + 4 + 4 + 1 + 19 + 4);
  EXPECT_EQ(bytes[4], 20);
  EXPECT_EQ(bytes[14], 7);
  EXPECT_EQ(bytes[23], 19);

  bytes = round_trip(RobotMessage::make_runtime_exception(5, -2, 3, 14, "syntax_error_on_line"), d);
  EXPECT_EQ(d.type, RobotMessageType::runtime_exception);
  EXPECT_EQ(d.line, 3);
  EXPECT_EQ(d.column, 14);
  EXPECT_EQ(d.text, "syntax_error_on_line");

  // Decoded text is a view into the packet bytes: keep them alive while reading it.
  bytes = round_trip(RobotMessage::make_text(1, 0, "hello"), d);
  EXPECT_EQ(d.type, RobotMessageType::text);
  EXPECT_EQ(d.text, "hello");

  RobotMessage err;
  err.type = RobotMessageType::error_code;
  err.code = 209;
  err.argument = 3;
  err.report_level = 2;
  err.data_type = 1;
  err.data = 77;
  err.text = "protective stop";
  bytes = round_trip(err, d);
  EXPECT_EQ(d.code, 209);
  EXPECT_EQ(d.argument, 3);
  EXPECT_EQ(d.report_level, 2);
  EXPECT_EQ(d.data_type, 1);
  EXPECT_EQ(d.data, 77U);
  EXPECT_EQ(d.text, "protective stop");
}

TEST(RobotMessageCodec, BadLengthsAreErrors) {
  RobotMessage d;
  auto bytes = round_trip(RobotMessage::make_key(1, 1, 0, 0, "TITLE", ""), d);
  bytes[23] = 200;  // title length past the end
  const auto r = decode_robot_message(bytes);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().offset, 23U);
  bytes.resize(12);
  EXPECT_FALSE(decode_robot_message(bytes).ok());
  EXPECT_FALSE(decode_primary_header(Bytes{bytes.data(), 4}).ok());
}

}  // namespace
}  // namespace urteleop::ur
