// The view server over real loopback sockets, spoken to byte by byte: the RFC 6455 handshake
// and framing, the rate cap, dropping frames for a client that does not read, and clear errors
// for bad requests.

#include "urteleop/view/server.hpp"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace urteleop::view {
namespace {

using namespace std::chrono_literals;

// A plain TCP client with a receive timeout, so that a broken server fails the test, not hangs it.
class ViewTestSocket {
 public:
  explicit ViewTestSocket(std::uint16_t port, int receive_buffer_bytes = 0) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    if (receive_buffer_bytes > 0) {
      ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer_bytes, sizeof receive_buffer_bytes);
    }
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  }
  ~ViewTestSocket() {
    if (fd_ >= 0) ::close(fd_);
  }
  ViewTestSocket(const ViewTestSocket&) = delete;
  ViewTestSocket& operator=(const ViewTestSocket&) = delete;

  bool connected() const { return connected_; }

  void send_all(const std::string& bytes) {
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
      if (n <= 0) return;
      done += static_cast<std::size_t>(n);
    }
  }

  // Reads exactly `count` bytes (or fewer at a timeout or close).
  std::string read_bytes(std::size_t count, std::chrono::milliseconds timeout = 3000ms) {
    std::string out;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (out.size() < count) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) break;
      char buffer[65536];
      const ssize_t n = ::recv(fd_, buffer, std::min(sizeof buffer, count - out.size()), 0);
      if (n <= 0) break;
      out.append(buffer, static_cast<std::size_t>(n));
    }
    return out;
  }

  // An HTTP response head and its body (by Content-Length).
  std::string read_http_response() {
    std::string head;
    while (head.find("\r\n\r\n") == std::string::npos) {
      const std::string b = read_bytes(1);
      if (b.empty()) return head;
      head += b;
    }
    std::size_t length = 0;
    const std::size_t at = head.find("Content-Length: ");
    if (at != std::string::npos) length = std::stoul(head.substr(at + 16));
    return head + read_bytes(length);
  }

 private:
  int fd_{-1};
  bool connected_{false};
};

struct WsFrame {
  bool fin{false};
  int opcode{-1};
  bool masked{false};
  int length_form{0};  // 7, 16 or 64: how the length was encoded
  std::string payload;
};

// Parses one server frame per RFC 6455 section 5.2.
std::optional<WsFrame> read_ws_frame(ViewTestSocket& s, std::chrono::milliseconds timeout = 3000ms) {
  const std::string h = s.read_bytes(2, timeout);
  if (h.size() < 2) return std::nullopt;
  WsFrame f;
  const auto b0 = static_cast<unsigned char>(h[0]);
  const auto b1 = static_cast<unsigned char>(h[1]);
  f.fin = (b0 & 0x80U) != 0;
  f.opcode = b0 & 0x0F;
  f.masked = (b1 & 0x80U) != 0;
  std::uint64_t length = b1 & 0x7FU;
  f.length_form = 7;
  if (length == 126) {
    const std::string e = s.read_bytes(2);
    length = (std::uint64_t{static_cast<unsigned char>(e[0])} << 8) | static_cast<unsigned char>(e[1]);
    f.length_form = 16;
  } else if (length == 127) {
    const std::string e = s.read_bytes(8);
    length = 0;
    for (char c : e) length = (length << 8) | static_cast<unsigned char>(c);
    f.length_form = 64;
  }
  f.payload = s.read_bytes(static_cast<std::size_t>(length), timeout);
  if (f.payload.size() != length) return std::nullopt;
  return f;
}

