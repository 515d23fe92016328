#pragma once
// The live view's HTTP and WebSocket server (docs/VIEW.md): serves the page and three.js from
// directories on disk, and pushes the newest state frame to every WebSocket client at most
// `max_rate_hz` times a second. A client still busy with its previous frame misses the new one
// (counted as dropped): each client has at most one frame in flight, so nothing queues.
// One thread of its own; the frame source is called on that thread only.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

namespace urteleop::view {

struct ServerConfig {
  std::string host{"127.0.0.1"};   // loopback unless the user asks for another address
  std::uint16_t port{0};           // 0: the system picks one
  std::string web_root{};          // the page: index.html, *.js, *.css
  std::string three_root{};        // three.js (Debian: /usr/share/javascript/three), served under /three/
  double max_rate_hz{60.0};        // frames per second per client, at most
  int send_buffer_bytes{0};        // SO_SNDBUF of each client socket; 0: the system's default
  int max_clients{16};             // further WebSocket clients are refused (503)
  std::size_t recent_frames{256};  // frames kept for GET /frame?seq=N (the browser test's check)
};

/// What the server asks its owner for; every function runs on the server's thread.
struct FrameSource {
  std::function<std::string()> hello;             // sent once to each new client
  std::function<bool(std::string&)> frame;        // the newest frame; false: nothing new since the last call
  std::function<void(std::string_view)> message;  // a text message from a page (replay seek/play)
};

struct ServerStats {
  std::uint64_t clients{0};         // WebSocket clients connected now
  std::uint64_t clients_total{0};   // accepted since start
  std::uint64_t frames_sent{0};     // frames handed to clients (summed over clients)
  std::uint64_t frames_dropped{0};  // frames a busy client missed
  std::uint64_t http_requests{0};
  std::uint64_t bad_requests{0};  // answered 4xx/5xx
  std::uint64_t reports{0};       // POST /report bodies received
};

class ViewServer {
 public:
  /// Binds at once (throws std::runtime_error naming the address when it cannot); serves after start().
  ViewServer(ServerConfig config, FrameSource source);
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  void start();
  void stop();  // closes every connection; idempotent

  std::uint16_t port() const;
  std::string url() const;  // http://HOST:PORT/
  ServerStats stats() const;
  /// The last body a page POSTed to /report (its own counters), empty when none.
  std::string last_report() const;

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

/// The page's directory: $URTELEOP_VIEW_DIR, else the installed share directory, else the
/// source tree's (a binary run from its build tree). Throws when none holds index.html.
std::string find_web_root();
/// three.js: $URTELEOP_THREE_DIR, else Debian's libjs-three. Throws when three.module.js is absent.
std::string find_three_root();

}  // namespace urteleop::view
