// `urteleop run` against faults, through the real binary (issue 10): a robot that goes away,
// device timings that used to keep a thread asleep past its stop, and the configuration and
// command-line values that used to be accepted or refused without saying where.

#include "child_process.hpp"
#include "cli_runner.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using namespace std::chrono_literals;
using urteleop::testing::ChildProcess;
using urteleop::testing::closed_port;
using urteleop::testing::run_cli;

std::string safety_temp_file(const std::string& name, const std::string& text) {
  const std::string path = "/tmp/urteleop-safety-" + std::to_string(::getpid()) + "-" + name;
  std::ofstream(path) << text;
  return path;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// A recording: `times` rows at rest, one per time.
std::string recording(const std::vector<std::string>& times) {
  std::string text =
      "time_s,x_m,y_m,z_m,rx_rad,ry_rad,rz_rad,vx_mps,vy_mps,vz_mps,wx_radps,wy_radps,wz_radps,"
      "buttons,valid\n";
  // The clutch (button 1) held throughout: a run that never engaged would exit 1.
  for (const std::string& t : times) text += t + ",0,0,0,0,0,0,0,0,0,0,0,0,1,1\n";
  return text;
}

// `urteleop sim` in its own process on ports the system chose, and a run configuration that
// points at it (the run does not own it, so the test can kill or freeze it under the run).
struct SeparateSim {
  ChildProcess process{{"sim", "--dashboard-port", "0", "--primary-port", "0", "--secondary-port", "0",
                        "--realtime-port", "0", "--rtde-port", "0", "--duration", "120"}};
  std::map<std::string, std::string> ports;
  std::string config;

  bool start(const std::string& name) {
    if (!process.wait_for_text("rtde 127.0.0.1:", 20s)) return false;
    const std::regex line{R"((\w+) 127\.0\.0\.1:([0-9]+))"};
    for (std::sregex_iterator m(process.out().begin(), process.out().end(), line), end; m != end; ++m) {
      ports[(*m)[1].str()] = (*m)[2].str();
    }
    if (!ports.count("primary") || !ports.count("realtime") || !ports.count("rtde")) return false;
    // The default (program) transport: state over RTDE, the program uploaded on the primary port.
    config = safety_temp_file(name, "robot:\n  host: 127.0.0.1\n  script_port: " + ports["primary"] +
                                        "\n  realtime_port: " + ports["realtime"] + "\n  rtde_port: " + ports["rtde"] +
                                        "\n");
    return true;
  }
  ~SeparateSim() {
    if (!config.empty()) std::remove(config.c_str());
  }
};

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t count = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++count;
  return count;
}

