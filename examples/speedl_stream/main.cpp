// Streams speedl to a UR controller with ur::RobotClient for one second, then stops with stopl.
//
//   speedl_stream HOST [SCRIPT_PORT [REALTIME_PORT]]   a controller (30002 and 30003 by default)
//   speedl_stream [--sim]                              the simulator, in this process, on loopback
//
// With a real arm: clear the space around it first. It moves 2 cm up along the base z axis.
#include <urteleop/sim/server/server.hpp>
#include <urteleop/ur/command.hpp>
#include <urteleop/ur/robot_client.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>

int main(int argc, char** argv) {
  using namespace urteleop;
  using namespace std::chrono_literals;
  const bool use_sim = argc < 2 || std::string(argv[1]) == "--sim";

  ur::RobotClientConfig config;  // realtime state (30003), scripts on the secondary port (30002)
  std::unique_ptr<sim::SimServer> server;
  if (use_sim) {
    sim::ServerConfig sim_config;
    sim_config.host = "127.0.0.1";
    sim_config.ports = sim::ServerPorts::ephemeral();  // any free ports
    server = std::make_unique<sim::SimServer>(sim_config);
    server->start();
    config.script_port = server->port(sim::ServerPort::secondary);
    config.realtime_port = server->port(sim::ServerPort::realtime);
  } else {
    config.host = argv[1];
    if (argc > 2) config.script_port = static_cast<std::uint16_t>(std::atoi(argv[2]));
    if (argc > 3) config.realtime_port = static_cast<std::uint16_t>(std::atoi(argv[3]));
  }

  ur::RobotClient robot(config);
  robot.start();
  if (!robot.wait_for_state(5s)) {
    std::fprintf(stderr, "speedl_stream: no state from %s:%u within 5 s\n", config.host.c_str(),
                 static_cast<unsigned>(config.realtime_port));
    return 1;
  }
  ur::RobotState start;
  robot.latest(start);

  // 125 Hz for 1 s, each command valid for two periods: should the stream stop, so does the arm.
  const double period_s = 0.008;
  const std::array<double, 6> twist{0.0, 0.0, 0.02, 0.0, 0.0, 0.0};  // m/s, rad/s, base frame
  auto next = std::chrono::steady_clock::now();
  int failures = 0;
  for (int i = 0; i < 125; ++i) {
    if (!robot.send(ur::Command::speedl(twist, 0.5, 2 * period_s)).ok()) ++failures;
    next += std::chrono::microseconds(8000);
    std::this_thread::sleep_until(next);
  }
  robot.send(ur::Command::stopl(0.5));
  std::this_thread::sleep_for(500ms);  // 0.5 m/s² from 2 cm/s: stopped within 40 ms

  ur::RobotState end;
  robot.latest(end);
  robot.stop();
  const double moved_mm = 1000.0 * std::hypot(end.tcp_pose[0] - start.tcp_pose[0], end.tcp_pose[1] - start.tcp_pose[1],
                                              end.tcp_pose[2] - start.tcp_pose[2]);
  const double speed = std::hypot(end.tcp_twist[0], end.tcp_twist[1], end.tcp_twist[2]);
  std::printf("speedl_stream: %s, 125 speedl + stopl (%d not sent), TCP moved %.1f mm, now %.4f m/s\n",
              use_sim ? "simulator" : config.host.c_str(), failures, moved_mm, speed);
  // About 2 cm: 1 s at 2 cm/s less the ramps. A simulator run that did not move is a failure.
  if (use_sim && !(moved_mm > 10.0 && moved_mm < 30.0 && speed < 1e-3)) return 1;
  return failures == 0 ? 0 : 1;
}
