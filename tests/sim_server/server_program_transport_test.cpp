// The program transport end to end against the simulator over loopback: RobotClient uploads
// urteleop's control program once, the program reports ready, every mode streams as RTDE data
// packages (one per state package, as a control cycle does), the program's echo tells which
// set-point it applied, stale set-points and a silent client stop the arm, stop() ends the
// program, controller errors arrive as events, and a restarted simulator gets no motion until
// the program is uploaded again.

#include "server_test_client.hpp"

#include "urteleop/runtime/clock.hpp"
#include "urteleop/ur/control_program.hpp"
#include "urteleop/ur/robot_client.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <thread>

namespace urteleop::sim {
namespace {

using testing::loopback_config;
using testing::wait_until;

// The functional tests give the streaming thread room: under a sanitizer it is several times
// slower than the controller, and on a loaded two-core machine a 500 Hz stream misses 20 ms now
// and then (seen under ctest -j2 beside a build). The stale stop and the watchdog have their own
// tests below, with their own settings.
constexpr int kProgramTransportExtrapolation = 50;
constexpr double kProgramTransportWatchdogHz = 2.0;

ur::RobotClientConfig program_client_config(const SimServer& server) {
  ur::RobotClientConfig config{};
  config.host = "127.0.0.1";
  config.script_port = server.port(ServerPort::primary);  // where the controller's errors are heard
  config.rtde_port = server.port(ServerPort::rtde);
  config.state_interface = ur::StateInterface::rtde;
  config.transport = ur::Transport::program;
  config.controller_period_s = server.cycle_period_s();
  config.rtde_frequency_hz = 1.0 / server.cycle_period_s();
  config.stale_after_cycles = 1000;  // a loaded test machine must not make state look stale
  config.stale_reconnect_s = 0.0;
  config.reconnect_initial_s = 0.05;
  config.reconnect_max_s = 0.2;
  config.program.extrapolate_cycles = kProgramTransportExtrapolation;
  config.program.watchdog_min_hz = kProgramTransportWatchdogHz;
  return config;
}

ur::ProgramStatus status_of(const ur::RobotState& s) { return static_cast<ur::ProgramStatus>(s.program_status); }

// A control cycle's rhythm: wait for the next state package, then send one command.
struct ProgramStreamer {
  ur::RobotClient& client;
  ur::RobotState state{};

