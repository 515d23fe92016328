#include "urteleop/view/server.hpp"

// Boost.Beast (and so Boost.Asio) stays in this file: nothing of it is in the public header.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#pragma GCC diagnostic pop

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#ifndef URTELEOP_VIEW_INSTALL_DIR
#define URTELEOP_VIEW_INSTALL_DIR ""
#endif
#ifndef URTELEOP_VIEW_SOURCE_DIR
#define URTELEOP_VIEW_SOURCE_DIR ""
#endif

namespace urteleop::view {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using Tcp = asio::ip::tcp;

namespace {

constexpr std::size_t kMaxRequestBodyBytes = 64 * 1024;
constexpr std::size_t kMaxMessageBytes = 4096;

bool file_exists(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return f.good();
}

std::string_view content_type(std::string_view path) {
  const auto ends = [&](std::string_view ext) {
    return path.size() >= ext.size() && path.substr(path.size() - ext.size()) == ext;
  };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js")) return "text/javascript; charset=utf-8";  // ES modules need a JavaScript type
  if (ends(".css")) return "text/css; charset=utf-8";
  if (ends(".json")) return "application/json";
  if (ends(".png")) return "image/png";
  if (ends(".svg")) return "image/svg+xml";
  return "application/octet-stream";
}

// A request path that names a file under a root: letters, digits and . _ - /, no "..", no
// leading dot in any part. Anything else is refused before the file system is asked.
bool safe_relative_path(std::string_view p) {
  if (p.empty() || p.size() > 200) return false;
  char previous = '/';
  for (char c : p) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                    c == '_' || c == '-' || c == '/';
    if (!ok) return false;
    if (c == '.' && previous == '/') return false;  // "..", ".hidden"
    previous = c;
  }
  return true;
}

}  // namespace

struct ViewServer::Impl : std::enable_shared_from_this<ViewServer::Impl> {
  class WsSession;
  class HttpSession;

  ServerConfig config;
  FrameSource source;
  asio::io_context io{1};
  Tcp::acceptor acceptor{io};
  asio::steady_timer tick{io};
  std::thread thread;
  std::atomic<bool> started{false};
  std::atomic<bool> stopped{false};
  std::uint16_t bound_port{0};

  std::vector<std::weak_ptr<WsSession>> clients;                                    // io thread only
  std::vector<std::weak_ptr<HttpSession>> http_sessions;                            // io thread only, closed on stop
  std::deque<std::pair<std::uint64_t, std::shared_ptr<const std::string>>> recent;  // guarded by mutex
  std::uint64_t frame_seq{0};

  mutable std::mutex mutex;  // recent, report
  std::string report;

  std::atomic<std::uint64_t> clients_now{0}, clients_total{0}, frames_sent{0}, frames_dropped{0}, http_requests{0},
      bad_requests{0}, reports{0};

  void bind() {
    beast::error_code ec;
    const asio::ip::address address = asio::ip::make_address(config.host, ec);
    if (ec) throw std::runtime_error("view: '" + config.host + "' is not an IP address");
    const Tcp::endpoint endpoint(address, config.port);
    const std::string where = config.host + ":" + std::to_string(config.port);
    acceptor.open(endpoint.protocol(), ec);
    if (!ec) acceptor.set_option(asio::socket_base::reuse_address(true), ec);
    if (!ec) acceptor.bind(endpoint, ec);
    if (!ec) acceptor.listen(asio::socket_base::max_listen_connections, ec);
    if (ec) throw std::runtime_error("view: cannot listen on " + where + ": " + ec.message());
    bound_port = acceptor.local_endpoint().port();
  }

  void accept();
  void schedule_tick();
  void broadcast();
  void close_all();

  std::shared_ptr<const std::string> recent_frame(std::uint64_t seq) const {
    std::lock_guard lock(mutex);
    for (const auto& [s, f] : recent) {
      if (s == seq) return f;
    }
    return nullptr;
  }
};

