// ROBOT_STATE sub-packages 3 and 7–12 (masterboard, force mode, additional info, calibration,
// safety, tool communication, tool mode): decoded into fields from a real URSim 5.8 capture,
// re-encoded byte for byte, and kept whole as bytes where their layout does not fit.

#include "urteleop/ur/primary.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace urteleop::ur {
namespace {

std::vector<std::uint8_t> capture() {
  std::ifstream in(std::string(URTELEOP_TEST_DATA_DIR) + "/primary/ur5e-ursim-5.8-first-robot-state.bin",
                   std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(RobotStateLaterSubPackages, TheCapturesSubPackagesDecodeIntoFields) {
  const std::vector<std::uint8_t> bytes = capture();
  ASSERT_EQ(bytes.size(), 1386U);
  RobotStatePacket s;
  ASSERT_TRUE(decode_robot_state(bytes, s).ok());
  ASSERT_TRUE(s.masterboard_data && s.force_mode_data && s.additional_info && s.calibration_data && s.safety_data &&
              s.tool_communication_info && s.tool_mode_info);
  EXPECT_EQ(s.masterboard_data->masterboard_temperature_C, 24.0F);
  EXPECT_EQ(s.masterboard_data->robot_voltage_48V, 48.0F);
  EXPECT_EQ(s.masterboard_data->safety_mode, 1);  // normal
  EXPECT_EQ(s.masterboard_data->euromap67_installed, 0);
  EXPECT_NEAR(s.masterboard_data->analog_output0, 0.004, 1e-9);  // a float 0.004, widened
  EXPECT_GT(s.force_mode_data->robot_dexterity, 0.0);
  EXPECT_TRUE(s.additional_info->freedrive_button_enabled);
  EXPECT_EQ(s.calibration_data->fcal, (std::array<double, 6>{}));
  EXPECT_EQ(s.safety_data->word, 0x57F4285BU);
  EXPECT_FALSE(s.tool_communication_info->enabled);
  EXPECT_EQ(s.tool_communication_info->baud_rate, 115200);
  EXPECT_EQ(s.tool_communication_info->stop_bits, 1);
  EXPECT_EQ(s.tool_communication_info->rx_idle_chars, 1.5F);
  EXPECT_EQ(s.tool_communication_info->tx_idle_chars, 3.5F);
  EXPECT_EQ(s.tool_mode_info->digital_output_mode0, 1);
  // What 5.x appends past the common layout stays as bytes: 7 after the masterboard's fields
  // (the same safety word first), 1 after the additional info.
  for (std::size_t i = 0; i < s.sub_package_count; ++i) {
    if (s.order[i].subtype == 3) {
      ASSERT_EQ(s.order[i].opaque_length, 7U);
      EXPECT_EQ(s.opaque_bytes(i)[0], 0x57);
    }
    if (s.order[i].subtype == 8) {
      EXPECT_EQ(s.order[i].opaque_length, 1U);
    }
    if (s.order[i].subtype == 11) {
      EXPECT_EQ(s.order[i].opaque_length, 0U);
    }
  }
  std::vector<std::uint8_t> again(2048);
  const auto n = encode_robot_state(s, s.version, again);
  ASSERT_TRUE(n.ok());
  again.resize(*n);
  EXPECT_EQ(again, bytes);
}

TEST(RobotStateLaterSubPackages, LayoutsThatDoNotFitStayWholeAsBytes) {
  // A 1.x-sized masterboard (too short for the layout) and an additional info whose flag is not
  // a boolean: both kept opaque, and the packet re-encodes exactly.
  std::vector<std::uint8_t> packet{0, 0, 0, 0, 16};
  const auto sub = [&](std::uint8_t type, std::vector<std::uint8_t> payload) {
    const auto n = static_cast<std::uint32_t>(payload.size() + 5);
    packet.insert(packet.end(), {static_cast<std::uint8_t>(n >> 24U), static_cast<std::uint8_t>(n >> 16U),
                                 static_cast<std::uint8_t>(n >> 8U), static_cast<std::uint8_t>(n), type});
    packet.insert(packet.end(), payload.begin(), payload.end());
  };
  sub(3, std::vector<std::uint8_t>(40, 7));
  sub(8, {0, 2, 0});
  sub(12, {0, 1, 1});
  sub(12, {1, 1, 1});  // a second copy: kept, not decoded
  const auto length = static_cast<std::uint32_t>(packet.size());
  ByteWriter{packet}.write(length);
  RobotStatePacket s;
  const Status st = decode_robot_state(packet, s);
  ASSERT_TRUE(st.ok()) << st.error().what;
  EXPECT_FALSE(s.masterboard_data);
  EXPECT_FALSE(s.additional_info);
  ASSERT_TRUE(s.tool_mode_info);
  EXPECT_EQ(s.tool_mode_info->output_mode, 0);
  std::vector<std::uint8_t> again(512);
  const auto n = encode_robot_state(s, s.version, again);
  ASSERT_TRUE(n.ok());
  again.resize(*n);
  EXPECT_EQ(again, packet);
}

TEST(RobotStateLaterSubPackages, AMasterboardWithEuromapCarriesItsBlock) {
  RobotStatePacket s;
  MasterboardData& m = s.masterboard_data.emplace();
  m.euromap67_installed = 1;
  m.euromap67_input_bits = 0xA5;
  m.euromap67_voltage_24V = 24.0F;
  std::vector<std::uint8_t> bytes(512);
  const auto n = encode_robot_state(s, PrimaryVersion::v3_5_plus, bytes);
  ASSERT_TRUE(n.ok());
  bytes.resize(*n);
  EXPECT_EQ(*n, 5U + kMasterboardDataMinLength + 16U);
  RobotStatePacket back;
  ASSERT_TRUE(decode_robot_state(bytes, back).ok());
  EXPECT_EQ(back.masterboard_data, s.masterboard_data);
}

}  // namespace
}  // namespace urteleop::ur