  bool next_state() {
    const std::uint64_t after = state.sequence;
    return wait_until([&] { return client.latest(state) && state.sequence > after; }, 5000);
  }
  /// Streams `command` for `cycles` state packages; false when a state or a send failed.
  bool stream(const ur::Command& command, int cycles) {
    for (int i = 0; i < cycles; ++i) {
      if (!next_state()) return false;
      const ur::SendResult sent = client.send(command);
      if (!sent.ok()) {
        ADD_FAILURE() << "send: " << ur::to_string(sent.status) << " at cycle " << i << " (last error: "
                      << client.status().last_error_text() << ")";
        return false;
      }
    }
    return true;
  }
};

// The text of the first program_error event whose text contains `part`, within the usual timeout.
std::string program_error_with(ur::RobotClient& client, std::string_view part) {
  std::string text;
  (void)wait_until([&] {
    ur::ClientEvent event;
    while (client.poll_event(event)) {
      if (event.kind == ur::ClientEventKind::program_error && event.text().find(part) != std::string_view::npos) {
        text = std::string(event.text());
      }
    }
    return !text.empty();
  });
  return text;
}

bool started_with_state(ur::RobotClient& client) {
  client.start();
  return client.wait_for_state(std::chrono::seconds(10));
}

bool connect_and_engage(ur::RobotClient& client) {
  if (!started_with_state(client)) return false;
  if (!client.upload_program().ok()) return false;
  return client.wait_for_program(std::chrono::seconds(10));
}

double max_abs(const std::array<double, 6>& v, std::size_t from = 0, std::size_t to = 6) {
  double m = 0;
  for (std::size_t i = from; i < to; ++i) m = std::max(m, std::abs(v[i]));
  return m;
}

class ProgramTransport : public ::testing::TestWithParam<ControllerSeries> {};

TEST_P(ProgramTransport, UploadsOnceAndStreamsSpeedlSpeedjServojAndStop) {
  SimServer server{loopback_config(GetParam())};
  server.start();
  ur::RobotClient client{program_client_config(server)};
  ASSERT_TRUE(connect_and_engage(client)) << client.status().last_error_text();
  ProgramStreamer streamer{client};
  ASSERT_TRUE(streamer.next_state());
  EXPECT_EQ(status_of(streamer.state), ur::ProgramStatus::ready);
  const ur::RobotState start = streamer.state;

  // speedl along +x: the arm moves, and the program echoes the sequences it applied.
  ASSERT_TRUE(streamer.stream(ur::Command::speedl({0.05, 0, 0, 0, 0, 0}, 0.5, 0.008), 150));
  ASSERT_TRUE(streamer.next_state());
  EXPECT_NEAR(streamer.state.tcp_twist[0], 0.05, 0.005);
  EXPECT_NEAR(max_abs(streamer.state.tcp_twist, 1, 6), 0.0, 1e-3);
  EXPECT_GT(streamer.state.tcp_pose[0], start.tcp_pose[0] + 0.005);
  const std::int32_t last_sent = client.status().last_setpoint_sequence;
  EXPECT_GT(streamer.state.applied_sequence, 0);
  EXPECT_LE(streamer.state.applied_sequence, last_sent);
  EXPECT_GE(streamer.state.applied_sequence, last_sent - kProgramTransportExtrapolation);

  // speedj on the base joint only.
  ASSERT_TRUE(streamer.stream(ur::Command::speedj({0.2, 0, 0, 0, 0, 0}, 2.0), 150));
  ASSERT_TRUE(streamer.next_state());
  EXPECT_NEAR(streamer.state.qd[0], 0.2, 0.02);
  EXPECT_NEAR(max_abs(streamer.state.qd, 1, 6), 0.0, 1e-3);

  // stopj (sent every cycle, as a stopped control cycle does, which also feeds the RTDE
  // watchdog): the arm comes to rest and the program waits for the next motion set-point.
  ASSERT_TRUE(streamer.stream(ur::Command::stopj(4.0), 100));
  ASSERT_TRUE(streamer.next_state());
  EXPECT_EQ(status_of(streamer.state), ur::ProgramStatus::stopped);
  EXPECT_LT(max_abs(streamer.state.qd), 1e-9);
  EXPECT_TRUE(streamer.state.program_running);

  // servoj towards a target 0.1 rad away on the wrist: the arm gets there.
  std::array<double, 6> target = streamer.state.q;
  target[5] += 0.1;
  ASSERT_TRUE(streamer.stream(ur::Command::servoj(target, server.cycle_period_s(), 0.1, 300), 400));
  ASSERT_TRUE(streamer.next_state());
  EXPECT_NEAR(streamer.state.q[5], target[5], 0.01);
  // Still executing set-points. The package after the last send may show the cycle that had no
  // fresh one yet (extrapolating): a 500 Hz stream from a test thread under a sanitizer on a loaded
  // machine is late by a cycle now and then (seen in a clean-clone ASan run).
  const ur::ProgramStatus after_servoj = status_of(streamer.state);
  EXPECT_TRUE(after_servoj == ur::ProgramStatus::streaming || after_servoj == ur::ProgramStatus::extrapolating)
      << ur::to_string(after_servoj);

  // One program, compiled once: nothing else reached the script port.
  const auto scripts = server.received_scripts();
  ASSERT_EQ(scripts.size(), 1U);
  EXPECT_TRUE(scripts.front().text.starts_with("def urteleop_control():"));
  EXPECT_TRUE(scripts.front().accepted);
  EXPECT_EQ(client.status().program_uploads, 1U);
  EXPECT_EQ(client.status().program_errors, 0U) << client.status().last_error_text();
  client.stop();
}

TEST_P(ProgramTransport, StaleSetpointsAreExtrapolatedThenTheArmStopsAndTheProgramEnds) {
  SimServer server{loopback_config(GetParam())};
  server.start();
  ur::RobotClientConfig config = program_client_config(server);
  config.program.watchdog_min_hz = 1.0;  // the program's own check acts first
  ur::RobotClient client{config};
  ASSERT_TRUE(connect_and_engage(client)) << client.status().last_error_text();
  ProgramStreamer streamer{client};
  ASSERT_TRUE(streamer.stream(ur::Command::speedl({0.05, 0, 0, 0, 0, 0}, 0.5, 0.008), 150));

  // The client freezes (sends nothing): the program reports extrapolation, then the stop.
  bool saw_extrapolation = false;
  ASSERT_TRUE(wait_until([&] {
    if (!client.latest(streamer.state)) return false;
    saw_extrapolation = saw_extrapolation || status_of(streamer.state) == ur::ProgramStatus::extrapolating;
    return status_of(streamer.state) == ur::ProgramStatus::stale_stop;
  }));
  EXPECT_TRUE(saw_extrapolation);
  EXPECT_TRUE(wait_until([&] { return client.latest(streamer.state) && !streamer.state.program_running; }));
  EXPECT_TRUE(wait_until([&] { return client.latest(streamer.state) && max_abs(streamer.state.tcp_twist) < 1e-9; }));
  // No motion without the program: a send says so instead of pretending.
  EXPECT_EQ(client.send(ur::Command::speedl({0.05, 0, 0, 0, 0, 0}, 0.5)).status, ur::SendStatus::program_not_running);
  client.stop();
}

TEST_P(ProgramTransport, TheRtdeWatchdogStopsTheProgramWhenPackagesStopAndTheClientHearsWhy) {
  SimServer server{loopback_config(GetParam())};
  server.start();
  ur::RobotClientConfig config = program_client_config(server);
  config.program.extrapolate_cycles = 100;  // longer than the watchdog's 0.1 s at both rates
  config.program.watchdog_min_hz = 10.0;
  ur::RobotClient client{config};
  ASSERT_TRUE(connect_and_engage(client)) << client.status().last_error_text();
  ProgramStreamer streamer{client};
  ASSERT_TRUE(streamer.stream(ur::Command::speedj({0.1, 0, 0, 0, 0, 0}, 2.0), 50));
  ASSERT_TRUE(wait_until([&] { return client.latest(streamer.state) && !streamer.state.program_running; }));
  EXPECT_NE(status_of(streamer.state), ur::ProgramStatus::stale_stop);  // the watchdog, not the program
  EXPECT_FALSE(program_error_with(client, "RTDE watchdog").empty());
  EXPECT_GE(client.status().program_errors, 1U);
  client.stop();
}

TEST_P(ProgramTransport, StopEndsTheProgramWithTheArmAtRest) {
  SimServer server{loopback_config(GetParam())};
  server.start();
  ur::RobotClient client{program_client_config(server)};
  ASSERT_TRUE(connect_and_engage(client)) << client.status().last_error_text();
  ProgramStreamer streamer{client};
  ASSERT_TRUE(streamer.stream(ur::Command::speedj({0.1, 0, 0, 0, 0, 0}, 2.0), 50));
  EXPECT_TRUE(client.end_program(std::chrono::seconds(5)));
  EXPECT_TRUE(client.latest(streamer.state));
  EXPECT_EQ(status_of(streamer.state), ur::ProgramStatus::exited);
  EXPECT_FALSE(server.latest_state().program_running);
  EXPECT_TRUE(wait_until([&] { return max_abs(server.latest_state().actual.qd_radps) < 1e-9; }));
  client.stop();
}

TEST_P(ProgramTransport, AControllerErrorOnTheScriptPortIsAnEvent) {
  SimServer server{loopback_config(GetParam())};
  server.start();
  ur::RobotClient client{program_client_config(server)};
  ASSERT_TRUE(started_with_state(client));
  ASSERT_TRUE(client.send_script("def broken():\n  no_such_function(1)\nend\n").ok());
  const std::string text = program_error_with(client, "");
  ASSERT_FALSE(text.empty());
  EXPECT_NE(text.find("no_such_function"), std::string::npos) << text;
  EXPECT_NE(text.find("line 2"), std::string::npos) << text;
  client.stop();
}

TEST_P(ProgramTransport, ARestartedSimulatorGetsNoMotionUntilTheProgramIsUploadedAgain) {
  ServerConfig server_config = loopback_config(GetParam());
  std::optional<SimServer> server;
  server.emplace(server_config);
  server->start();
  const ur::RobotClientConfig config = program_client_config(*server);
  // The restarted simulator listens where the first one did.
  server_config.ports[ServerPort::primary] = server->port(ServerPort::primary);
  server_config.ports[ServerPort::rtde] = server->port(ServerPort::rtde);
  ur::RobotClient client{config};
  ASSERT_TRUE(connect_and_engage(client)) << client.status().last_error_text();
  ProgramStreamer streamer{client};
  ASSERT_TRUE(streamer.stream(ur::Command::speedj({0.1, 0, 0, 0, 0, 0}, 2.0), 30));

  server.reset();
  server.emplace(server_config);
  server->start();
  ASSERT_TRUE(wait_until([&] { return client.status().connects >= 2 && client.latest(streamer.state); }, 10000));
  EXPECT_FALSE(streamer.state.program_running);
  EXPECT_EQ(status_of(streamer.state), ur::ProgramStatus::not_running);
  const std::array<double, 6> q_before = streamer.state.q;
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(streamer.next_state());
    EXPECT_EQ(client.send(ur::Command::speedj({0.1, 0, 0, 0, 0, 0}, 2.0)).status, ur::SendStatus::program_not_running);
  }
  ASSERT_TRUE(streamer.next_state());
  for (std::size_t j = 0; j < 6; ++j) EXPECT_EQ(streamer.state.q[j], q_before[j]);
  EXPECT_TRUE(server->received_scripts().empty());