// A client frame: always masked (RFC 6455 5.3), unless the test wants a protocol error.
std::string client_frame(int opcode, const std::string& payload, bool mask = true) {
  std::string f;
  f += static_cast<char>(0x80 | opcode);
  const unsigned char mask_bit = mask ? 0x80 : 0x00;
  if (payload.size() < 126) {
    f += static_cast<char>(mask_bit | payload.size());
  } else {
    f += static_cast<char>(mask_bit | 126);
    f += static_cast<char>((payload.size() >> 8) & 0xFF);
    f += static_cast<char>(payload.size() & 0xFF);
  }
  const unsigned char key[4] = {0x37, 0xfa, 0x21, 0x3d};
  if (mask) f.append(reinterpret_cast<const char*>(key), 4);
  for (std::size_t i = 0; i < payload.size(); ++i) {
    f += mask ? static_cast<char>(payload[i] ^ static_cast<char>(key[i % 4])) : payload[i];
  }
  return f;
}

// The handshake of RFC 6455 section 1.3, with its sample key.
constexpr const char* kRfcSampleKey = "dGhlIHNhbXBsZSBub25jZQ==";
constexpr const char* kRfcSampleAccept = "s3pPLMBiTxaQ9kYGzzhZRbK+xOo=";

std::string upgrade_request(const std::string& path = "/ws") {
  return "GET " + path +
         " HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
         "Sec-WebSocket-Key: " +
         std::string(kRfcSampleKey) + "\r\nSec-WebSocket-Version: 13\r\n\r\n";
}

// Sends the upgrade; true when the 101 response has been read (frames follow).
bool upgrade_view_socket(ViewTestSocket& s) {
  s.send_all(upgrade_request());
  return s.read_http_response().find("HTTP/1.1 101") == 0;
}

// A temporary web root with a page and a three.js stand-in file.
class ViewServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = std::filesystem::temp_directory_path() /
            ("urteleop_view_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++));
    std::filesystem::create_directories(root_ / "web");
    std::filesystem::create_directories(root_ / "three" / "build");
    std::ofstream(root_ / "web" / "index.html") << "<!doctype html><title>view</title>";
    std::ofstream(root_ / "web" / "app.js") << "export const x = 1;";
    std::ofstream(root_ / "three" / "build" / "three.module.js") << "export const REVISION = '111';";
  }
  void TearDown() override { std::filesystem::remove_all(root_); }

  ServerConfig config() const {
    ServerConfig c;
    c.web_root = (root_ / "web").string();
    c.three_root = (root_ / "three").string();
    return c;
  }

  std::filesystem::path root_;
  static inline int counter_ = 0;
};

// A frame source that always has a new numbered frame of a given size.
struct CountingSource {
  std::atomic<std::uint64_t> produced{0};
  std::size_t padding{0};
  std::mutex mutex;
  std::vector<std::string> messages;

  FrameSource source() {
    FrameSource s;
    s.hello = [] { return std::string(R"({"type":"hello","version":1,"padding":")") + std::string(200, 'h') + "\"}"; };
    s.frame = [this](std::string& out) {
      const std::uint64_t n = ++produced;
      out = R"({"type":"frame","n":)" + std::to_string(n) + R"(,"pad":")" + std::string(padding, 'p') + "\"}";
      return true;
    };
    s.message = [this](std::string_view text) {
      std::lock_guard lock(mutex);
      messages.emplace_back(text);
    };
    return s;
  }
};

std::uint64_t frame_number(const std::string& payload) {
  const std::size_t at = payload.find("\"n\":");
  return at == std::string::npos ? 0 : std::stoull(payload.substr(at + 4));
}

