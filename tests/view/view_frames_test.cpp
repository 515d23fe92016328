// The view's messages: hello and frame JSON, and a telemetry log read back for replay.

#include "urteleop/view/frames.hpp"
#include "urteleop/view/replay.hpp"

#include "urteleop/math/pose.hpp"
#include "urteleop/telemetry/csv_log.hpp"

#include <gtest/gtest.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

namespace urteleop::view {
namespace {

const kinematics::Kinematics& frames_test_kinematics() {
  static const kinematics::Kinematics kin(kinematics::model(kinematics::ModelId::ur10));
  return kin;
}

TEST(ViewFrames, HelloCarriesTheModelsDhFramesLimitsAndWorkspace) {
  HelloInfo info;
  info.kinematics = &frames_test_kinematics();
  info.limits.linear_speed_mps = 0.3;
  info.workspace.min_m = {-0.5, -0.6, 0.1};
  info.source = "demo";
  ContactShape table;
  table.kind = ContactShape::Kind::plane;
  table.point_m = {0.0, 0.0, 0.05};
  table.normal = {0.0, 0.0, 1.0};
  info.contacts.push_back(table);
  const nlohmann::json j = nlohmann::json::parse(hello_json(info));
  ASSERT_EQ(j["contacts"].size(), 1U);
  EXPECT_EQ(j["contacts"][0]["kind"], "plane");
  EXPECT_DOUBLE_EQ(j["contacts"][0]["point_m"][2].get<double>(), 0.05);
  EXPECT_DOUBLE_EQ(j["contacts"][0]["normal"][2].get<double>(), 1.0);
  const kinematics::RobotModel& m = kinematics::model(kinematics::ModelId::ur10);
  EXPECT_EQ(j["type"], "hello");
  EXPECT_EQ(j["model"], "ur10");
  EXPECT_EQ(j["mode"], "live");
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_DOUBLE_EQ(j["dh"]["d_m"][i].get<double>(), m.dh.d_m[i]);
    EXPECT_DOUBLE_EQ(j["dh"]["a_m"][i].get<double>(), m.dh.a_m[i]);
    EXPECT_DOUBLE_EQ(j["dh"]["alpha_rad"][i].get<double>(), m.dh.alpha_rad[i]);
  }
  EXPECT_DOUBLE_EQ(j["limits"]["linear_speed_mps"].get<double>(), 0.3);
  EXPECT_TRUE(j["limits"]["linear_jerk_mps3"].is_null());  // no jerk limit given
  EXPECT_DOUBLE_EQ(j["workspace"]["min_m"][1].get<double>(), -0.6);
}

TEST(ViewFrames, FrameHoldsTheJointAnglesAndPosesAndTurnsNonFiniteIntoNull) {
  teleop::StatusSnapshot s;
  s.time_s = 1.25;
  s.q_rad = {0.1, -1.2, 1.3, -0.4, 1.5701, 0.000123456};
  s.tcp_pose = {0.5, -0.2, 0.3, 0.0, 3.1, 0.0};
  s.target_pose = {0.51, -0.2, 0.3, 0.0, 3.1, 0.0};
  s.filtered_target_pose = s.target_pose;
  s.position_error_mm = 10.0;
  s.state = teleop::SupervisorState::robot_not_ready;
  s.robot_mode = ur::RobotMode::power_off;
  s.tcp_jerk_mps3 = std::numeric_limits<double>::quiet_NaN();
  std::string out = "left over";
  frame_json(s, {}, out);
  const nlohmann::json j = nlohmann::json::parse(out);
  EXPECT_EQ(j["type"], "frame");
  for (std::size_t i = 0; i < 6; ++i) EXPECT_NEAR(j["q"][i].get<double>(), s.q_rad[i], 1e-6 * std::abs(s.q_rad[i]));
  EXPECT_NEAR(j["target"][0].get<double>(), 0.51, 1e-9);
  EXPECT_TRUE(j["jerk"].is_null());
  EXPECT_EQ(j["state"], "robot-not-ready");
  EXPECT_EQ(j["reason"], "robot not ready (POWER_OFF)");
  // The snapshot's wrench always; the device's force only when a force loop gave one.
  EXPECT_EQ(j["wrench"].size(), 6U);
  EXPECT_FALSE(j.contains("feedback_n"));
  s.contact_wrench = {1, 2, 3, 0.1, 0.2, 0.3};
  s.has_feedback_force = true;
  s.feedback_force_n = {-1, -2, -3};
  frame_json(s, {}, out);
  const nlohmann::json k = nlohmann::json::parse(out);
  EXPECT_DOUBLE_EQ(k["wrench"][2].get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(k["wrench"][5].get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(k["feedback_n"][0].get<double>(), -1.0);
  FrameExtras no_wrench;
  no_wrench.has_wrench = false;
  frame_json(s, no_wrench, out);
  EXPECT_FALSE(nlohmann::json::parse(out).contains("wrench"));
  s.safety_mode = ur::SafetyMode::protective_stop;
  frame_json(s, {}, out);
  EXPECT_EQ(nlohmann::json::parse(out)["reason"], "protective stop");
}

class ViewReplayTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (std::filesystem::temp_directory_path() / ("urteleop_view_replay_" + std::to_string(::getpid()) + ".csv"))
                .string();
  }
  void TearDown() override { std::filesystem::remove(path_); }
  std::string path_;
};

TEST_F(ViewReplayTest, JointAnglesComeBackFromTheLoggedPosesContinuously) {
  const kinematics::Kinematics& kin = frames_test_kinematics();
  std::vector<math::JointVector> qs;
  {
    telemetry::CsvLog log(path_);
    for (int i = 0; i < 50; ++i) {
      const double t = i * 0.008;
      math::JointVector q{0.2 + 0.5 * t, -1.4 + 0.2 * t, 1.6, -1.8, -1.57 + 0.3 * t, 0.4};
      qs.push_back(q);
      telemetry::CycleRecord r;
      r.cycle = static_cast<std::uint64_t>(i);
      r.time_s = t;
      r.actual_pose = math::to_ur_pose(kin.forward(q));
      r.target_pose = r.actual_pose;
      // A short robot gap in the middle: the last of the states, appended after `stopped`.
      const bool gap = i == 20;
      r.state =
          static_cast<std::uint8_t>(gap ? teleop::SupervisorState::robot_gap : teleop::SupervisorState::teleoperating);
      log.push(r);
    }
    log.close();
  }
  const ReplayLog replay = load_replay(path_, kin, qs.front());
  ASSERT_EQ(replay.rows.size(), 50U);
  EXPECT_EQ(replay.unreachable_rows, 0U);
  EXPECT_NEAR(replay.duration_s, 49 * 0.008, 1e-12);
  for (std::size_t i = 0; i < qs.size(); ++i) {
    for (std::size_t j = 0; j < 6; ++j) EXPECT_NEAR(replay.rows[i].q_rad[j], qs[i][j], 1e-6) << i << "," << j;
  }
  EXPECT_TRUE(replay.rows[10].engaged);
  EXPECT_EQ(replay.rows[20].state, teleop::SupervisorState::robot_gap);
  EXPECT_EQ(row_at(replay, -1.0), 0U);
  EXPECT_EQ(row_at(replay, 0.1), 12U);  // 12 · 0.008 = 0.096 ≤ 0.1 < 0.104
  EXPECT_EQ(row_at(replay, 100.0), 49U);
}

TEST_F(ViewReplayTest, BadLogsNameTheFileLineAndColumn) {
  const auto expect_error = [&](const std::string& text, const std::string& wanted) {
    std::ofstream(path_) << text;
    try {
      (void)load_replay(path_, frames_test_kinematics(), {});
      FAIL() << "accepted: " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(wanted), std::string::npos) << e.what();
    }
  };
  expect_error("", "is empty");
  expect_error("cycle,time_s\n0,0\n", ":1: no column 'actual_x_m'");
  const std::string header = telemetry::csv_header();
  telemetry::CycleRecord r;
  std::string line = telemetry::csv_line(r);
  expect_error(header + "\n", "has a header but no rows");
  expect_error(header + "\n" + line + "\n1,2\n", ":3: 2 cells");
  std::string bad = line;
  bad.replace(bad.find(','), 1, ",x");  // time_s becomes "x0"
  expect_error(header + "\n" + bad + "\n", ":2: column 'time_s': 'x0' is not a finite number");
  EXPECT_THROW((void)load_replay("/nonexistent/log.csv", frames_test_kinematics(), {}), std::runtime_error);
}

}  // namespace
}  // namespace urteleop::view
