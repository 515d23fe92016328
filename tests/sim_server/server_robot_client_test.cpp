// ur::RobotClient drives the simulator over loopback: connect, state arrives (realtime and
// RTDE), streamed speedl moves the arm, and the arm comes to rest when the stream stops.

#include "server_test_client.hpp"

#include "urteleop/ur/command.hpp"
#include "urteleop/ur/robot_client.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

namespace urteleop::sim {
namespace {

using testing::loopback_config;
using testing::wait_until;

ur::RobotClientConfig client_config(const SimServer& server, ur::StateInterface interface) {
  ur::RobotClientConfig config{};
  config.host = "127.0.0.1";
  config.script_port = server.port(ServerPort::secondary);
  config.realtime_port = server.port(ServerPort::realtime);
  config.rtde_port = server.port(ServerPort::rtde);
  config.state_interface = interface;
  config.controller_period_s = server.cycle_period_s();
  config.stale_reconnect_s = 0.0;  // a loaded test machine must not make the client reconnect
  return config;
}

double norm3(const std::array<double, 6>& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

TEST(ServerRobotClient, StreamedSpeedlMovesTheArmAndStateArrives) {
  SimServer server{loopback_config()};
  server.start();
  ur::RobotClient client{client_config(server, ur::StateInterface::realtime)};
  client.start();
  ASSERT_TRUE(client.wait_for_state(std::chrono::seconds(10)));
  ur::RobotState start{};
  ASSERT_TRUE(client.latest(start));
  EXPECT_EQ(start.robot_mode, ur::RobotMode::running);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_NEAR(start.q[i], server.config().controller.initial_q_rad[i], 1e-6);

  // Stream speedl at about 125 Hz until the arm is seen moving along +x, as a teleoperation
  // loop does; each command replaces the last.
  const ur::Command speedl = ur::Command::speedl({0.05, 0, 0, 0, 0, 0}, 0.5, 0.1);
  ur::RobotState now{};
  bool moving = false;
  for (int i = 0; i < 2000 && !moving; ++i) {
    EXPECT_TRUE(client.send(speedl).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(8));
    moving = client.latest(now) && now.tcp_twist[0] > 0.04;
  }
  ASSERT_TRUE(moving);
  EXPECT_GT(now.tcp_pose[0], start.tcp_pose[0]);
  EXPECT_NEAR(now.tcp_twist[1], 0.0, 1e-3);

  // Nothing more is sent: the last speedl's t runs out and the arm decelerates to rest.
  EXPECT_TRUE(wait_until([&] { return client.latest(now) && norm3(now.tcp_twist) < 1e-9 && now.sequence > 0; }));
  EXPECT_GT(now.tcp_pose[0], start.tcp_pose[0] + 0.001);

  const auto scripts = server.received_scripts();
  ASSERT_FALSE(scripts.empty());
  EXPECT_EQ(scripts.front().port, ServerPort::secondary);
  EXPECT_TRUE(scripts.front().text.starts_with("speedl(")) << scripts.front().text;
  for (const auto& s : scripts) EXPECT_TRUE(!s.handled || s.accepted) << s.text;
  client.stop();
}

TEST(ServerRobotClient, StateOverRtdeMatchesTheController) {
  SimServer server{loopback_config(ControllerSeries::e_series)};
  server.start();
  ur::RobotClientConfig config = client_config(server, ur::StateInterface::rtde);
  config.rtde_frequency_hz = 500.0;
  ur::RobotClient client{config};
  client.start();
  ASSERT_TRUE(client.wait_for_state(std::chrono::seconds(10)));
  EXPECT_EQ(client.status().rtde_protocol_version, 2);
  ASSERT_TRUE(client.send(ur::Command::speedj({0.2, 0, 0, 0, 0, 0}, 1.0, 0.5)).ok());
  ur::RobotState state{};
  EXPECT_TRUE(wait_until([&] { return client.latest(state) && state.qd[0] > 0.1; }));
  EXPECT_LE(state.qd[0], 0.2 + 1e-6);  // never beyond the commanded speed
  EXPECT_GT(state.controller_time_s, 0.0);
  client.stop();
}

// Issue 10, item 6: `sim --delay-every 5 --delay 0.05` delivers every fifth cycle's packets
// late, after newer ones. The client drops what is older than the newest state it published
// and counts it, so the control cycle never sees the controller's clock go backwards.
TEST(ServerRobotClient, PacketsOlderThanTheNewestAreDroppedAndCounted) {
  for (const ur::StateInterface interface : {ur::StateInterface::realtime, ur::StateInterface::rtde}) {
    SCOPED_TRACE(interface == ur::StateInterface::rtde ? "rtde" : "realtime");
    ServerConfig config = loopback_config();
    config.faults.delay_state.every_n = 5;
    config.faults.delay_s = 0.05;
    SimServer server{config};
    server.start();
    ur::RobotClient client{client_config(server, interface)};
    client.start();
    ASSERT_TRUE(client.wait_for_state(std::chrono::seconds(10)));
    ur::RobotState state{};
    double newest = -1.0;
    std::uint64_t backwards = 0;
    std::uint64_t last_sequence = 0;
    EXPECT_TRUE(wait_until([&] {
      if (client.latest(state) && state.sequence != last_sequence) {
        last_sequence = state.sequence;
        if (state.controller_time_s < newest) ++backwards;
        newest = std::max(newest, state.controller_time_s);
      }
      return client.status().out_of_order >= 10;
    }));
    EXPECT_EQ(backwards, 0U);
    client.stop();
  }
}

TEST(ServerRobotClient, TheContactWrenchReachesRobotStateOverRealtimeAndRtde) {
  // The arm at rest with its TCP sphere 2 mm into a table: a steady wrench on both interfaces.
  ServerConfig config = loopback_config();
  const double tcp_z = ControllerModel{config.controller}.state().tcp_pose_actual[2];
  ContactEnvironment& env = config.controller.contact;
  env.tcp_radius_m = 0.01;
  env.planes[0] = ContactPlane{math::Vec3::UnitZ(), tcp_z - 0.008, ContactMaterial{1.0e4, 0.0}};
  env.plane_count = 1;
  const double expected_n = 1.0e4 * 0.002 * env.arm_stiffness_npm / (env.arm_stiffness_npm + 1.0e4);
  SimServer server{config};
  server.start();
  for (const ur::StateInterface interface : {ur::StateInterface::realtime, ur::StateInterface::rtde}) {
    ur::RobotClient client{client_config(server, interface)};
    client.start();
    ASSERT_TRUE(client.wait_for_state(std::chrono::seconds(10)));
    ur::RobotState state{};
    ASSERT_TRUE(client.latest(state));
    EXPECT_NEAR(state.tcp_force[2], expected_n, 1e-6);
    EXPECT_NEAR(norm3(state.tcp_force) - std::abs(state.tcp_force[2]), 0.0, 1e-9);
    // The reported TCP is held out of the table by the deflection.
    EXPECT_GT(state.tcp_pose[2], tcp_z);
    client.stop();
  }
}

}  // namespace
}  // namespace urteleop::sim