// One WebSocket client: at most one write in flight; a frame that comes while it is busy is
// dropped for this client (the next one carries the newer state anyway).
class ViewServer::Impl::WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(std::shared_ptr<Impl> server, Tcp::socket socket) : server_(std::move(server)), ws_(std::move(socket)) {}

  void start(http::request<http::string_body> request) {
    request_ = std::move(request);  // must outlive the asynchronous accept
    ws_.read_message_max(kMaxMessageBytes);
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, "urteleop-view"); }));
    ws_.async_accept(request_, [self = shared_from_this()](beast::error_code ec) { self->on_accept(ec); });
  }

  // Sends `frame` unless a write is still in flight. Returns whether it was sent.
  bool offer(const std::shared_ptr<const std::string>& frame) {
    if (!open_ || writing_) return false;
    write(frame);
    return true;
  }

  void close() {
    open_ = false;
    if (counted_) {
      counted_ = false;
      server_->clients_now.fetch_sub(1);
    }
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().shutdown(Tcp::socket::shutdown_both, ec);
    beast::get_lowest_layer(ws_).socket().close(ec);
  }

  bool open() const { return open_; }

 private:
  void on_accept(beast::error_code ec) {
    if (ec) {
      server_->bad_requests.fetch_add(1);
      return;
    }
    if (server_->stopped.load()) {  // the handshake finished after stop() closed the others
      close();
      return;
    }
    open_ = true;
    counted_ = true;
    server_->clients_now.fetch_add(1);
    server_->clients_total.fetch_add(1);
    server_->clients.push_back(weak_from_this());
    ws_.text(true);
    ws_.auto_fragment(false);  // one frame per message: simpler for every client, and no slower
    if (server_->source.hello) write(std::make_shared<const std::string>(server_->source.hello()));
    read();
  }

  void write(std::shared_ptr<const std::string> frame) {
    writing_ = true;
    ws_.async_write(asio::buffer(*frame), [self = shared_from_this(), frame](beast::error_code ec, std::size_t) {
      self->writing_ = false;
      if (ec) self->finish();
    });
  }

  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) {
        self->finish();
        return;
      }
      if (self->server_->source.message && self->ws_.got_text()) {
        const std::string text = beast::buffers_to_string(self->buffer_.data());
        self->server_->source.message(text);
      }
      self->buffer_.consume(self->buffer_.size());
      self->read();
    });
  }

  void finish() { close(); }

  std::shared_ptr<Impl> server_;
  http::request<http::string_body> request_;
  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  bool open_{false};
  bool writing_{false};
  bool counted_{false};  // in clients_now
};