TEST_F(ViewServerTest, HandshakeAnswersTheRfcSampleKeyAndSendsHelloAsOneUnmaskedTextFrame) {
  CountingSource counting;
  ViewServer server(config(), counting.source());
  server.start();
  EXPECT_EQ(server.url(), "http://127.0.0.1:" + std::to_string(server.port()) + "/");
  ViewTestSocket s(server.port());
  ASSERT_TRUE(s.connected());
  s.send_all(upgrade_request());
  std::string head;
  while (head.find("\r\n\r\n") == std::string::npos) {
    const std::string b = s.read_bytes(1);
    ASSERT_FALSE(b.empty()) << head;
    head += b;
  }
  EXPECT_EQ(head.rfind("HTTP/1.1 101", 0), 0U) << head;
  EXPECT_NE(head.find(std::string("Sec-WebSocket-Accept: ") + kRfcSampleAccept), std::string::npos) << head;
  const auto hello = read_ws_frame(s);
  ASSERT_TRUE(hello);
  EXPECT_TRUE(hello->fin);
  EXPECT_EQ(hello->opcode, 1);        // text
  EXPECT_FALSE(hello->masked);        // a server never masks
  EXPECT_EQ(hello->length_form, 16);  // 126..65535 bytes: the 16-bit length
  EXPECT_EQ(hello->payload.rfind(R"({"type":"hello")", 0), 0U);
  const auto frame = read_ws_frame(s);
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->opcode, 1);
  EXPECT_EQ(frame->length_form, 7);  // under 126 bytes
  EXPECT_GE(frame_number(frame->payload), 1U);
  server.stop();
}

TEST_F(ViewServerTest, LargeFramesUseTheSixtyFourBitLength) {
  CountingSource counting;
  counting.padding = 70000;
  ViewServer server(config(), counting.source());
  server.start();
  ViewTestSocket s(server.port());
  ASSERT_TRUE(upgrade_view_socket(s));
  ASSERT_TRUE(read_ws_frame(s));  // hello
  const auto frame = read_ws_frame(s);
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->length_form, 64);
  // The whole message in one frame: the server's frame number first, then the source's text.
  const std::string body = R"({"type":"frame","n":)" + std::to_string(frame_number(frame->payload)) + R"(,"pad":")" +
                           std::string(70000, 'p') + "\"}";
  EXPECT_EQ(frame->payload, R"({"seq":)" + std::to_string(frame_number(frame->payload)) + "," + body.substr(1));
}

TEST_F(ViewServerTest, FramesComeAtMostAtTheConfiguredRate) {
  CountingSource counting;
  ServerConfig c = config();
  c.max_rate_hz = 20.0;
  ViewServer server(c, counting.source());
  server.start();
  ViewTestSocket s(server.port());
  ASSERT_TRUE(upgrade_view_socket(s));
  ASSERT_TRUE(read_ws_frame(s));  // hello
  int frames = 0;
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < 1s) {
    if (read_ws_frame(s, 200ms)) ++frames;
  }
  // A cap, not a timing requirement: a loaded machine may deliver fewer, never more.
  EXPECT_LE(frames, 22);
  EXPECT_GE(frames, 1);
}

TEST_F(ViewServerTest, MaskedClientTextReachesTheSourceAndPingIsAnsweredWithPong) {
  CountingSource counting;
  ViewServer server(config(), counting.source());
  server.start();
  ViewTestSocket s(server.port());
  ASSERT_TRUE(upgrade_view_socket(s));
  s.send_all(client_frame(0x1, R"({"seek_s":2.5})"));
  s.send_all(client_frame(0x9, "ping-payload"));
  bool pong = false;
  for (int i = 0; i < 200 && !pong; ++i) {
    const auto f = read_ws_frame(s);
    ASSERT_TRUE(f);
    if (f->opcode == 0xA) {
      pong = true;
      EXPECT_EQ(f->payload, "ping-payload");
    }
  }
  EXPECT_TRUE(pong);
  for (int i = 0; i < 100; ++i) {
    {
      std::lock_guard lock(counting.mutex);
      if (!counting.messages.empty()) break;
    }
    std::this_thread::sleep_for(10ms);
  }
  std::lock_guard lock(counting.mutex);
  ASSERT_EQ(counting.messages.size(), 1U);
  EXPECT_EQ(counting.messages[0], R"({"seek_s":2.5})");
}

