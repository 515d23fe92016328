// `urteleop monitor` run as the real binary against `urteleop sim` on 127.0.0.1 (ports chosen by
// the system), and its errors for unreachable controllers and bad options.

#include "child_process.hpp"
#include "cli_runner.hpp"
#include "sim_process.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <csignal>
#include <cstdio>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

using urteleop::testing::closed_port;
using urteleop::testing::run_cli;
using urteleop::testing::SimProcess;

std::vector<nlohmann::json> json_lines(const std::string& text) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) lines.push_back(nlohmann::json::parse(line));
  }
  return lines;
}

TEST(MonitorCli, PrintsJsonLinesFromTheRealtimeAndRtdeInterfaces) {
  SimProcess sim;
  ASSERT_NE(sim.port("realtime"), 0) << "the simulator did not print its ports";
  for (const auto& [interface, port] :
       {std::pair{std::string("realtime"), sim.port("realtime")}, std::pair{std::string("rtde"), sim.port("rtde")}}) {
    SCOPED_TRACE(interface);
    const auto r = run_cli("monitor --robot 127.0.0.1 --interface " + interface + " --port " + std::to_string(port) +
                           " --count 5 --json --timeout 20");
    ASSERT_EQ(r.status, 0) << r.err;
    const auto lines = json_lines(r.out);
    ASSERT_EQ(lines.size(), 5U) << r.out;
    std::uint64_t last = 0;
    for (const auto& line : lines) {
      EXPECT_GT(line.at("sequence").get<std::uint64_t>(), last);
      last = line.at("sequence").get<std::uint64_t>();
      EXPECT_EQ(line.at("q").size(), 6U);
      EXPECT_EQ(line.at("tcp_pose").size(), 6U);
      EXPECT_EQ(line.at("robot_mode_code").get<int>(), 7);
      EXPECT_EQ(line.at("robot_mode").get<std::string>(), "RUNNING");
      EXPECT_EQ(line.at("safety_mode").get<std::string>(), "NORMAL");
    }
  }
}

// Issue 10, item 6: with every fifth cycle's packets delivered late, monitor used to print the
// controller's clock going backwards (121 times in 500 packets). Now late packets are dropped,
// and monitor says how many.
TEST(MonitorCli, OutOfOrderPacketsAreDroppedAndReported) {
  SimProcess sim({"--delay-every", "5", "--delay", "0.05"});
  ASSERT_NE(sim.port("realtime"), 0);
  const auto r = run_cli("monitor --robot 127.0.0.1 --port " + std::to_string(sim.port("realtime")) +
                         " --count 300 --json --timeout 20");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto lines = json_lines(r.out);
  ASSERT_EQ(lines.size(), 300U);
  double newest = -1.0;
  for (const auto& line : lines) {
    const double t = line.at("controller_time_s").get<double>();
    EXPECT_GE(t, newest);
    newest = std::max(newest, t);
  }
  EXPECT_NE(r.err.find("out of order"), std::string::npos) << r.err;
}

TEST(MonitorCli, PrintsLinesForAPersonAndCsvWithDocumentedColumns) {
  SimProcess sim;
  ASSERT_NE(sim.port("primary"), 0);
  const auto human = run_cli("monitor --robot 127.0.0.1 --interface primary --port " +
                             std::to_string(sim.port("primary")) + " --count 2 --timeout 20");
  ASSERT_EQ(human.status, 0) << human.err;
  EXPECT_NE(human.out.find("q [deg]"), std::string::npos) << human.out;
  EXPECT_NE(human.out.find("tcp [mm]"), std::string::npos);
  EXPECT_NE(human.out.find("RUNNING"), std::string::npos);
  EXPECT_NE(human.err.find("URControl"), std::string::npos) << "the version message is reported";

  const auto csv = run_cli("monitor --robot 127.0.0.1 --port " + std::to_string(sim.port("realtime")) +
                           " --count 3 --csv - --timeout 20");
  ASSERT_EQ(csv.status, 0) << csv.err;
  std::istringstream in(csv.out);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("sequence,receive_time_s,controller_time_s,q0,", 0), 0U) << header;
  int rows = 0;
  for (std::string row; std::getline(in, row);) {
    EXPECT_EQ(std::count(row.begin(), row.end(), ','), std::count(header.begin(), header.end(), ','));
    ++rows;
  }
  EXPECT_EQ(rows, 3);
}

TEST(MonitorCli, FailsClearlyWhenNoControllerAnswers) {
  const int port = closed_port();
  const auto r = run_cli("monitor --robot 127.0.0.1 --port " + std::to_string(port) + " --count 1 --timeout 1");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("cannot monitor 127.0.0.1:" + std::to_string(port) + " (realtime)"), std::string::npos) << r.err;
  const auto primary =
      run_cli("monitor --robot 127.0.0.1 --interface primary --port " + std::to_string(port) + " --timeout 1");
  EXPECT_EQ(primary.status, 1);
  EXPECT_NE(primary.err.find("(primary)"), std::string::npos) << primary.err;
}

TEST(MonitorCli, RejectsBadOptions) {
  EXPECT_EQ(run_cli("monitor --robot 127.0.0.1 --interface serial").status, 2);
  EXPECT_EQ(run_cli("monitor --robot 127.0.0.1 --port 70000").status, 2);
  EXPECT_EQ(run_cli("monitor --robot 127.0.0.1 --count -3").status, 2);
  EXPECT_EQ(run_cli("monitor --robot 127.0.0.1 --timeout nan").status, 2);
  EXPECT_EQ(run_cli("monitor --port 30003").status, 2);  // --robot is required
}

}  // namespace
