// `urteleop view` and `--view` run as the real binary: the read-only view of `urteleop sim`
// spoken to over a real WebSocket, and the usage errors.

#include "child_process.hpp"
#include "cli_runner.hpp"
#include "sim_process.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <regex>
#include <string>

namespace {

using urteleop::testing::ChildProcess;
using urteleop::testing::run_cli;
using urteleop::testing::SimProcess;
using namespace std::chrono_literals;

// A minimal WebSocket client (RFC 6455): the upgrade, then unmasked server text frames.
class ViewCliSocket {
 public:
  explicit ViewCliSocket(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ok_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    const std::string request =
        "GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n";
    ok_ = ok_ && ::send(fd_, request.data(), request.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(request.size());
    std::string head;
    while (ok_ && head.find("\r\n\r\n") == std::string::npos) {
      const std::string b = read(1);
      ok_ = !b.empty();
      head += b;
    }
    ok_ = ok_ && head.rfind("HTTP/1.1 101", 0) == 0;
  }
  ~ViewCliSocket() { ::close(fd_); }
  ViewCliSocket(const ViewCliSocket&) = delete;
  ViewCliSocket& operator=(const ViewCliSocket&) = delete;

  bool ok() const { return ok_; }

  std::optional<nlohmann::json> message() {
    const std::string h = read(2);
    if (h.size() < 2) return std::nullopt;
    std::size_t length = static_cast<unsigned char>(h[1]) & 0x7FU;
    if (length == 126) {
      const std::string e = read(2);
      length = (static_cast<std::size_t>(static_cast<unsigned char>(e[0])) << 8) | static_cast<unsigned char>(e[1]);
    } else if (length == 127) {
      return std::nullopt;  // no view message is that large
    }
    const std::string payload = read(length);
    if (payload.size() != length) return std::nullopt;
    return nlohmann::json::parse(payload, nullptr, false);
  }

 private:
  std::string read(std::size_t count) {
    std::string out;
    while (out.size() < count) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 5000) <= 0) break;
      char buffer[4096];
      const ssize_t n = ::recv(fd_, buffer, std::min(sizeof buffer, count - out.size()), 0);
      if (n <= 0) break;
      out.append(buffer, static_cast<std::size_t>(n));
    }
    return out;
  }

  int fd_{-1};
  bool ok_{false};
};

int view_port_from(const std::string& err) {
  std::smatch m;
  const std::regex pattern("view at http://127\\.0\\.0\\.1:([0-9]+)/");
  return std::regex_search(err, m, pattern) ? std::stoi(m[1]) : 0;
}

TEST(ViewCli, TheRobotViewShowsTheSimulatorsJointsReadOnly) {
  SimProcess sim;
  ASSERT_NE(sim.port("realtime"), 0) << "the simulator did not print its ports";
  ChildProcess view({"view", "--robot", "127.0.0.1", "--port", std::to_string(sim.port("realtime")), "--duration", "20",
                     "--view-port", "0"});
  ASSERT_TRUE(view.wait_for_text("view at http://", 10s, true)) << view.err();
  const int port = view_port_from(view.err());
  ASSERT_NE(port, 0) << view.err();
  ViewCliSocket ws(port);
  ASSERT_TRUE(ws.ok());
  const auto hello = ws.message();
  ASSERT_TRUE(hello && hello->is_object());
  EXPECT_EQ((*hello)["type"], "hello");
  EXPECT_EQ((*hello)["mode"], "robot");
  EXPECT_EQ((*hello)["model"], "ur10");
  // Frames with the simulator's state: its initial joints (docs/SIMULATOR.md), no operator target.
  std::optional<nlohmann::json> frame;
  for (int i = 0; i < 200; ++i) {
    frame = ws.message();
    ASSERT_TRUE(frame && frame->is_object());
    if ((*frame)["robot_seq"].get<std::uint64_t>() > 0) break;
  }
  ASSERT_GT((*frame)["robot_seq"].get<std::uint64_t>(), 0U) << frame->dump();
  const double initial_q[6] = {0.0, -M_PI / 2, M_PI / 2, -M_PI / 2, -M_PI / 2, 0.0};
  for (std::size_t i = 0; i < 6; ++i) EXPECT_NEAR((*frame)["q"][i].get<double>(), initial_q[i], 1e-4) << i;
  EXPECT_FALSE(frame->contains("target"));
  EXPECT_EQ((*frame)["robot_mode"], "RUNNING");
}