// Item 3: killing the simulator under a run used to leave it running silently to --duration
// (forever with 0) and exiting 0.
TEST(RunSafety, ALostRobotEndsTheRunAtOnceWithOneLineAndStatus1) {
  SeparateSim sim;
  ASSERT_TRUE(sim.start("lost.yaml")) << sim.process.out() << sim.process.err();
  ChildProcess run({"run", "--config", sim.config, "--duration", "0", "--device", "scripted:random,duration=100"});
  ASSERT_TRUE(run.wait_for_text("teleoperating", 20s, true)) << run.err();
  std::this_thread::sleep_for(300ms);
  ASSERT_TRUE(run.running()) << run.err();

  sim.process.signal(SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  const std::optional<int> status = run.wait_exit(10s);
  const double took_s = seconds_since(killed);
  ASSERT_TRUE(status.has_value()) << "run still going 10 s after the robot went away: " << run.err();
  EXPECT_EQ(*status, 1) << run.err();
  EXPECT_LT(took_s, 3.0);
  const std::string expected = "run: lost the robot at 127.0.0.1:" + sim.ports["rtde"] + ": connection closed after ";
  EXPECT_NE(run.err().find(expected), std::string::npos) << run.err();
  EXPECT_EQ(occurrences(run.err(), "lost the robot"), 1U) << run.err();
  EXPECT_NE(run.out().find("summary:"), std::string::npos) << run.out();
}

// Item 3, the silent kind: the connection stays up (the simulator is frozen) but no state comes.
TEST(RunSafety, ASilentRobotIsLostAfterTheStateTimeout) {
  SeparateSim sim;
  ASSERT_TRUE(sim.start("silent.yaml")) << sim.process.out() << sim.process.err();
  ChildProcess run({"run", "--config", sim.config, "--duration", "0"});
  ASSERT_TRUE(run.wait_for_text("teleoperating", 20s, true)) << run.err();
  std::this_thread::sleep_for(300ms);
  sim.process.signal(SIGSTOP);
  const auto frozen = std::chrono::steady_clock::now();
  const std::optional<int> status = run.wait_exit(10s);
  const double took_s = seconds_since(frozen);
  sim.process.signal(SIGKILL);
  ASSERT_TRUE(status.has_value()) << run.err();
  EXPECT_EQ(*status, 1) << run.err();
  EXPECT_GE(took_s, 0.4);  // the default state_timeout_s, 0.5 s, less scheduling noise
  EXPECT_LT(took_s, 3.0);
  EXPECT_NE(run.err().find("run: lost the robot at 127.0.0.1:" + sim.ports["rtde"] + ": no state for 0.50 s after "),
            std::string::npos)
      << run.err();
}

// Item 4: the device thread slept to the next row, an hour away, and the run waited for it.
TEST(RunSafety, AReplayWithAnHourLongGapEndsByItsDuration) {
  const std::string take = safety_temp_file("gap.csv", recording({"0", "0.001", "0.002", "3600"}));
  ChildProcess run({"run", "--sim", "--device", "replay:" + take, "--duration", "1"});
  const auto begin = std::chrono::steady_clock::now();
  const std::optional<int> status = run.wait_exit(15s);
  std::remove(take.c_str());
  ASSERT_TRUE(status.has_value()) << "still running 15 s into a 1 s run: " << run.err();
  EXPECT_EQ(*status, 0) << run.err();
  EXPECT_LT(seconds_since(begin), 10.0);
}

TEST(RunSafety, AReplayWithAnHourLongGapStopsOnSigint) {
  const std::string take = safety_temp_file("gap-int.csv", recording({"0", "0.001", "0.002", "3600"}));
  ChildProcess run({"run", "--sim", "--device", "replay:" + take, "--duration", "0"});
  ASSERT_TRUE(run.wait_for_text("teleoperating", 20s, true)) << run.err();
  std::this_thread::sleep_for(300ms);
  run.signal(SIGINT);
  const auto interrupted = std::chrono::steady_clock::now();
  const std::optional<int> status = run.wait_exit(10s);
  std::remove(take.c_str());
  ASSERT_TRUE(status.has_value()) << "SIGINT ignored for 10 s: " << run.err();
  EXPECT_EQ(*status, 0) << run.err();
  EXPECT_LT(seconds_since(interrupted), 2.0);
}

// Item 4: at the lowest rate, 1 Hz, Ctrl-C is not kept waiting for the next cycle.
TEST(RunSafety, TheLowestRateStopsOnSigintWithinHalfASecond) {
  ChildProcess run({"run", "--sim", "--rate", "1", "--duration", "0", "--device", "scripted:random,clutch=always"});
  ASSERT_TRUE(run.wait_for_text("teleoperating", 20s, true)) << run.err();
  std::this_thread::sleep_for(1300ms);  // between two cycles
  run.signal(SIGINT);
  const auto interrupted = std::chrono::steady_clock::now();
  const std::optional<int> status = run.wait_exit(10s);
  ASSERT_TRUE(status.has_value()) << run.err();
  EXPECT_EQ(*status, 0) << run.err();
  EXPECT_LT(seconds_since(interrupted), 0.5);
}

// Item 4: these were accepted and then hung.
TEST(RunSafety, DeviceAndControlRatesBelowOneHzAreRefused) {
  // A child with a deadline: before the fix this run slept for 31 years instead of failing.
  ChildProcess slow_device({"run", "--sim", "--device", "scripted:random,rate=1e-9", "--duration", "1"});
  const std::optional<int> device_status = slow_device.wait_exit(15s);
  ASSERT_TRUE(device_status.has_value()) << "still running 15 s into a 1 s run";
  EXPECT_EQ(*device_status, 2);
  EXPECT_NE(slow_device.err().find("--device: scripted:random,rate=1e-9: rate='1e-9': must be between 1 and 10000 Hz"),
            std::string::npos)
      << slow_device.err();
  const std::string path = safety_temp_file("slow.yaml", "robot:\n  sim: true\ncontrol:\n  rate_hz: 0.05\n");
  const auto r = run_cli("run --config " + path + " --duration 1");
  std::remove(path.c_str());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(path + ":4: control.rate_hz: must be between 1 and 1000 Hz, got 0.05"), std::string::npos)
      << r.err;
}