TEST_F(ViewServerTest, AnUnmaskedClientFrameIsAProtocolErrorClosedWith1002) {
  CountingSource counting;
  ViewServer server(config(), counting.source());
  server.start();
  ViewTestSocket s(server.port());
  ASSERT_TRUE(upgrade_view_socket(s));
  s.send_all(client_frame(0x1, "not masked", false));
  std::optional<WsFrame> close;
  for (int i = 0; i < 200; ++i) {
    auto f = read_ws_frame(s);
    if (!f) break;
    if (f->opcode == 0x8) {
      close = f;
      break;
    }
  }
  ASSERT_TRUE(close);
  ASSERT_GE(close->payload.size(), 2U);
  const int code = (static_cast<unsigned char>(close->payload[0]) << 8) | static_cast<unsigned char>(close->payload[1]);
  EXPECT_EQ(code, 1002);
}

TEST_F(ViewServerTest, AClientThatDoesNotReadMissesFramesInsteadOfQueueingThem) {
  CountingSource counting;
  counting.padding = 32 * 1024;
  ServerConfig c = config();
  c.send_buffer_bytes = 4096;
  ViewServer server(c, counting.source());
  server.start();
  ViewTestSocket slow(server.port(), 4096);
  ASSERT_TRUE(upgrade_view_socket(slow));
  // Not reading: the kernel buffers fill within a frame or two, then the server must drop.
  for (int i = 0; i < 300 && server.stats().frames_dropped < 20; ++i) std::this_thread::sleep_for(10ms);
  const ServerStats stalled = server.stats();
  EXPECT_GE(stalled.frames_dropped, 20U);
  EXPECT_LE(stalled.frames_sent, 6U);  // hello's write and a few frames at most went out
  // Reading again: complete frames, and newer ones than were in flight (the missed ones are gone).
  std::uint64_t last = 0;
  for (int i = 0; i < 8; ++i) {
    const auto f = read_ws_frame(slow);
    ASSERT_TRUE(f);
    if (f->payload.find("\"frame\"") != std::string::npos) last = frame_number(f->payload);
  }
  EXPECT_GT(last, stalled.frames_sent + 10);
}

TEST_F(ViewServerTest, ServesThePageAndThreeWithTheirTypes) {
  CountingSource counting;
  ViewServer server(config(), counting.source());
  server.start();
  ViewTestSocket s(server.port());
  s.send_all("GET / HTTP/1.1\r\nHost: x\r\n\r\n");
  std::string r = s.read_http_response();
  EXPECT_EQ(r.rfind("HTTP/1.1 200", 0), 0U) << r;
  EXPECT_NE(r.find("Content-Type: text/html"), std::string::npos);
  EXPECT_NE(r.find("<title>view</title>"), std::string::npos);
  s.send_all("GET /app.js HTTP/1.1\r\nHost: x\r\n\r\n");  // the same connection (keep-alive)
  r = s.read_http_response();
  EXPECT_NE(r.find("Content-Type: text/javascript"), std::string::npos) << r;
  s.send_all("GET /three/build/three.module.js HTTP/1.1\r\nHost: x\r\n\r\n");
  r = s.read_http_response();
  EXPECT_NE(r.find("REVISION"), std::string::npos) << r;
}

