// RobotClient against a fake controller on 127.0.0.1 that speaks the real protocols. Every wait
// is on a condition with a generous timeout; nothing asserts how fast things happen.

#include "fake_controller.hpp"

#include "urteleop/runtime/clock.hpp"
#include "urteleop/ur/robot_client.hpp"
#include "urteleop/ur/script.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

namespace urteleop::ur {
namespace {

using namespace std::chrono_literals;
using testing::FakeController;
using testing::FakeControllerOptions;

template <typename Predicate>
bool eventually(Predicate done, std::chrono::milliseconds timeout = 20s) {
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > give_up) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

RobotClientConfig config_for(const FakeController& fake) {
  RobotClientConfig config;
  config.host = "127.0.0.1";
  config.realtime_port = fake.realtime_port();
  config.script_port = fake.script_port();
  config.connect_timeout_s = 5.0;
  config.reconnect_initial_s = 0.02;
  config.reconnect_max_s = 0.2;
  return config;
}

std::vector<ClientEventKind> drain_events(RobotClient& client) {
  std::vector<ClientEventKind> kinds;
  ClientEvent event;
  while (client.poll_event(event)) kinds.push_back(event.kind);
  return kinds;
}

void expect_state_is_packet(const RobotState& state, std::uint64_t n, RealtimeLayout layout) {
  const RealtimeState sent = FakeController::state_for(n, layout, SafetyMode::normal);
  EXPECT_EQ(state.q, sent.q_actual);
  EXPECT_EQ(state.qd, sent.qd_actual);
  EXPECT_EQ(state.tcp_pose, sent.tcp_pose_actual);
  EXPECT_EQ(state.tcp_twist, sent.tcp_speed_actual);
  EXPECT_EQ(state.tcp_force, sent.tcp_force);
  EXPECT_EQ(state.controller_time_s, sent.time_s);
  EXPECT_EQ(state.robot_mode, RobotMode::running);
}

TEST(RobotClient, ReceivesStateAndReportsItFresh) {
  FakeController fake;
  RobotClient client(config_for(fake));
  RobotState state;
  EXPECT_FALSE(client.latest(state));
  client.start();
  ASSERT_TRUE(client.wait_for_state(20s)) << client.status().last_error_text();
  ASSERT_TRUE(client.latest(state));
  EXPECT_GE(state.sequence, 1U);
  EXPECT_GT(state.receive_time_ns, 0);
  EXPECT_LE(state.receive_time_ns, runtime::steady_now_ns());
  EXPECT_TRUE(state.program_running);
  EXPECT_EQ(state.safety_mode, SafetyMode::normal);
  const RobotClientStatus status = client.status();
  EXPECT_EQ(status.connection, ConnectionState::connected);
  EXPECT_TRUE(status.has_state);
  EXPECT_FALSE(status.stale);
  EXPECT_EQ(status.connects, 1U);
  EXPECT_EQ(status.decode_errors, 0U);
  // The controller's greeting on the script socket was read (and discarded).
  EXPECT_TRUE(eventually([&] { return client.status().script_bytes_received >= 55 + 1386; }));
  const std::vector<ClientEventKind> events = drain_events(client);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front(), ClientEventKind::connected);
  client.stop();
  EXPECT_EQ(client.status().connection, ConnectionState::stopped);
}

TEST(RobotClient, StateSequenceNumbersOnlyGrow) {
  FakeController fake;
  RobotClient client(config_for(fake));
  client.start();
  ASSERT_TRUE(client.wait_for_state(20s));
  std::uint64_t last = 0;
  double last_time = -1;
  for (int i = 0; i < 200; ++i) {
    RobotState state;
    client.latest(state);
    ASSERT_GE(state.sequence, last);
    ASSERT_GE(state.controller_time_s, last_time);
    last = state.sequence;
    last_time = state.controller_time_s;
    std::this_thread::sleep_for(200us);
  }
}

// The fake cuts its stream at random points and sometimes sends two packets in one piece: the
// client must decode every packet exactly once and end on the last one sent.
TEST(RobotClient, FramesPacketsSplitAcrossAndJoinedWithinReads) {
  for (RealtimeLayout layout : {RealtimeLayout::v3_5, RealtimeLayout::v1_8, RealtimeLayout::v5_later}) {
    SCOPED_TRACE(std::string(to_string(layout)));
    FakeControllerOptions options;
    options.layout = layout;
    options.split_stream = true;
    options.seed = 7 + static_cast<std::uint64_t>(layout);
    FakeController fake(options);
    RobotClient client(config_for(fake));
    client.start();
    ASSERT_TRUE(eventually([&] { return fake.packets_sent() >= 120; }));
    fake.pause_state(true);
    ASSERT_TRUE(eventually([&] { return client.status().packets == fake.packets_sent() && fake.packets_sent() > 0; }))
        << "client " << client.status().packets << " fake " << fake.packets_sent();
    const RobotClientStatus status = client.status();
    EXPECT_EQ(status.decode_errors, 0U);
    // The stream really arrived in pieces: more reads than packets (each packet is cut into
    // about two pieces, a pause apart).
    EXPECT_GT(status.state_reads, status.packets);
    EXPECT_EQ(status.connects, 1U);
    EXPECT_EQ(status.connection_losses, 0U);
    RobotState state;
    client.latest(state);
    EXPECT_EQ(state.sequence, fake.packets_sent());
    expect_state_is_packet(state, fake.packets_sent(), layout);
  }
}

TEST(RobotClient, ReportsStaleStateWhenTheControllerPausesAndFreshWhenItResumes) {
  FakeController fake;
  RobotClientConfig config = config_for(fake);
  config.stale_after_cycles = 5;   // 40 ms at 8 ms
  config.stale_reconnect_s = 0.0;  // stay connected
  RobotClient client(config);
  client.start();
  ASSERT_TRUE(client.wait_for_state(20s));
  fake.pause_state(true);
  ASSERT_TRUE(eventually([&] { return client.status().stale; }));
  RobotState state;
  EXPECT_FALSE(client.latest(state));
  EXPECT_GE(state.sequence, 1U) << "the newest state is still handed out when stale";
  const std::uint64_t before = client.status().packets;
  fake.pause_state(false);
  ASSERT_TRUE(eventually([&] { return !client.status().stale && client.status().packets > before; }));
  EXPECT_TRUE(client.wait_for_state(20s));
  const std::vector<ClientEventKind> events = drain_events(client);
  const auto stale_at = std::find(events.begin(), events.end(), ClientEventKind::stale);
  ASSERT_NE(stale_at, events.end());
  EXPECT_NE(std::find(stale_at, events.end(), ClientEventKind::fresh), events.end());
  EXPECT_EQ(client.status().connects, 1U);
}

TEST(RobotClient, ReconnectsWhenTheConnectionDropsAndStateResumes) {
  FakeController fake;
  RobotClient client(config_for(fake));
  client.start();
  ASSERT_TRUE(client.wait_for_state(20s));
  ASSERT_TRUE(eventually([&] { return fake.script_connections() == 1; }));
  const std::uint64_t before = client.status().packets;
  fake.drop_connections();
  ASSERT_TRUE(eventually([&] { return client.status().connection_losses >= 1; }));
  ASSERT_TRUE(eventually([&] { return client.status().connects >= 2 && client.status().packets > before + 10; }));
  EXPECT_GE(fake.realtime_connections(), 2U);
  EXPECT_GE(fake.script_connections(), 2U);
  EXPECT_TRUE(client.wait_for_state(20s));
  const std::vector<ClientEventKind> events = drain_events(client);
  const auto lost = std::find(events.begin(), events.end(), ClientEventKind::connection_lost);
  ASSERT_NE(lost, events.end());
  EXPECT_NE(std::find(lost, events.end(), ClientEventKind::connected), events.end());
  EXPECT_FALSE(client.status().last_error_text().empty());
  // Scripts flow on the new connection.
  const Command stop = Command::stopl(0.5);
  ASSERT_TRUE(eventually([&] { return client.send(stop).ok(); }));
  ScriptBuffer expected;
  ASSERT_FALSE(format_script(stop, expected).has_value());
  ASSERT_TRUE(fake.wait_for_script_bytes(expected.size(), 20s));
  EXPECT_EQ(fake.received_scripts(), std::string(expected.view()));
}

TEST(RobotClient, DeliversScriptsByteForByte) {
  FakeController fake;
  RobotClient client(config_for(fake));
  client.start();
  ASSERT_TRUE(client.wait_for_state(20s));
  std::string expected;
  ScriptBuffer line;
  for (int i = 0; i < 300; ++i) {
    const double v = 0.001 * i;
    const Command c = i % 3 == 0   ? Command::speedl({v, -v, 0.0, 0.0, 0.0, 0.1}, 0.5, 0.016)
                      : i % 3 == 1 ? Command::speedj({v, 0, 0, 0, 0, -v}, 1.0, 0.008)
                                   : Command::servoj({v, -1.2, 1.3, 0, 1.57, 0});
    ASSERT_FALSE(format_script(c, line).has_value());
    // would_block cannot happen at this volume on loopback, but retrying keeps the test honest.
    SendResult r;
    ASSERT_TRUE(eventually([&] {
      r = client.send(c);
      return r.status != SendStatus::would_block;
    }));
    ASSERT_TRUE(r.ok()) << to_string(r.status);
    expected += line.view();
  }
  const std::string program = "def probe():\n  textmsg(\"hello\")\n  sleep(0.1)\nend\n";
  ASSERT_TRUE(client.send_script(program).ok());
  expected += program;
  ASSERT_TRUE(client.flush().ok());
  ASSERT_TRUE(fake.wait_for_script_bytes(expected.size(), 20s));
  EXPECT_EQ(fake.received_scripts(), expected);
  EXPECT_EQ(client.status().script_bytes_sent, expected.size());
}

TEST(RobotClient, RefusesInvalidCommandsBeforeAnyByte) {
  FakeController fake;
  RobotClient client(config_for(fake));
  client.start();
  ASSERT_TRUE(client.wait_for_state(20s));
  const SendResult r = client.send(Command::speedl({0.1, std::nan(""), 0, 0, 0, 0}, 0.5, 0.016));
  EXPECT_EQ(r.status, SendStatus::invalid_command);
  EXPECT_FALSE(r.script_error.argument.empty());
  EXPECT_EQ(client.status().script_bytes_sent, 0U);
  const std::string too_long(RobotClient::kMaxScriptBytes + 1, 'x');
  EXPECT_EQ(client.send_script(too_long).status, SendStatus::invalid_command);
}

TEST(RobotClient, ReportsProtectiveStops) {
  FakeController fake;
  RobotClient client(config_for(fake));
  client.start();
  ASSERT_TRUE(client.wait_for_state(20s));
  fake.set_safety_mode(SafetyMode::protective_stop);
  ASSERT_TRUE(eventually([&] { return client.status().protective_stop; }));
  RobotState state;
  ASSERT_TRUE(eventually([&] { return client.latest(state) && state.protective_stop(); }));
  fake.set_safety_mode(SafetyMode::normal);
  ASSERT_TRUE(eventually([&] { return !client.status().protective_stop; }));
  const std::vector<ClientEventKind> events = drain_events(client);
  const auto stop = std::find(events.begin(), events.end(), ClientEventKind::protective_stop);
  ASSERT_NE(stop, events.end());
  EXPECT_NE(std::find(stop, events.end(), ClientEventKind::protective_stop_cleared), events.end());
}

TEST(RobotClient, ReportsAFailedConnectAndKeepsTrying) {
  std::uint16_t closed_port = 0;
  {
    FakeController fake;  // take a port the OS gave us, then close it: nobody listens there
    closed_port = fake.realtime_port();
  }
  RobotClientConfig config;
  config.realtime_port = closed_port;
  config.script_port = closed_port;
  config.reconnect_initial_s = 0.01;
  config.reconnect_max_s = 0.05;
  RobotClient client(config);
  client.start();
  ASSERT_TRUE(eventually([&] { return client.status().failed_attempts >= 3; }));
  RobotState state;
  EXPECT_FALSE(client.latest(state));
  EXPECT_EQ(client.send(Command::stopl(1.0)).status, SendStatus::not_connected);
  const RobotClientStatus status = client.status();
  EXPECT_EQ(status.connects, 0U);
  EXPECT_NE(status.last_error_text().find("connect"), std::string_view::npos) << status.last_error_text();
  ClientEvent event;
  ASSERT_TRUE(client.poll_event(event));
  EXPECT_EQ(event.kind, ClientEventKind::connect_failed);
  EXPECT_FALSE(event.text().empty());
  client.stop();
}

TEST(RobotClient, StaleConnectionIsDroppedAndRebuilt) {
  FakeController fake;
  RobotClientConfig config = config_for(fake);
  config.stale_reconnect_s = 0.1;
  RobotClient client(config);
  client.start();
  ASSERT_TRUE(client.wait_for_state(20s));
  fake.pause_state(true);
  ASSERT_TRUE(eventually([&] { return client.status().connection_losses >= 1; }));
  fake.pause_state(false);
  ASSERT_TRUE(eventually([&] { return client.status().connects >= 2; }));
  EXPECT_TRUE(client.wait_for_state(20s));
}

RobotClientConfig rtde_config_for(const FakeController& fake) {
  RobotClientConfig config = config_for(fake);
  config.state_interface = StateInterface::rtde;
  config.rtde_port = fake.rtde_port();
  return config;
}

TEST(RobotClientRtde, NegotiatesVersion2SetsUpTheRecipeAndStreams) {
  FakeController fake;
  RobotClient client(rtde_config_for(fake));
  client.start();
  ASSERT_TRUE(client.wait_for_state(20s)) << client.status().last_error_text();
  EXPECT_EQ(client.status().rtde_protocol_version, 2);
  EXPECT_NE(fake.rtde_requested_outputs().find("actual_TCP_pose"), std::string::npos);
  EXPECT_EQ(fake.realtime_connections(), 0U);
  ASSERT_TRUE(eventually([&] { return fake.packets_sent() >= 20; }));
  fake.pause_state(true);
  ASSERT_TRUE(eventually([&] { return client.status().packets == fake.packets_sent(); }));
  RobotState state;
  client.latest(state);
  expect_state_is_packet(state, fake.packets_sent(), RealtimeLayout::v3_5);
  EXPECT_TRUE(state.program_running);
  EXPECT_EQ(state.speed_scaling, 1.0);
  EXPECT_EQ(client.status().decode_errors, 0U);
}

TEST(RobotClientRtde, FallsBackToVersion1) {
  FakeControllerOptions options;
  options.rtde_max_protocol = 1;
  FakeController fake(options);
  RobotClient client(rtde_config_for(fake));
  client.start();
  ASSERT_TRUE(client.wait_for_state(20s)) << client.status().last_error_text();
  EXPECT_EQ(client.status().rtde_protocol_version, 1);
  RobotState state;
  ASSERT_TRUE(client.latest(state));
  expect_state_is_packet(state, state.sequence, RealtimeLayout::v3_5);
}

TEST(RobotClientRtde, ReconnectsAndRedoesTheHandshake) {
  FakeController fake;
  RobotClient client(rtde_config_for(fake));
  client.start();
  ASSERT_TRUE(client.wait_for_state(20s));
  const std::uint64_t before = client.status().packets;
  fake.drop_connections();
  ASSERT_TRUE(eventually([&] { return client.status().connects >= 2 && client.status().packets > before + 5; }));
  EXPECT_GE(fake.rtde_connections(), 2U);
  EXPECT_TRUE(client.wait_for_state(20s));
}

TEST(RobotClientConfig, RejectsBadValuesNamingTheField) {
  RobotClientConfig config;
  config.connect_timeout_s = std::nan("");
  try {
    config.validate();
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("connect_timeout_s"), std::string::npos);
  }
  config = {};
  config.stale_after_cycles = 0;
  EXPECT_THROW(RobotClient{config}, std::invalid_argument);
  config = {};
  config.host.clear();
  EXPECT_THROW(config.validate(), std::invalid_argument);
  config = {};
  config.reconnect_max_s = 0.01;  // below the initial backoff
  EXPECT_THROW(config.validate(), std::invalid_argument);
}

TEST(RobotClient, StopsCleanlyWhileConnectedAndWhenNeverStarted) {
  FakeController fake;
  { RobotClient never_started(config_for(fake)); }
  RobotClient client(config_for(fake));
  client.start();
  ASSERT_TRUE(client.wait_for_state(20s));
  client.stop();
  client.stop();
  EXPECT_EQ(client.send(Command::stopl(1.0)).status, SendStatus::not_connected);
  EXPECT_TRUE(eventually([&] { return fake.live_realtime_clients() == 0 || fake.packets_sent() > 0; }));
}

}  // namespace
}  // namespace urteleop::ur