// Item 9: each of these ran (0 cycles, or outside the documented range), or failed with status 1
// and no file:line.
TEST(RunSafety, EveryBadConfigurationValueIsAUsageErrorNamingFileLineAndKey) {
  const std::vector<std::pair<std::string, std::string>> cases{
      {"control:\n  duration_s: 1e10\n", ":2: control.duration_s: must be between 0 and 1e+06 s"},
      {"control:\n  duration_s: 1e308\n", ":2: control.duration_s: must be between 0 and 1e+06 s"},
      {"control:\n  servo_lookahead: 5\n", ":2: control.servo_lookahead: must be between 0.03 and 0.2 s"},
      {"control:\n  servo_gain: 1e308\n", ":2: control.servo_gain: must be between 100 and 2000"},
      {"control:\n  rate_hz: 100\n  rate_hz: 200\n", ":3: control.rate_hz: given twice (first on line 2)"},
      {"[robot, sim]: true\n", ":1: (top level): a key must be a plain name"},
      {"robot:\n  initial_q: [0, 0, 0, 0, 0, 9]\n", ":2: robot.initial_q[5]: joint 6 at 9 rad is outside"},
      {"robot:\n  host: \"\"\n", ":2: robot.host: must not be empty"},
      {"device: 42\n", ":1: device: device spec '42': unknown device type '42'"},
      {"device: \"scripted:nope\"\n", ":1: device: scripted:nope: unknown profile 'nope'"},
  };
  int index = 0;
  for (const auto& [yaml, message] : cases) {
    SCOPED_TRACE(yaml);
    const std::string path = safety_temp_file("case" + std::to_string(index++) + ".yaml", yaml);
    const auto r = run_cli("run --sim --config " + path + " --duration 0.5");
    std::remove(path.c_str());
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find(path + message), std::string::npos) << r.err;
  }
}

// Item 9, the flags: `--duration 1e10` overflowed, `--rate nan` was ignored, `--device ""` became
// the default device.
TEST(RunSafety, BadFlagValuesAreUsageErrorsNamingTheFlag) {
  auto r = run_cli("run --sim --duration 1e10");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--duration"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("must be between 0 and 1e+06 s"), std::string::npos) << r.err;
  r = run_cli("run --sim --rate nan --duration 0.5");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--rate"), std::string::npos) << r.err;
  r = run_cli("run --sim --rate 0.05 --duration 0.5");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("must be between 1 and 1000 Hz"), std::string::npos) << r.err;
  r = run_cli("run --sim --device '' --duration 0.5");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--device: the spec must not be empty"), std::string::npos) << r.err;
  r = run_cli("run --robot '' --duration 0.5");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--robot: the host must not be empty"), std::string::npos) << r.err;
}

// Item 11: steps of 1e-300 s made the device thread spin; now the file is refused where it is bad.
TEST(RunSafety, AReplayWithAbsurdTimeStepsIsRefusedNamingFileAndLine) {
  const std::string take = safety_temp_file("tiny.csv", recording({"0", "1e-300", "2e-300"}));
  const auto r = run_cli("run --sim --device replay:" + take + " --duration 1");
  std::remove(take.c_str());
  EXPECT_EQ(r.status, 1) << r.err;  // a malformed recording is a file failure, as in `device show`
  EXPECT_NE(r.err.find(take + ":3:1: time_s 1e-300: a step of 1e-300 s"), std::string::npos) << r.err;
}

// Ctrl-C while waiting for a robot that does not answer used to wait out the 5 s connect limit.
TEST(RunSafety, SigintWhileConnectingStopsAtOnce) {
  const std::string config = safety_temp_file(
      "nobody.yaml", "robot:\n  host: 127.0.0.1\n  realtime_port: " + std::to_string(closed_port()) + "\n");
  ChildProcess run({"run", "--config", config, "--duration", "0"});
  ASSERT_TRUE(run.wait_for_text("connecting to", 20s, true)) << run.err();
  std::this_thread::sleep_for(200ms);
  run.signal(SIGINT);
  const auto interrupted = std::chrono::steady_clock::now();
  const std::optional<int> status = run.wait_exit(10s);
  std::remove(config.c_str());
  ASSERT_TRUE(status.has_value()) << run.err();
  EXPECT_EQ(*status, 0) << run.err();
  EXPECT_LT(seconds_since(interrupted), 1.0);
}

}  // namespace
