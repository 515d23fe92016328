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

#include <chrono>
#include <cmath>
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