TEST_F(ViewServerTest, BadRequestsGetAClearErrorNamingWhatWasWrong) {
  CountingSource counting;
  ServerConfig c = config();
  c.max_clients = 1;
  ViewServer server(c, counting.source());
  server.start();
  const auto ask = [&](const std::string& request) {
    ViewTestSocket s(server.port());
    s.send_all(request);
    return s.read_http_response();
  };
  std::string r = ask("GARBAGE\r\n\r\n");
  EXPECT_EQ(r.rfind("HTTP/1.1 400", 0), 0U) << r;
  EXPECT_NE(r.find("bad request"), std::string::npos) << r;
  r = ask("GET /nothing.js HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(r.rfind("HTTP/1.1 404", 0), 0U) << r;
  EXPECT_NE(r.find("not found: /nothing.js"), std::string::npos) << r;
  r = ask("GET /../etc/passwd HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(r.rfind("HTTP/1.1 400", 0), 0U) << r;
  EXPECT_NE(r.find("bad path: /../etc/passwd"), std::string::npos) << r;
  r = ask("GET /three/../../secret HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(r.rfind("HTTP/1.1 400", 0), 0U) << r;
  r = ask("DELETE /index.html HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(r.rfind("HTTP/1.1 405", 0), 0U) << r;
  EXPECT_NE(r.find("only GET"), std::string::npos) << r;
  r = ask(upgrade_request("/socket"));
  EXPECT_EQ(r.rfind("HTTP/1.1 404", 0), 0U) << r;
  EXPECT_NE(r.find("use /ws"), std::string::npos) << r;
  r = ask("GET /frame?seq=abc HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(r.rfind("HTTP/1.1 400", 0), 0U) << r;
  r = ask("GET /ws HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\r\n");  // no key
  EXPECT_EQ(r.rfind("HTTP/1.1 400", 0), 0U) << r;
  // One client allowed: the second is refused with a reason.
  ViewTestSocket first(server.port());
  ASSERT_TRUE(upgrade_view_socket(first));
  for (int i = 0; i < 100 && server.stats().clients == 0; ++i) std::this_thread::sleep_for(10ms);
  r = ask(upgrade_request());
  EXPECT_EQ(r.rfind("HTTP/1.1 503", 0), 0U) << r;
  EXPECT_NE(r.find("too many view clients"), std::string::npos) << r;
  EXPECT_GE(server.stats().bad_requests, 9U);
}

TEST_F(ViewServerTest, APageReportIsKeptAndRecentFramesCanBeFetchedByNumber) {
  CountingSource counting;
  ViewServer server(config(), counting.source());
  server.start();
  {
    ViewTestSocket s(server.port());
    const std::string body = R"({"fps":59.5})";
    s.send_all("POST /report HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: " +
               std::to_string(body.size()) + "\r\n\r\n" + body);
    EXPECT_EQ(s.read_http_response().rfind("HTTP/1.1 204", 0), 0U);
    s.send_all("GET /report HTTP/1.1\r\nHost: x\r\n\r\n");
    EXPECT_NE(s.read_http_response().find(body), std::string::npos);
  }
  EXPECT_EQ(server.last_report(), R"({"fps":59.5})");
  ViewTestSocket ws(server.port());
  ASSERT_TRUE(upgrade_view_socket(ws));
  ASSERT_TRUE(read_ws_frame(ws));
  const auto frame = read_ws_frame(ws);
  ASSERT_TRUE(frame);
  ViewTestSocket s(server.port());
  // The server numbers the frames it made from 1, as this source numbers them.
  s.send_all("GET /frame?seq=" + std::to_string(frame_number(frame->payload)) + " HTTP/1.1\r\nHost: x\r\n\r\n");
  const std::string r = s.read_http_response();
  EXPECT_NE(r.find(frame->payload), std::string::npos) << r;
}

TEST_F(ViewServerTest, StopClosesClientsAndANonLoopbackNameIsRefusedClearly) {
  CountingSource counting;
  auto server = std::make_unique<ViewServer>(config(), counting.source());
  server->start();
  ViewTestSocket s(server->port());
  ASSERT_TRUE(upgrade_view_socket(s));
  server->stop();
  server.reset();
  // The socket ends: reads return end of stream (after any frames already sent).
  bool ended = false;
  for (int i = 0; i < 1000 && !ended; ++i) ended = !read_ws_frame(s, 1000ms);
  EXPECT_TRUE(ended);
  ServerConfig bad = config();
  bad.host = "not-an-address";
  try {
    ViewServer refused(bad, counting.source());
    FAIL() << "a host name was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'not-an-address' is not an IP address"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace urteleop::view
