// `urteleop sim` through the real binary: the port lines, clean stops on --duration and SIGTERM,
// and errors for bad options and configuration files.

#include "cli_runner.hpp"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

extern char** environ;

namespace {

using urteleop::testing::run_cli;

const std::string kEphemeral = "--dashboard-port 0 --primary-port 0 --secondary-port 0 --realtime-port 0 --rtde-port 0";

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = "/tmp/urteleop-sim-test-" + std::to_string(::getpid()) + "-" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(CliSim, PrintsOneLinePerPortAndStopsAfterTheDuration) {
  const auto r = run_cli("sim --series e " + kEphemeral + " --duration 0.2");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::regex line{R"((dashboard|primary|secondary|realtime|rtde) 127\.0\.0\.1:[1-9][0-9]*\n)"};
  std::string out = r.out;
  int lines = 0;
  for (std::smatch m; std::regex_search(out, m, line); out = m.suffix()) ++lines;
  EXPECT_EQ(lines, 5) << r.out;
  EXPECT_NE(r.out.find("realtime 127.0.0.1:"), std::string::npos);
}

// --realtime: what the cycle and I/O threads got is said once, granted or refused, and the
// simulator runs either way.
TEST(CliSim, RealtimeSaysWhatItsThreadsGotAndRuns) {
  const auto r = run_cli("sim --series e " + kEphemeral + " --duration 0.2 --realtime");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::regex said{
      R"(sim: realtime: cycle thread (SCHED_FIFO 80|SCHED_OTHER \(SCHED_FIFO refused\): refused \(.+\)), I/O thread SCHED_FIFO (79|refused \(.+\))\n)"};
  EXPECT_TRUE(std::regex_search(r.err, said)) << r.err;
  // Its own account at the end: cycles, backlogs made up, the furthest it fell behind.
  const std::regex stopped{R"(sim: stopped after \d+ cycles \(\d+ overruns, at most \d+\.\d ms behind\), \d+ scripts received\n)"};
  EXPECT_TRUE(std::regex_search(r.err, stopped)) << r.err;
  EXPECT_EQ(run_cli("sim --series e " + kEphemeral + " --duration 0.2").err.find("sim: realtime:"), std::string::npos);
}

TEST(CliSim, BadValuesAreUsageErrors) {
  auto r = run_cli("sim --series x " + kEphemeral + " --duration 0.1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--series"), std::string::npos) << r.err;
  r = run_cli("sim --realtime-port 70000 --duration 0.1");
  EXPECT_EQ(r.status, 2);
  r = run_cli("sim --initial-q 1,2,3 " + kEphemeral + " --duration 0.1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--initial-q"), std::string::npos) << r.err;
  r = run_cli("sim --disconnect-ports realtime,moon " + kEphemeral + " --duration 0.1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("moon"), std::string::npos) << r.err;
}

TEST(CliSim, ABadConfigurationKeyNamesFileLineAndKey) {
  const std::string path = write_file("bad.yaml", "model: ur10\nfaults:\n  drop_probabilty: 0.1\n");
  const auto r = run_cli("sim --config " + path + " " + kEphemeral + " --duration 0.1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(path + ":3: faults.drop_probabilty: unknown key"), std::string::npos) << r.err;
  std::remove(path.c_str());
}

TEST(CliSim, AConfigurationFileIsApplied) {
  const std::string path =
      write_file("good.yaml", "series: e\nports: {dashboard: 0, primary: 0, secondary: 0, realtime: 0, rtde: 0}\n");
  const auto r = run_cli("sim --config " + path + " --duration 0.1");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("rtde 127.0.0.1:"), std::string::npos);
  std::remove(path.c_str());
}

TEST(CliSim, ANonLoopbackHostFromAFileIsAUsageErrorNamingFileLineAndKey) {
  const std::string path = write_file("host.yaml", "series: cb3\nhost: 0.0.0.0\n");
  auto r = run_cli("sim --config " + path + " " + kEphemeral + " --duration 0.1");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find(path + ":2: host: '0.0.0.0' is not a loopback address"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("only the command line may"), std::string::npos) << r.err;
  std::remove(path.c_str());
  const std::string name = write_file("name.yaml", "host: example.com\n");
  r = run_cli("sim --config " + name + " " + kEphemeral + " --duration 0.1");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find(name + ":1: host:"), std::string::npos) << r.err;
  std::remove(name.c_str());
  r = run_cli("sim --host example.com " + kEphemeral + " --duration 0.1");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("--host: 'example.com' is not a numeric"), std::string::npos) << r.err;
}