// One HTTP connection: files, /report, /frame, and the upgrade to a WebSocket on /ws.
class ViewServer::Impl::HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(std::shared_ptr<Impl> server, Tcp::socket socket)
      : server_(std::move(server)), stream_(std::move(socket)) {}

  void start() { read(); }

 private:
  void read() {
    if (server_->stopped.load()) {
      abort();
      return;
    }
    parser_.emplace();
    parser_->body_limit(kMaxRequestBodyBytes);
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, *parser_,
                     [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    if (ec == http::error::end_of_stream || ec == asio::error::eof || ec == beast::error::timeout ||
        ec == asio::error::connection_reset || ec == asio::error::operation_aborted) {
      close();
      return;
    }
    if (ec) {
      // Not HTTP: say so in plain text and close.
      reply_error(http::status::bad_request, "bad request: " + ec.message(), 11, false);
      return;
    }
    http::request<http::string_body> req = parser_->release();
    server_->http_requests.fetch_add(1);
    if (websocket::is_upgrade(req)) {
      if (req.target() != "/ws") {
        reply_error(http::status::not_found, "no WebSocket at " + std::string(req.target()) + " (use /ws)",
                    req.version(), false);
        return;
      }
      if (server_->clients_now.load() >= static_cast<std::uint64_t>(server_->config.max_clients)) {
        reply_error(http::status::service_unavailable,
                    "too many view clients (" + std::to_string(server_->config.max_clients) + ")", req.version(),
                    false);
        return;
      }
      stream_.expires_never();
      std::make_shared<WsSession>(server_, stream_.release_socket())->start(std::move(req));
      return;
    }
    handle(req);
  }

  void handle(const http::request<http::string_body>& req) {
    const std::string target(req.target());
    const std::string path = target.substr(0, target.find('?'));
    const std::string query = target.find('?') == std::string::npos ? "" : target.substr(target.find('?') + 1);
    const bool keep = req.keep_alive();
    if (path == "/report") {
      if (req.method() != http::verb::post && req.method() != http::verb::get) {
        reply_error(http::status::method_not_allowed, "/report takes GET or POST", req.version(), keep);
        return;
      }
      if (req.method() == http::verb::post) {
        {
          std::lock_guard lock(server_->mutex);
          server_->report = req.body();
        }
        server_->reports.fetch_add(1);
        reply(http::status::no_content, "", "text/plain", req.version(), keep);
        return;
      }
      std::string body;
      {
        std::lock_guard lock(server_->mutex);
        body = server_->report;
      }
      reply(http::status::ok, body.empty() ? "{}" : body, "application/json", req.version(), keep);
      return;
    }
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      reply_error(http::status::method_not_allowed,
                  std::string(req.method_string()) + " " + path + ": only GET is served here", req.version(), keep);
      return;
    }
    if (path == "/frame") {
      std::uint64_t seq = 0;
      if (query.rfind("seq=", 0) != 0 || query.size() <= 4 ||
          query.find_first_not_of("0123456789", 4) != std::string::npos) {
        reply_error(http::status::bad_request, "/frame needs ?seq=N (a frame number)", req.version(), keep);
        return;
      }
      seq = std::strtoull(query.c_str() + 4, nullptr, 10);
      const auto frame = server_->recent_frame(seq);
      if (!frame) {
        reply_error(http::status::not_found, "frame " + std::to_string(seq) + " is not among the recent frames",
                    req.version(), keep);
        return;
      }
      reply(http::status::ok, *frame, "application/json", req.version(), keep);
      return;
    }
    std::string file;
    if (path == "/" || path == "/index.html") {
      file = server_->config.web_root + "/index.html";
    } else if (path.rfind("/three/", 0) == 0 && safe_relative_path(path.substr(7))) {
      file = server_->config.three_root + "/" + path.substr(7);
    } else if (safe_relative_path(path.substr(1))) {
      file = server_->config.web_root + path;
    } else {
      reply_error(http::status::bad_request, "bad path: " + path, req.version(), keep);
      return;
    }
    std::ifstream in(file, std::ios::binary);
    if (!in) {
      reply_error(http::status::not_found, "not found: " + path, req.version(), keep);
      return;
    }
    std::ostringstream content;
    content << in.rdbuf();
    // three.js is a package's fixed file: a browser may keep it (and its compiled code) for an
    // hour. The page's own files are never cached, so a rebuilt page is always the one served.
    reply(http::status::ok, content.str(), content_type(file), req.version(), keep, req.method() == http::verb::head,
          path.rfind("/three/", 0) == 0 ? "max-age=3600" : "no-store");
  }

  void reply_error(http::status status, const std::string& text, unsigned version, bool keep) {
    server_->bad_requests.fetch_add(1);
    reply(status, text + "\n", "text/plain; charset=utf-8", version, keep);
  }

  void reply(http::status status, std::string body, std::string_view type, unsigned version, bool keep,
             bool head = false, const char* cache = "no-store") {
    auto res = std::make_shared<http::response<http::string_body>>(status, version);
    res->set(http::field::server, "urteleop-view");
    res->set(http::field::content_type, beast::string_view(type.data(), type.size()));
    res->set(http::field::cache_control, cache);
    res->keep_alive(keep);
    const std::size_t length = body.size();
    if (!head) res->body() = std::move(body);
    res->content_length(length);
    http::async_write(stream_, *res, [self = shared_from_this(), res, keep](beast::error_code ec, std::size_t) {
      if (ec || !keep) {
        self->close();
        return;
      }
      self->read();
    });
  }

 public:
  void close() {
    beast::error_code ec;
    stream_.socket().shutdown(Tcp::socket::shutdown_send, ec);
  }
  void abort() {
    beast::error_code ec;
    stream_.socket().close(ec);
  }

 private:
  std::shared_ptr<Impl> server_;
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

void ViewServer::Impl::accept() {
  acceptor.async_accept(asio::make_strand(io), [self = shared_from_this()](beast::error_code ec, Tcp::socket socket) {
    if (ec == asio::error::operation_aborted || self->stopped.load() || !self->acceptor.is_open()) return;
    if (ec) {  // one connection failed (reset before it was accepted, out of descriptors): keep listening
      self->accept();
      return;
    }
    if (self->config.send_buffer_bytes > 0) {
      beast::error_code ignored;
      socket.set_option(asio::socket_base::send_buffer_size(self->config.send_buffer_bytes), ignored);
    }
    auto session = std::make_shared<HttpSession>(self, std::move(socket));
    std::erase_if(self->http_sessions, [](const std::weak_ptr<HttpSession>& w) { return w.expired(); });
    self->http_sessions.push_back(session);
    session->start();
    self->accept();
  });
}

void ViewServer::Impl::schedule_tick() {
  const double rate = config.max_rate_hz > 0.0 ? config.max_rate_hz : 60.0;
  tick.expires_after(std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / rate)));
  tick.async_wait([self = shared_from_this()](beast::error_code ec) {
    if (ec || self->stopped.load()) return;
    self->broadcast();
    self->schedule_tick();
  });
}

