#pragma once
// A plain blocking TCP client for the server tests (POSIX sockets, poll timeouts), so the tests
// talk to SimServer exactly as an outside program would. Every wait has a generous timeout and
// the tests wait on conditions, never on durations.

#include "urteleop/sim/server/server.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace urteleop::sim::testing {

inline constexpr int kTimeoutMs = 10000;

template <typename F>
bool wait_until(F&& condition, int timeout_ms = kTimeoutMs) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return condition();
}

class Connection {
 public:
  Connection() = default;
  /// Connects to 127.0.0.1:port; `receive_buffer` > 0 shrinks SO_RCVBUF first (slow clients).
  explicit Connection(std::uint16_t port, int receive_buffer = 0) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    if (receive_buffer > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof receive_buffer);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(port);
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
      ::close(fd_);
      fd_ = -1;
    }
  }
  /// Takes over a connected socket.
  static Connection adopt(int fd) {
    Connection c;
    c.fd_ = fd;
    return c;
  }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  Connection& operator=(Connection&& other) noexcept {
    if (this != &other) {
      if (fd_ >= 0) ::close(fd_);
      fd_ = other.fd_;
      buffer_ = std::move(other.buffer_);
      peer_closed_ = other.peer_closed_;
      other.fd_ = -1;
    }
    return *this;
  }
  Connection(Connection&& other) noexcept : fd_{other.fd_}, buffer_{std::move(other.buffer_)} { other.fd_ = -1; }
  ~Connection() {
    if (fd_ >= 0) ::close(fd_);
  }

  bool ok() const { return fd_ >= 0; }
  /// Half-closes: no more bytes from this side (shutdown SHUT_WR); reading goes on.
  bool shutdown_sending() { return ::shutdown(fd_, SHUT_WR) == 0; }
  /// True when the peer has closed the connection (seen by a read).
  bool peer_closed() const { return peer_closed_; }

  bool send(std::string_view bytes) {
    std::size_t sent = 0;
    while (sent < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) return false;
      sent += static_cast<std::size_t>(n);
    }
    return true;
  }
  bool send(const std::vector<std::uint8_t>& bytes) {
    return send(std::string_view{reinterpret_cast<const char*>(bytes.data()), bytes.size()});
  }

  /// Reads until `n` bytes are buffered; false on timeout or when the peer closed first.
  bool fill(std::size_t n, int timeout_ms = kTimeoutMs) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (buffer_.size() < n) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now());
      if (left.count() <= 0) return false;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) return false;
      char chunk[65536];
      const ssize_t got = ::recv(fd_, chunk, sizeof chunk, 0);
      if (got <= 0) {
        peer_closed_ = true;
        return false;
      }
      buffer_.append(chunk, static_cast<std::size_t>(got));
    }
    return true;
  }

  std::optional<std::string> read_line(int timeout_ms = kTimeoutMs) {
    for (;;) {
      const std::size_t newline = buffer_.find('\n');
      if (newline != std::string::npos) {
        std::string line = buffer_.substr(0, newline);
        buffer_.erase(0, newline + 1);
        return line;
      }
      if (!fill(buffer_.size() + 1, timeout_ms)) return std::nullopt;
    }
  }

  /// One length-prefixed packet: `length_bytes` = 4 (primary, realtime) or 2 (RTDE).
  std::optional<std::vector<std::uint8_t>> read_packet(std::size_t length_bytes, int timeout_ms = kTimeoutMs) {
    if (!fill(length_bytes, timeout_ms)) return std::nullopt;
    std::size_t length = 0;
    for (std::size_t i = 0; i < length_bytes; ++i) {
      length = (length << 8U) | static_cast<unsigned char>(buffer_[i]);
    }
    if (length < length_bytes || !fill(length, timeout_ms)) return std::nullopt;
    std::vector<std::uint8_t> packet(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(length));
    buffer_.erase(0, length);
    return packet;
  }

  /// True once the server has closed the connection (reads and discards until then).
  bool wait_closed(int timeout_ms = kTimeoutMs) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (!peer_closed_ && std::chrono::steady_clock::now() < end) {
      buffer_.clear();
      (void)fill(1, 50);
    }
    return peer_closed_;
  }

 private:
  int fd_{-1};
  std::string buffer_{};
  bool peer_closed_{false};
};

/// A server on 127.0.0.1 with every port chosen by the system.
inline ServerConfig loopback_config(ControllerSeries series = ControllerSeries::cb3) {
  ServerConfig config{};
  config.ports = ServerPorts::ephemeral();
  config.controller.series = series;
  config.unlock_delay_s = 0.0;
  return config;
}

}  // namespace urteleop::sim::testing