// The demo over the simulator's contact shapes (robot.sim_contact): the hello lists them and the
// target filter's jerk limit; the frames carry the filtered target and the robot's wrench, which
// the table the tool starts on makes non-zero.
TEST(ViewCli, TheDemoViewShowsTheContactShapesAndTheWrench) {
  const std::string stem = "/tmp/urteleop-view-cli-" + std::to_string(::getpid());
  // The demo's TCP starts at z = 0.6471 m (ur10, the simulator's initial joints); its 1 cm
  // sphere dips 1 mm into this table.
  std::ofstream(stem + "-sim.yaml") << "contact:\n  planes:\n    - {normal: [0, 0, 1], offset: 0.6381}\n"
                                       "  boxes:\n    - {center: [0.5, 0.2, 0.1], size: [0.2, 0.1, 0.3]}\n";
  std::ofstream(stem + ".yaml") << "robot:\n  sim_contact: " << stem << "-sim.yaml\n";
  ChildProcess demo({"demo", "--config", stem + ".yaml", "--view", "0", "--duration", "4", "--json"});
  ASSERT_TRUE(demo.wait_for_text("view at http://", 10s, true)) << demo.err();
  const int port = view_port_from(demo.err());
  ASSERT_NE(port, 0) << demo.err();
  ViewCliSocket ws(port);
  ASSERT_TRUE(ws.ok());
  const auto hello = ws.message();
  ASSERT_TRUE(hello && hello->is_object());
  // The default target filter's jerk limit per axis (docs/CONFIG.md, mapping.smoothing.jerk).
  EXPECT_DOUBLE_EQ((*hello)["limits"]["linear_jerk_mps3"].get<double>(), 6.0);
  const nlohmann::json& contacts = (*hello)["contacts"];
  ASSERT_EQ(contacts.size(), 2U) << hello->dump();
  EXPECT_EQ(contacts[0]["kind"], "plane");
  EXPECT_DOUBLE_EQ(contacts[0]["point_m"][2].get<double>(), 0.6381);
  EXPECT_DOUBLE_EQ(contacts[0]["normal"][2].get<double>(), 1.0);
  EXPECT_EQ(contacts[1]["kind"], "box");
  EXPECT_DOUBLE_EQ(contacts[1]["point_m"][0].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(contacts[1]["size_m"][2].get<double>(), 0.3);
  double max_fz_n = 0.0;
  bool filtered_differs = false;
  for (int i = 0; i < 150; ++i) {
    const auto frame = ws.message();
    ASSERT_TRUE(frame && frame->is_object());
    ASSERT_EQ((*frame)["wrench"].size(), 6U) << frame->dump();
    max_fz_n = std::max(max_fz_n, (*frame)["wrench"][2].get<double>());
    filtered_differs = filtered_differs || (*frame)["target_f"] != (*frame)["target"];
    EXPECT_FALSE(frame->contains("feedback_n"));  // the scripted device has no force output
  }
  EXPECT_GT(max_fz_n, 1.0);
  EXPECT_TRUE(filtered_differs);
  EXPECT_EQ(demo.wait_exit(20s), std::optional<int>(0)) << demo.err();
  std::remove((stem + "-sim.yaml").c_str());
  std::remove((stem + ".yaml").c_str());
}

// A sim_contact file that is missing or wrong: the session file's line and key, then the cause.
TEST(ViewCli, ABadSimContactFileNamesBothFiles) {
  const std::string stem = "/tmp/urteleop-view-cli-bad-" + std::to_string(::getpid());
  std::ofstream(stem + "-sim.yaml") << "contact:\n  planes:\n    - {normal: [0, 0, 0], offset: 0.5}\n";
  std::ofstream(stem + ".yaml") << "robot:\n  sim: true\n  sim_contact: " << stem << "-sim.yaml\n";
  const auto r = run_cli("demo --config " + stem + ".yaml --duration 1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(stem + ".yaml:3: robot.sim_contact: " + stem + "-sim.yaml:3"), std::string::npos) << r.err;
  std::ofstream(stem + ".yaml") << "robot:\n  sim_contact: nowhere.yaml\n";
  const auto missing = run_cli("demo --config " + stem + ".yaml --duration 1");
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.err.find(stem + ".yaml:2: robot.sim_contact: "), std::string::npos) << missing.err;
  EXPECT_NE(missing.err.find("/tmp/nowhere.yaml"), std::string::npos) << missing.err;
  std::remove((stem + "-sim.yaml").c_str());
  std::remove((stem + ".yaml").c_str());
}

TEST(ViewCli, UsageErrorsNameTheOption) {
  auto r = run_cli("view");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("say what to show: --robot HOST or --replay LOG.csv"), std::string::npos) << r.err;
  r = run_cli("demo --view-host 0.0.0.0 --duration 1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--view-host needs --view"), std::string::npos) << r.err;
  r = run_cli("demo --view abc --duration 1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--view: 'abc' is not a port (0..65535)"), std::string::npos) << r.err;
  r = run_cli("view --robot 127.0.0.1 --view-port 70000");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--view-port: '70000' is not a port"), std::string::npos) << r.err;
  r = run_cli("view --robot 127.0.0.1 --model ur99");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("unknown model 'ur99'"), std::string::npos) << r.err;
  r = run_cli("view --robot 127.0.0.1 --view-host not-an-ip --duration 1");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("'not-an-ip' is not an IP address"), std::string::npos) << r.err;
  const std::string bad = ::testing::TempDir() + "urteleop_view_bad.csv";
  std::ofstream(bad) << "cycle,time_s\n0,0\n";
  r = run_cli("view --replay " + bad + " --duration 1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(bad + ":1: no column 'actual_x_m'"), std::string::npos) << r.err;
  std::remove(bad.c_str());
}

}  // namespace