void ViewServer::Impl::broadcast() {
  std::erase_if(clients, [](const std::weak_ptr<WsSession>& w) {
    const auto c = w.lock();
    return !c || !c->open();
  });
  if (clients.empty() || !source.frame) return;
  std::string text;
  if (!source.frame(text)) return;
  ++frame_seq;
  // Every frame object gets its number first, so that a page can name the frame it shows.
  if (!text.empty() && text[0] == '{') text.insert(1, "\"seq\":" + std::to_string(frame_seq) + ",");
  auto frame = std::make_shared<const std::string>(std::move(text));
  {
    std::lock_guard lock(mutex);
    recent.emplace_back(frame_seq, frame);
    while (recent.size() > config.recent_frames) recent.pop_front();
  }
  for (const auto& w : clients) {
    if (const auto c = w.lock()) {
      if (c->offer(frame)) {
        frames_sent.fetch_add(1);
      } else {
        frames_dropped.fetch_add(1);
      }
    }
  }
}

void ViewServer::Impl::close_all() {
  beast::error_code ec;
  acceptor.close(ec);
  tick.cancel();
  for (const auto& w : clients) {
    if (const auto c = w.lock()) c->close();
  }
  clients.clear();
  for (const auto& w : http_sessions) {
    if (const auto h = w.lock()) h->abort();
  }
  http_sessions.clear();
}

ViewServer::ViewServer(ServerConfig config, FrameSource source) : impl_(std::make_shared<Impl>()) {
  impl_->config = std::move(config);
  impl_->source = std::move(source);
  impl_->bind();
}

ViewServer::~ViewServer() { stop(); }

void ViewServer::start() {
  if (impl_->started.exchange(true)) return;
  impl_->accept();
  impl_->schedule_tick();
  impl_->thread = std::thread([impl = impl_] { impl->io.run(); });
}

void ViewServer::stop() {
  if (impl_->stopped.exchange(true)) return;
  if (impl_->thread.joinable()) {
    // Every socket, the acceptor and the timer close, so run() returns once their handlers have
    // run (which also releases the sessions: nothing is left holding the server).
    asio::post(impl_->io, [impl = impl_] { impl->close_all(); });
    impl_->thread.join();
  } else {
    impl_->close_all();
  }
}

std::uint16_t ViewServer::port() const { return impl_->bound_port; }

std::string ViewServer::url() const {
  const bool v6 = impl_->config.host.find(':') != std::string::npos;
  return "http://" + (v6 ? "[" + impl_->config.host + "]" : impl_->config.host) + ":" + std::to_string(port()) + "/";
}

ServerStats ViewServer::stats() const {
  ServerStats s;
  s.clients = impl_->clients_now.load();
  s.clients_total = impl_->clients_total.load();
  s.frames_sent = impl_->frames_sent.load();
  s.frames_dropped = impl_->frames_dropped.load();
  s.http_requests = impl_->http_requests.load();
  s.bad_requests = impl_->bad_requests.load();
  s.reports = impl_->reports.load();
  return s;
}

std::string ViewServer::last_report() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->report;
}

std::string find_web_root() {
  std::vector<std::string> tried;
  for (const char* candidate :
       {static_cast<const char*>(std::getenv("URTELEOP_VIEW_DIR")), static_cast<const char*>(URTELEOP_VIEW_INSTALL_DIR),
        static_cast<const char*>(URTELEOP_VIEW_SOURCE_DIR)}) {
    if (candidate == nullptr || *candidate == '\0') continue;
    if (file_exists(std::string(candidate) + "/index.html")) return candidate;
    tried.emplace_back(candidate);
  }
  std::string list;
  for (const std::string& t : tried) list += (list.empty() ? "" : ", ") + t;
  throw std::runtime_error("view: the page (index.html) is in none of: " + (list.empty() ? "(no directory)" : list) +
                           " (set URTELEOP_VIEW_DIR)");
}

std::string find_three_root() {
  const char* env = std::getenv("URTELEOP_THREE_DIR");
  const std::string dir = env != nullptr && *env != '\0' ? env : "/usr/share/javascript/three";
  if (!file_exists(dir + "/build/three.module.js")) {
    throw std::runtime_error("view: three.js is not in " + dir +
                             " (install Debian's libjs-three, or set URTELEOP_THREE_DIR)");
  }
  return dir;
}

}  // namespace urteleop::view