TEST(CliSim, FaultAndLatencyFlagsOutsideTheirRangesAreUsageErrorsNamingTheFlag) {
  struct Case {
    const char* args;
    const char* message;
  };
  const Case cases[] = {
      {"--script-latency 1e308", "--script-latency: must be in [0, 60] s, got 1e+308"},
      {"--delay 1e308", "--delay: must be in [0, 10] s, got 1e+308"},
      {"--delay 11", "--delay: must be in [0, 10] s, got 11"},
      {"--disconnect-at 1e300", "--disconnect-at: must be in [0, 1e+06] s"},
      {"--protective-stop-at 2e6", "--protective-stop-at: must be in [0, 1e+06] s"},
      {"--unlock-delay 1e9", "--unlock-delay: must be in [0, 3600] s"},
      {"--drop-every 4000000000", "--drop-every: must be at most 1073741824"},
      {"--script-latency nan", "--script-latency"},
      {"--delay -1", "--delay"},
  };
  for (const Case& c : cases) {
    const auto r = run_cli(std::string("sim ") + c.args + " " + kEphemeral + " --duration 0.1");
    EXPECT_EQ(r.status, 2) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
  }
  const auto q = run_cli("sim --initial-q 0,0,0,0,0,100 " + kEphemeral + " --duration 0.1");
  EXPECT_EQ(q.status, 2) << q.err;
  EXPECT_NE(q.err.find("--initial-q: joint 6 is 100 rad, outside the ur10's limits"), std::string::npos) << q.err;
  // The ends of the ranges are fine.
  const auto r = run_cli("sim --script-latency 60 --delay 10 --delay-every 5 " + kEphemeral + " --duration 0.1");
  EXPECT_EQ(r.status, 0) << r.err;
}

TEST(CliSim, FaultAndLatencyKeysOutsideTheirRangesNameFileLineAndKey) {
  struct Case {
    const char* yaml;
    const char* message;
  };
  const Case cases[] = {
      {"faults:\n  script_latency: 1e308\n", ":2: faults.script_latency: must be in [0, 60] s, got 1e308"},
      {"faults:\n  seed: 3\n  delay: 1e308\n", ":3: faults.delay: must be in [0, 10] s, got 1e308"},
      {"faults:\n  disconnect_at: 1e7\n", ":2: faults.disconnect_at: must be in [0, 1e+06] s"},
      {"faults:\n  protective_stop_at: -1\n", ":2: faults.protective_stop_at:"},
      {"unlock_delay: 1e308\n", ":1: unlock_delay: must be in [0, 3600] s"},
      {"client_stall_timeout: 1e308\n", ":1: client_stall_timeout: must be in [0, 3600] s"},
      {"servo_lag: 1e308\n", ":1: servo_lag: must be in [0, 1] s"},
      {"encoder_noise: 5\n", ":1: encoder_noise: must be in [0, 0.1] rad"},
      {"model: ur5\ninitial_q: [0, -1.57, 7, 0, 0, 0]\n", ":2: initial_q: joint 3 is 7 rad, outside the ur5's limits"},
  };
  for (const Case& c : cases) {
    const std::string path = write_file("range.yaml", c.yaml);
    const auto r = run_cli("sim --config " + path + " " + kEphemeral + " --duration 0.1");
    EXPECT_EQ(r.status, 2) << c.yaml << ": " << r.err;
    EXPECT_NE(r.err.find(path + c.message), std::string::npos) << c.yaml << ": " << r.err;
    std::remove(path.c_str());
  }
}

TEST(CliSim, StopsCleanlyOnSigterm) {
  int out_pipe[2];
  ASSERT_EQ(::pipe(out_pipe), 0);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out_pipe[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, out_pipe[0]);
  const std::string binary = URTELEOP_BINARY;
  std::vector<std::string> args{binary,
                                "sim",
                                "--dashboard-port",
                                "0",
                                "--primary-port",
                                "0",
                                "--secondary-port",
                                "0",
                                "--realtime-port",
                                "0",
                                "--rtde-port",
                                "0"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, binary.c_str(), &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  ::close(out_pipe[1]);

  // Read until the five port lines are in.
  std::string out;
  while (std::count(out.begin(), out.end(), '\n') < 5) {
    pollfd p{out_pipe[0], POLLIN, 0};
    ASSERT_GT(::poll(&p, 1, 20000), 0) << "no port lines: " << out;
    char buffer[512];
    const ssize_t n = ::read(out_pipe[0], buffer, sizeof buffer);
    ASSERT_GT(n, 0);
    out.append(buffer, static_cast<std::size_t>(n));
  }
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex{R"(dashboard 127\.0\.0\.1:([0-9]+))"})) << out;
  const int port = std::stoi(m[1]);

  // The dashboard answers, then SIGTERM stops the server with status 0.
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  char greeting[128]{};
  pollfd p{fd, POLLIN, 0};
  ASSERT_GT(::poll(&p, 1, 20000), 0);
  ASSERT_GT(::read(fd, greeting, sizeof greeting - 1), 0);
  EXPECT_EQ(std::string(greeting).rfind("Connected: Universal Robots Dashboard Server", 0), 0U);

  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  // The server closed our connection on its way out.
  char rest[256];
  ssize_t n = 0;
  while ((n = ::read(fd, rest, sizeof rest)) > 0) {}
  EXPECT_EQ(n, 0);
  ::close(fd);
  ::close(out_pipe[0]);
}

}  // namespace