  // Re-engaging uploads the program again; then set-points move the arm.
  ASSERT_TRUE(client.upload_program().ok());
  ASSERT_TRUE(client.wait_for_program(std::chrono::seconds(10)));
  ASSERT_TRUE(streamer.stream(ur::Command::speedj({0.1, 0, 0, 0, 0, 0}, 2.0), 100));
  ASSERT_TRUE(streamer.next_state());
  EXPECT_GT(streamer.state.q[0], q_before[0] + 0.01);
  EXPECT_EQ(client.status().program_uploads, 2U);
  client.stop();
}

TEST_P(ProgramTransport, AControlThreadCanWaitForTheNextStatePackageWithADeadline) {
  SimServer server{loopback_config(GetParam())};
  server.start();
  ur::RobotClient client{program_client_config(server)};
  ASSERT_TRUE(started_with_state(client));
  ur::RobotState s;
  ASSERT_TRUE(client.latest(s));
  const std::int64_t far = runtime::steady_now_ns() + runtime::s_to_ns(5.0);
  EXPECT_GT(client.wait_for_state_after(s.sequence, far), s.sequence);  // the next package wakes it
  // Nothing newer than a sequence far ahead: it returns at the deadline, not before.
  const std::int64_t start = runtime::steady_now_ns();
  const std::int64_t deadline = start + 20'000'000;
  EXPECT_LE(client.wait_for_state_after(s.sequence + 1'000'000, deadline), s.sequence + 1'000'000);
  EXPECT_GE(runtime::steady_now_ns(), deadline);
  client.stop();
}

std::string program_series_name(const ::testing::TestParamInfo<ControllerSeries>& info) {
  return info.param == ControllerSeries::cb3 ? "cb3" : "e_series";
}

INSTANTIATE_TEST_SUITE_P(BothSeries, ProgramTransport,
                         ::testing::Values(ControllerSeries::cb3, ControllerSeries::e_series), program_series_name);

}  // namespace
}  // namespace urteleop::sim
