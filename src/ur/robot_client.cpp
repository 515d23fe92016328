// RobotClient: the I/O thread (connect, receive, watch, reconnect) and the control thread's
// non-blocking send path. Everything socket-related runs on the I/O thread's io_context; the
// control thread touches only the latest-value box, a few atomics and the script socket's file
// descriptor, which the I/O thread retires before closing it (see ScriptHandle).

#include "urteleop/ur/robot_client.hpp"
#include "urteleop/runtime/realtime.hpp"

#include "urteleop/runtime/clock.hpp"
#include "urteleop/runtime/futex.hpp"
#include "urteleop/runtime/spsc_queue.hpp"
#include "urteleop/ur/primary.hpp"
#include "urteleop/ur/realtime.hpp"
#include "urteleop/ur/rtde.hpp"
#include "urteleop/ur/stream_framer.hpp"

// Asio's scheduler trips GCC's flow-based null-dereference check after inlining (a false
// positive in a system header that SYSTEM includes cannot silence).
#pragma GCC diagnostic ignored "-Wnull-dereference"
#include <asio/connect.hpp>
#include <asio/io_context.hpp>
#include <asio/ip/tcp.hpp>
#include <asio/post.hpp>
#include <asio/steady_timer.hpp>
#include <asio/write.hpp>

#include <sys/socket.h>
#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <limits>
#include <span>
#include <stdexcept>
#include <thread>

namespace urteleop::ur {

namespace {

using asio::ip::tcp;
using Text = std::array<char, 120>;

struct ErrorText {
  Text text{};
};

__attribute__((format(printf, 2, 3))) void format_text(Text& out, const char* format, ...) {
  va_list args;
  va_start(args, format);
  std::vsnprintf(out.data(), out.size(), format, args);
  va_end(args);
}

std::chrono::nanoseconds to_duration(double seconds) { return std::chrono::nanoseconds(runtime::s_to_ns(seconds)); }

constexpr std::uint32_t kRuntimeStatePlaying = 2;

void set6(const RtdeValue& v, std::array<double, 6>& out) noexcept {
  for (std::size_t j = 0; j < 6; ++j) out[j] = v.real[j];
}

// The RTDE output recipe the client asks for: one row per variable, in recipe order, with
// where it lands in RobotState. A new variable is one row.
struct RtdeOutputRow {
  std::string_view name;
  void (*set)(const RtdeValue& value, RobotState& out) noexcept;
};
constexpr std::array kRtdeOutputRows{
    RtdeOutputRow{"timestamp", [](const RtdeValue& v, RobotState& o) noexcept { o.controller_time_s = v.as_double(); }},
    RtdeOutputRow{"actual_q", [](const RtdeValue& v, RobotState& o) noexcept { set6(v, o.q); }},
    RtdeOutputRow{"actual_qd", [](const RtdeValue& v, RobotState& o) noexcept { set6(v, o.qd); }},
    RtdeOutputRow{"actual_TCP_pose", [](const RtdeValue& v, RobotState& o) noexcept { set6(v, o.tcp_pose); }},
    RtdeOutputRow{"actual_TCP_speed", [](const RtdeValue& v, RobotState& o) noexcept { set6(v, o.tcp_twist); }},
    RtdeOutputRow{"actual_TCP_force", [](const RtdeValue& v, RobotState& o) noexcept { set6(v, o.tcp_force); }},
    RtdeOutputRow{"robot_mode", [](const RtdeValue& v,
                                   RobotState& o) noexcept { o.robot_mode = static_cast<RobotMode>(v.as_int32()); }},
    RtdeOutputRow{"safety_mode", [](const RtdeValue& v,
                                    RobotState& o) noexcept { o.safety_mode = static_cast<SafetyMode>(v.as_int32()); }},
    RtdeOutputRow{
        "runtime_state",
        [](const RtdeValue& v, RobotState& o) noexcept { o.program_running = v.as_uint32() == kRuntimeStatePlaying; }},
    RtdeOutputRow{"speed_scaling", [](const RtdeValue& v, RobotState& o) noexcept { o.speed_scaling = v.as_double(); }},
};
constexpr std::size_t kRtdeOutputCount = kRtdeOutputRows.size();

// The names, comma-separated, as the setup request sends them (built from the table).
constexpr std::size_t rtde_outputs_length() {
  std::size_t n = kRtdeOutputCount - 1;
  for (const RtdeOutputRow& row : kRtdeOutputRows) n += row.name.size();
  return n;
}
constexpr std::array<char, rtde_outputs_length()> join_rtde_outputs() {
  std::array<char, rtde_outputs_length()> out{};
  std::size_t at = 0;
  for (std::size_t i = 0; i < kRtdeOutputCount; ++i) {
    if (i > 0) out[at++] = ',';
    for (char c : kRtdeOutputRows[i].name) out[at++] = c;
  }
  return out;
}
constexpr std::array kRtdeOutputChars = join_rtde_outputs();
constexpr std::string_view kRtdeOutputs{kRtdeOutputChars.data(), kRtdeOutputChars.size()};

// The program transport adds the program's output registers (applied sequence, status) after
// these rows, in kProgramRegisters order.
void fill_from_rtde(const RtdeDataPackage& data, bool program, RobotState& out) noexcept {
  for (std::size_t i = 0; i < kRtdeOutputCount; ++i) kRtdeOutputRows[i].set(data.values[i], out);
  if (program) {
    out.applied_sequence = data.values[kRtdeOutputCount].as_int32();
    out.program_status = data.values[kRtdeOutputCount + 1].as_int32();
  }
}

std::string rtde_outputs_for(const RobotClientConfig& config) {
  std::string names{kRtdeOutputs};
  if (config.transport == Transport::program) names += "," + program_output_names(config.program);
  return names;
}

void require(bool ok, const char* field, const std::string& why) {
  if (!ok) throw std::invalid_argument(std::string("RobotClientConfig.") + field + ": " + why);
}

}  // namespace

void RobotClientConfig::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  require(!host.empty(), "host", "must not be empty");
  require(script_port != 0 || !connect_script, "script_port", "must not be 0");
  require(state_interface != StateInterface::realtime || realtime_port != 0, "realtime_port", "must not be 0");
  require(state_interface != StateInterface::rtde || rtde_port != 0, "rtde_port", "must not be 0");
  require(positive(connect_timeout_s), "connect_timeout_s", "must be a positive number of seconds");
  require(positive(controller_period_s), "controller_period_s", "must be a positive number of seconds");
  require(stale_after_cycles >= 1, "stale_after_cycles", "must be at least 1");
  require(std::isfinite(stale_reconnect_s) && stale_reconnect_s >= 0.0, "stale_reconnect_s",
          "must be 0 (never) or a positive number of seconds");
  require(positive(reconnect_initial_s), "reconnect_initial_s", "must be a positive number of seconds");
  require(positive(reconnect_max_s) && reconnect_max_s >= reconnect_initial_s, "reconnect_max_s",
          "must be a number of seconds no smaller than reconnect_initial_s");
  require(positive(rtde_frequency_hz) && rtde_frequency_hz <= 500.0, "rtde_frequency_hz", "must be in (0, 500]");
  require(rtde_protocol_version == 1 || rtde_protocol_version == 2, "rtde_protocol_version", "must be 1 or 2");
  if (transport == Transport::program) {
    require(state_interface == StateInterface::rtde, "state_interface",
            "must be rtde for the program transport (set-points go to RTDE input registers)");
    require(connect_script, "connect_script", "must be true for the program transport (the program is uploaded)");
    program.validate();
  }
}

// The script socket as the control thread sees it: 0 = none, else (generation << 32) | (fd + 1).
// The I/O thread clears it and then waits for an in-flight send to finish before it closes the
// descriptor (Dekker-style, both sides sequentially consistent), so the control thread never
// writes to a closed or reused descriptor and never waits itself.
class ScriptHandle {
 public:
  static std::uint64_t pack(std::uint32_t generation, int fd) {
    return (std::uint64_t{generation} << 32U) | static_cast<std::uint32_t>(fd + 1);
  }
  static std::uint32_t generation(std::uint64_t h) { return static_cast<std::uint32_t>(h >> 32U); }
  static int fd(std::uint64_t h) { return static_cast<int>(h & 0xffff'ffffU) - 1; }

  void publish(std::uint64_t handle) noexcept { handle_.store(handle, std::memory_order_seq_cst); }
  void retire() noexcept {
    handle_.store(0, std::memory_order_seq_cst);
    while (in_use_.load(std::memory_order_seq_cst)) std::this_thread::yield();
  }
  // Control thread: acquire, use the descriptor, release.
  std::uint64_t acquire() noexcept {
    in_use_.store(true, std::memory_order_seq_cst);
    return handle_.load(std::memory_order_seq_cst);
  }
  void release() noexcept { in_use_.store(false, std::memory_order_seq_cst); }

 private:
  std::atomic<std::uint64_t> handle_{0};
  std::atomic<bool> in_use_{false};
};

// A non-blocking writer to a socket the I/O thread owns: what a send could not write whole waits
// in `pending` and goes out first next time, so the controller never sees half a message followed
// by another. Control (sending) thread only, apart from the handle.
struct Outbox {
  ScriptHandle handle;
  std::span<char> pending;
  std::atomic<std::uint64_t>* bytes_sent{nullptr};
  std::size_t begin{0};
  std::size_t end{0};
  std::uint32_t generation{0};
};

struct RobotClient::Impl {
  explicit Impl(RobotClientConfig c)
      : config(std::move(c)),
        program(config.transport == Transport::program),
        rtde_outputs(rtde_outputs_for(config)),
        program_inputs(program ? program_input_names(config.program) : std::string{}),
        program_script(program ? render_control_program(config.program) : std::string{}),
        framer(config.state_interface == StateInterface::rtde ? StreamFramer::Protocol::rtde
                                                              : StreamFramer::Protocol::realtime) {
    script_out.pending = pending;
    script_out.bytes_sent = &script_bytes_sent;
    rtde_out.pending = rtde_pending;
    rtde_out.bytes_sent = &rtde_bytes_sent;
  }

  RobotClientConfig config;
  const bool program;
  const std::string rtde_outputs;
  const std::string program_inputs;
  const std::string program_script;
  asio::io_context io;
  std::thread thread;
  bool started{false};

  // Shared with other threads.
  runtime::LatestBox<RobotState> box;
  runtime::LatestBox<ErrorText> last_error;
  runtime::SpscQueue<ClientEvent, 256> events;
  std::atomic<ConnectionState> connection{ConnectionState::stopped};
  std::atomic<bool> has_state{false};
  std::atomic<bool> stale{false};
  std::atomic<bool> protective_stop{false};
  std::atomic<std::uint64_t> packets{0};
  std::atomic<std::uint64_t> state_reads{0};
  std::atomic<std::uint64_t> decode_errors{0};
  std::atomic<std::uint64_t> connects{0};
  std::atomic<std::uint64_t> connection_losses{0};
  std::atomic<std::uint64_t> failed_attempts{0};
  std::atomic<std::uint64_t> script_bytes_sent{0};
  std::atomic<std::uint64_t> script_bytes_received{0};
  std::atomic<std::uint64_t> events_dropped{0};
  std::atomic<std::uint64_t> out_of_order{0};
  std::atomic<int> rtde_version{0};
  std::atomic<std::uint64_t> rtde_bytes_sent{0};
  std::atomic<std::uint64_t> program_uploads{0};
  std::atomic<std::uint64_t> setpoints_sent{0};
  std::atomic<std::int32_t> last_setpoint_sequence{0};
  std::atomic<std::uint64_t> program_errors{0};
  // Bumped after every published state; wait_for_state_after() sleeps on it.
  runtime::FutexSignal state_signal{};

  // I/O thread only.
  tcp::socket state_socket{io};
  tcp::socket script_socket{io};
  asio::steady_timer connect_timer{io};
  asio::steady_timer backoff_timer{io};
  asio::steady_timer watchdog{io};
  std::uint32_t generation{0};
  bool attempt_open{false};  // a connect attempt of this generation is in progress
  bool link_up{false};       // this generation's sockets are connected
  int connects_pending{0};
  bool shutting_down{false};
  double backoff_s{0};
  std::int64_t connected_ns{0};
  std::int64_t last_packet_ns{0};
  StreamFramer framer;
  RealtimeState realtime_packet{};
  RobotState state{};
  // The newest controller time published on this connection; NaN until the first packet.
  double newest_controller_time_s{std::numeric_limits<double>::quiet_NaN()};
  double previous_controller_time_s{0};  // of the last package published (RobotState::previous_*)
  RobotState send_state{};  // send()'s last consistent read of the box (control thread only)
  StreamFramer script_framer{StreamFramer::Protocol::primary};  // robot messages on the script port
  // RTDE session (I/O thread).
  enum class RtdePhase : std::uint8_t { version, setup, setup_inputs, start, streaming };
  RtdePhase rtde_phase{RtdePhase::version};
  // Program transport: the input recipe, set up before start. Written only while the RTDE
  // outbox's handle is retired; the control thread reads it after acquiring the handle.
  RtdeRecipe input_recipe{};
  std::uint16_t rtde_protocol{kRtdeProtocolV2};
  RtdeDecodePlan rtde_plan{};  // the output recipe, resolved once when the controller confirms it
  RtdeDataPackage rtde_data{};
  std::array<std::uint8_t, 1024> rtde_request{};

  // Control (sending) thread only.
  ScriptBuffer script_buffer;
  std::array<char, kMaxScriptBytes> pending{};
  Outbox script_out;
  std::array<char, 256> rtde_pending{};
  Outbox rtde_out;
  RtdeDataPackage setpoint_package{};
  std::array<std::uint8_t, 256> setpoint_bytes{};
  std::int32_t next_sequence{1};
  std::int64_t last_upload_ns{0};  // engage(): when it last uploaded

  // ---- I/O thread ------------------------------------------------------------------------------

  void emit(ClientEventKind kind, const Text& detail, double backoff = 0.0) {
    ClientEvent event;
    event.kind = kind;
    event.time_ns = runtime::steady_now_ns();
    event.backoff_s = backoff;
    event.detail = detail;
    if (!events.try_push(event)) events_dropped.fetch_add(1, std::memory_order_relaxed);
  }
  void emit(ClientEventKind kind) { emit(kind, Text{}); }

  void record_error(const Text& text) { last_error.publish(ErrorText{text}); }

  std::uint16_t state_port() const {
    return config.state_interface == StateInterface::rtde ? config.rtde_port : config.realtime_port;
  }

  void begin_connect() {
    if (shutting_down) return;
    ++generation;
    attempt_open = true;
    link_up = false;
    connection.store(ConnectionState::connecting, std::memory_order_release);
    asio::error_code ec;
    tcp::resolver resolver(io);
    const auto endpoints = resolver.resolve(config.host, "", ec);
    if (ec || endpoints.empty()) {
      Text why;
      format_text(why, "cannot resolve host '%s': %s", config.host.c_str(), ec.message().c_str());
      fail_attempt(why);
      return;
    }
    const asio::ip::address address = endpoints.begin()->endpoint().address();
    const std::uint32_t gen = generation;
    connects_pending = config.connect_script ? 2 : 1;
    connect_one(state_socket, tcp::endpoint(address, state_port()), gen, "state");
    if (config.connect_script) {
      connect_one(script_socket, tcp::endpoint(address, config.script_port), gen, "script");
    }
    connect_timer.expires_after(to_duration(config.connect_timeout_s));
    connect_timer.async_wait([this, gen](const asio::error_code& error) {
      if (error || gen != generation || !attempt_open) return;
      Text why;
      format_text(why, "connect to %s timed out after %g s", config.host.c_str(), config.connect_timeout_s);
      fail_attempt(why);
    });
  }

  void connect_one(tcp::socket& socket, const tcp::endpoint& endpoint, std::uint32_t gen, const char* role) {
    socket.async_connect(endpoint, [this, &socket, endpoint, gen, role](const asio::error_code& error) {
      if (gen != generation || !attempt_open) return;
      if (error) {
        Text why;
        format_text(why, "connect %s socket to %s:%u: %s", role, endpoint.address().to_string().c_str(),
                    static_cast<unsigned>(endpoint.port()), error.message().c_str());
        fail_attempt(why);
        return;
      }
      asio::error_code ignored;
      socket.set_option(tcp::no_delay(true), ignored);
      if (--connects_pending == 0) on_connected();
    });
  }

  void close_sockets() {
    script_out.handle.retire();
    rtde_out.handle.retire();
    asio::error_code ignored;
    state_socket.close(ignored);
    script_socket.close(ignored);
    connect_timer.cancel();
    watchdog.cancel();
  }

  void schedule_reconnect() {
    if (shutting_down) return;
    if (!config.reconnect) {
      connection.store(ConnectionState::stopped, std::memory_order_release);
      return;
    }
    connection.store(ConnectionState::backing_off, std::memory_order_release);
    backoff_timer.expires_after(to_duration(backoff_s));
    backoff_timer.async_wait([this](const asio::error_code& error) {
      if (!error) begin_connect();
    });
  }

  void grow_backoff() { backoff_s = std::min(backoff_s * 2.0, config.reconnect_max_s); }

  void fail_attempt(const Text& why) {
    if (!attempt_open) return;
    attempt_open = false;
    close_sockets();
    failed_attempts.fetch_add(1, std::memory_order_relaxed);
    record_error(why);
    emit(ClientEventKind::connect_failed, why, config.reconnect ? backoff_s : 0.0);
    schedule_reconnect();
    grow_backoff();
  }

  void on_connected() {
    attempt_open = false;
    link_up = true;
    connect_timer.cancel();
    backoff_s = config.reconnect_initial_s;
    connected_ns = runtime::steady_now_ns();
    last_packet_ns = 0;
    previous_controller_time_s = 0;
    newest_controller_time_s = std::numeric_limits<double>::quiet_NaN();  // a restarted controller's clock restarts
    has_state.store(false, std::memory_order_release);
    connects.fetch_add(1, std::memory_order_relaxed);
    connection.store(ConnectionState::connected, std::memory_order_release);
    if (config.connect_script) {
      script_out.handle.publish(ScriptHandle::pack(generation, script_socket.native_handle()));
      script_framer.reset();
      read_script(generation);
    }
    framer.reset();
    if (config.state_interface == StateInterface::rtde) begin_rtde(generation);
    read_state(generation);
    arm_watchdog(generation);
    emit(ClientEventKind::connected);
  }

  void lose_connection(const Text& why) {
    if (!link_up) return;
    link_up = false;
    close_sockets();
    has_state.store(false, std::memory_order_release);
    connection_losses.fetch_add(1, std::memory_order_relaxed);
    record_error(why);
    emit(ClientEventKind::connection_lost, why);
    schedule_reconnect();
    grow_backoff();
  }

  // For a read handler: false when the read belongs to a closed connection or failed (which
  // then ends this connection).
  bool read_succeeded(std::uint32_t gen, const asio::error_code& error, const char* role) {
    if (gen != generation || !link_up) return false;
    if (!error) return true;
    Text why;
    format_text(why, "%s connection: %s", role,
                error == asio::error::eof ? "closed by the controller" : error.message().c_str());
    lose_connection(why);
    return false;
  }

  // The script port sends the version message, 10 Hz state and robot messages: read it all (a
  // controller that cannot send may drop our scripts) and surface the errors among the messages.
  void read_script(std::uint32_t gen) {
    const MutableBytes area = script_framer.write_area();
    script_socket.async_read_some(
        asio::buffer(area.data(), area.size()), [this, gen](const asio::error_code& error, std::size_t n) {
          if (!read_succeeded(gen, error, "script")) return;
          script_framer.commit(n);
          script_bytes_received.fetch_add(n, std::memory_order_relaxed);
          for (;;) {
            const FramerOutput out = script_framer.next();
            if (out.event == FramerEvent::need_more) break;
            if (out.event == FramerEvent::error) {
              script_framer.reset();  // what we only watch: drop the bytes, keep the connection
              break;
            }
            on_script_packet(out.packet);
          }
          read_script(gen);
        });
  }

  void on_script_packet(Bytes packet) {
    const auto header = decode_primary_header(packet);
    if (!header.ok() || header->type != static_cast<std::uint8_t>(PrimaryPacketType::robot_message)) return;
    RobotMessage message;
    if (!decode_robot_message(packet, message).ok() || message.type != RobotMessageType::runtime_exception) return;
    program_errors.fetch_add(1, std::memory_order_relaxed);
    Text why;
    format_text(why, "controller error (line %d:%d): %.*s", message.line, message.column,
                static_cast<int>(message.text.size()), message.text.data());
    record_error(why);
    emit(ClientEventKind::program_error, why);
  }

  void read_state(std::uint32_t gen) {
    const MutableBytes area = framer.write_area();
    state_socket.async_read_some(
        asio::buffer(area.data(), area.size()), [this, gen](const asio::error_code& error, std::size_t n) {
          if (!read_succeeded(gen, error, "state")) return;
          framer.commit(n);
          state_reads.fetch_add(1, std::memory_order_relaxed);
          const std::int64_t received_ns = runtime::steady_now_ns();
          for (;;) {
            const FramerOutput out = framer.next();
            if (out.event == FramerEvent::need_more) break;
            if (out.event == FramerEvent::error) {
              decode_errors.fetch_add(1, std::memory_order_relaxed);
              Text why;
              format_text(why, "%s stream: %.*s at stream offset %zu", to_string(config.state_interface).data(),
                          static_cast<int>(out.error.what.size()), out.error.what.data(), out.error.offset);
              emit(ClientEventKind::protocol_error, why);
              lose_connection(why);
              return;
            }
            if (config.state_interface == StateInterface::rtde) {
              if (!on_rtde_packet(out.packet, out.stream_offset, received_ns)) return;
              continue;
            }
            const Status decoded = decode_realtime(out.packet, realtime_packet);
            if (!decoded.ok()) {
              // A well-framed packet with a bad field: skip it, keep the stream.
              decode_errors.fetch_add(1, std::memory_order_relaxed);
              Text why;
              format_text(why, "realtime packet at stream offset %zu: %.*s at offset %zu", out.stream_offset,
                          static_cast<int>(decoded.error().what.size()), decoded.error().what.data(),
                          decoded.error().offset);
              record_error(why);
              emit(ClientEventKind::protocol_error, why);
              continue;
            }
            fill_from_realtime(realtime_packet, state);
            publish_state(received_ns);
          }
          read_state(gen);
        });
  }

  // ---- RTDE handshake: protocol version (2, else 1), output recipe, start; then data packages.

  void begin_rtde(std::uint32_t gen) {
    rtde_protocol = static_cast<std::uint16_t>(config.rtde_protocol_version);
    rtde_version.store(0, std::memory_order_relaxed);
    rtde_phase = RtdePhase::version;
    send_rtde(gen, encode_request_protocol_version(rtde_protocol, rtde_request));
  }

  void send_rtde(std::uint32_t gen, const Result<std::size_t>& encoded) {
    if (!encoded.ok()) {
      Text why;
      format_text(why, "RTDE request could not be encoded: %.*s", static_cast<int>(encoded.error().what.size()),
                  encoded.error().what.data());
      lose_connection(why);
      return;
    }
    asio::async_write(
        state_socket, asio::buffer(rtde_request.data(), *encoded),
        [this, gen](const asio::error_code& error, std::size_t) { (void)read_succeeded(gen, error, "RTDE"); });
  }

  // Fails the connection with a protocol error; returns false for the caller to stop reading.
  bool rtde_failure(const Text& why) {
    decode_errors.fetch_add(1, std::memory_order_relaxed);
    emit(ClientEventKind::protocol_error, why);
    lose_connection(why);
    return false;
  }

  bool rtde_failure(const char* step, const WireError& error, std::size_t stream_offset) {
    Text why;
    format_text(why, "RTDE %s at stream offset %zu: %.*s at offset %zu", step, stream_offset,
                static_cast<int>(error.what.size()), error.what.data(), error.offset);
    return rtde_failure(why);
  }

  // A setup reply as a recipe of `expected` variables; a refusal (id 0, NOT_FOUND, IN_USE, another
  // count) fails the connection naming what was asked and answered, and gives nullopt.
  std::optional<RtdeRecipe> accepted_recipe(Bytes packet, RtdeMessageType type, std::string_view asked,
                                            std::size_t expected, std::size_t stream_offset) {
    const bool inputs = type == RtdeMessageType::setup_inputs;
    const auto reply = decode_setup_reply(packet, type, rtde_protocol);
    if (!reply.ok()) {
      (void)rtde_failure(inputs ? "setup inputs reply" : "setup outputs reply", reply.error(), stream_offset);
      return std::nullopt;
    }
    const auto recipe = recipe_from_types(reply->recipe_id, reply->types);
    // An output reply of protocol 1 carries no recipe id; an input reply always does (0: refused).
    if ((!inputs || reply->recipe_id != 0) && recipe.ok() && recipe->count == expected) return *recipe;
    Text why;
    format_text(why, "RTDE %s recipe refused: asked for %.*s, controller answered %.*s", inputs ? "input" : "output",
                static_cast<int>(asked.size()), asked.data(), static_cast<int>(reply->types.size()),
                reply->types.data());
    (void)rtde_failure(why);
    return std::nullopt;
  }

  // Handles one RTDE message; false when the connection was dropped.
  bool on_rtde_packet(Bytes packet, std::size_t stream_offset, std::int64_t received_ns) {
    const auto header = decode_rtde_header(packet);
    if (!header.ok()) return rtde_failure("message", header.error(), stream_offset);
    const std::uint32_t gen = generation;
    switch (header->type) {
      case RtdeMessageType::text_message: {
        const auto text = decode_text_message(packet, rtde_protocol);
        if (text.ok() && text->level <= RtdeMessageLevel::error) {
          Text why;
          format_text(why, "RTDE controller message: %.*s", static_cast<int>(text->message.size()),
                      text->message.data());
          record_error(why);
        }
        return true;
      }
      case RtdeMessageType::request_protocol_version: {
        if (rtde_phase != RtdePhase::version) break;
        const auto accepted = decode_accepted_reply(packet, RtdeMessageType::request_protocol_version);
        if (!accepted.ok()) return rtde_failure("protocol version reply", accepted.error(), stream_offset);
        if (!*accepted) {
          if (rtde_protocol == kRtdeProtocolV2) {
            rtde_protocol = kRtdeProtocolV1;  // fall back
            send_rtde(gen, encode_request_protocol_version(rtde_protocol, rtde_request));
            return link_up;
          }
          Text why;
          format_text(why, "RTDE: the controller accepts neither protocol version 2 nor 1");
          return rtde_failure(why);
        }
        rtde_version.store(rtde_protocol, std::memory_order_relaxed);
        rtde_phase = RtdePhase::setup;
        const RtdeSetupOutputsRequest request{config.rtde_frequency_hz, rtde_outputs};
        send_rtde(gen, encode_setup_outputs(request, rtde_protocol, rtde_request));
        return link_up;
      }
      case RtdeMessageType::setup_outputs: {
        if (rtde_phase != RtdePhase::setup) break;
        const std::size_t expected = kRtdeOutputCount + (program ? kProgramOutputCount : 0);
        const auto recipe =
            accepted_recipe(packet, RtdeMessageType::setup_outputs, rtde_outputs, expected, stream_offset);
        if (!recipe) return false;
        rtde_plan = make_decode_plan(*recipe);
        if (program) {
          rtde_phase = RtdePhase::setup_inputs;
          send_rtde(gen, encode_setup_inputs(program_inputs, rtde_request));
          return link_up;
        }
        rtde_phase = RtdePhase::start;
        send_rtde(gen, encode_empty_request(RtdeMessageType::start, rtde_request));
        return link_up;
      }
      case RtdeMessageType::setup_inputs: {
        if (rtde_phase != RtdePhase::setup_inputs) break;
        // IN_USE in the answer: another RTDE client writes these registers (another register_base).
        const auto recipe =
            accepted_recipe(packet, RtdeMessageType::setup_inputs, program_inputs, kProgramInputCount, stream_offset);
        if (!recipe) return false;
        input_recipe = *recipe;
        rtde_phase = RtdePhase::start;
        send_rtde(gen, encode_empty_request(RtdeMessageType::start, rtde_request));
        return link_up;
      }
      case RtdeMessageType::start: {
        if (rtde_phase != RtdePhase::start) break;
        const auto accepted = decode_accepted_reply(packet, RtdeMessageType::start);
        if (!accepted.ok()) return rtde_failure("start reply", accepted.error(), stream_offset);
        if (!*accepted) {
          Text why;
          format_text(why, "RTDE: the controller refused to start the output stream");
          return rtde_failure(why);
        }
        rtde_phase = RtdePhase::streaming;
        // The I/O thread writes nothing more on this socket: set-points may now go out on it.
        if (program) rtde_out.handle.publish(ScriptHandle::pack(generation, state_socket.native_handle()));
        return true;
      }
      case RtdeMessageType::data_package: {
        if (rtde_phase != RtdePhase::streaming) break;
        const Status decoded = decode_data_package(packet, rtde_plan, rtde_protocol, rtde_data);
        if (!decoded.ok()) {
          decode_errors.fetch_add(1, std::memory_order_relaxed);
          Text why;
          format_text(why, "RTDE data package at stream offset %zu: %.*s at offset %zu", stream_offset,
                      static_cast<int>(decoded.error().what.size()), decoded.error().what.data(),
                      decoded.error().offset);
          record_error(why);
          emit(ClientEventKind::protocol_error, why);
          return true;
        }
        fill_from_rtde(rtde_data, program, state);
        publish_state(received_ns);
        return true;
      }
      default:
        break;
    }
    return true;  // replies we did not ask for are ignored
  }

  void publish_state(std::int64_t received_ns) {
    // A packet older than the newest one (reordered by the network or a proxy) would steer the
    // control cycle backwards in time: drop it and count it.
    if (state.controller_time_s < newest_controller_time_s) {
      out_of_order.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    newest_controller_time_s = state.controller_time_s;
    state.previous_receive_time_ns = last_packet_ns;
    state.previous_controller_time_s = previous_controller_time_s;
    previous_controller_time_s = state.controller_time_s;
    state.receive_time_ns = received_ns;
    state.sequence = packets.load(std::memory_order_relaxed) + 1;
    box.publish(state);
    packets.store(state.sequence, std::memory_order_release);
    state_signal.notify_all();
    last_packet_ns = received_ns;
    has_state.store(true, std::memory_order_release);
    if (stale.load(std::memory_order_relaxed)) {
      stale.store(false, std::memory_order_release);
      emit(ClientEventKind::fresh);
    }
    const bool stopped = state.protective_stop();
    if (stopped != protective_stop.load(std::memory_order_relaxed)) {
      protective_stop.store(stopped, std::memory_order_release);
      emit(stopped ? ClientEventKind::protective_stop : ClientEventKind::protective_stop_cleared);
    }
  }

  void arm_watchdog(std::uint32_t gen) {
    const double tick_s = std::max(config.stale_after_s() / 4.0, 0.001);
    watchdog.expires_after(to_duration(tick_s));
    watchdog.async_wait([this, gen](const asio::error_code& error) {
      if (error || gen != generation || !link_up) return;
      const std::int64_t now = runtime::steady_now_ns();
      const std::int64_t since = last_packet_ns != 0 ? last_packet_ns : connected_ns;
      const double age_s = runtime::ns_to_s(now - since);
      if (age_s > config.stale_after_s() && !stale.load(std::memory_order_relaxed)) {
        stale.store(true, std::memory_order_release);
        Text why;
        format_text(why, "no state for %.3f s", age_s);
        emit(ClientEventKind::stale, why);
      }
      if (config.stale_reconnect_s > 0.0 && age_s > config.stale_reconnect_s) {
        Text why;
        format_text(why, "no state for %.3f s (limit %g s): reconnecting", age_s, config.stale_reconnect_s);
        lose_connection(why);
        return;
      }
      arm_watchdog(gen);
    });
  }

  void shut_down() {
    shutting_down = true;
    attempt_open = false;
    link_up = false;
    close_sockets();
    backoff_timer.cancel();
    connection.store(ConnectionState::stopped, std::memory_order_release);
  }

  // ---- control thread --------------------------------------------------------------------------

  // Writes what an earlier send left queued in `box`; true when nothing remains.
  static bool write_pending(Outbox& box, int fd, SendResult& result) noexcept {
    while (box.begin < box.end) {
      const ssize_t n = ::send(fd, box.pending.data() + box.begin, box.end - box.begin, MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n < 0) {
        if (errno == EINTR) continue;
        result = errno == EAGAIN || errno == EWOULDBLOCK ? SendResult{SendStatus::would_block, {}, 0}
                                                         : SendResult{SendStatus::io_error, {}, errno};
        return false;
      }
      box.begin += static_cast<std::size_t>(n);
      box.bytes_sent->fetch_add(static_cast<std::uint64_t>(n), std::memory_order_relaxed);
    }
    box.begin = box.end = 0;
    return true;
  }

  // `text` must fit box.pending (checked by the callers).
  static SendResult write_to(Outbox& box, std::string_view text) noexcept {
    const std::uint64_t handle = box.handle.acquire();
    SendResult result{SendStatus::sent, {}, 0};
    if (handle == 0) {
      result.status = SendStatus::not_connected;
    } else {
      result = write_on(box, handle, text);
    }
    box.handle.release();
    return result;
  }

  // The write itself, with box.handle acquired and non-zero.
  static SendResult write_on(Outbox& box, std::uint64_t handle, std::string_view text) noexcept {
    SendResult result{SendStatus::sent, {}, 0};
    const int fd = ScriptHandle::fd(handle);
    if (box.generation != ScriptHandle::generation(handle)) {
      box.begin = box.end = 0;  // what was queued belonged to a closed connection
      box.generation = ScriptHandle::generation(handle);
    }
    if (!write_pending(box, fd, result) || text.empty()) return result;
    std::size_t written = 0;
    for (;;) {
      const ssize_t n = ::send(fd, text.data() + written, text.size() - written, MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n >= 0) {
        written += static_cast<std::size_t>(n);
        box.bytes_sent->fetch_add(static_cast<std::uint64_t>(n), std::memory_order_relaxed);
        if (written == text.size()) break;
        continue;
      }
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) {
        result = {SendStatus::io_error, {}, errno};
      } else if (written == 0) {
        result = {SendStatus::would_block, {}, 0};
      }
      break;
    }
    if (result.status == SendStatus::sent && written < text.size()) {
      // Keep the rest so the controller never sees half a message followed by the next one.
      const std::size_t rest = text.size() - written;
      std::memcpy(box.pending.data(), text.data() + written, rest);
      box.begin = 0;
      box.end = rest;
      result.status = SendStatus::queued;
    }
    return result;
  }

  SendResult write_script(std::string_view text) noexcept { return write_to(script_out, text); }

  // Program transport: one set-point as one RTDE data package to the input recipe.
  SendResult write_setpoint(const ProgramSetpoint& setpoint) noexcept {
    const std::uint64_t handle = rtde_out.handle.acquire();
    SendResult result{SendStatus::not_connected, {}, 0};
    if (handle != 0) {
      // input_recipe and rtde_protocol are stable while the handle is held (see input_recipe).
      RtdeDataPackage& p = setpoint_package;
      p.recipe_id = input_recipe.id;
      p.count = kProgramInputCount;
      p.values[0].integer[0] = static_cast<std::uint64_t>(static_cast<std::int64_t>(setpoint.mode));
      p.values[1].integer[0] = static_cast<std::uint64_t>(static_cast<std::int64_t>(setpoint.sequence));
      for (std::size_t i = 0; i < setpoint.values.size(); ++i) p.values[2 + i].real[0] = setpoint.values[i];
      const auto encoded = encode_data_package(input_recipe, p, rtde_protocol, setpoint_bytes);
      if (!encoded.ok() || *encoded > rtde_pending.size()) {
        result = {SendStatus::invalid_command, {"setpoint", "does not encode with the input recipe"}, 0};
      } else {
        result = write_on(rtde_out, handle,
                          std::string_view{reinterpret_cast<const char*>(setpoint_bytes.data()), *encoded});
        if (result.ok()) {
          setpoints_sent.fetch_add(1, std::memory_order_relaxed);
          last_setpoint_sequence.store(setpoint.sequence, std::memory_order_relaxed);
        }
      }
    }
    rtde_out.handle.release();
    return result;
  }

  // The next sequence number: positive, never 0 (the registers' value before any client wrote).
  std::int32_t take_sequence() noexcept {
    const std::int32_t s = next_sequence;
    next_sequence = next_sequence == std::numeric_limits<std::int32_t>::max() ? 1 : next_sequence + 1;
    return s;
  }
};

RobotClient::RobotClient(RobotClientConfig config) {
  config.validate();
  impl_ = std::make_unique<Impl>(std::move(config));
  impl_->backoff_s = impl_->config.reconnect_initial_s;
}

RobotClient::~RobotClient() { stop(); }

const RobotClientConfig& RobotClient::config() const noexcept { return impl_->config; }

void RobotClient::start() {
  Impl& d = *impl_;
  if (d.started) throw std::logic_error("RobotClient::start: already started");
  d.started = true;
  d.connection.store(ConnectionState::connecting, std::memory_order_release);
  asio::post(d.io, [&d] { d.begin_connect(); });
  d.thread = std::thread([&d] {
    runtime::enter_io_thread(runtime::IoThread::robot_io);
    d.io.run();
  });
}

void RobotClient::stop() {
  Impl& d = *impl_;
  if (!d.thread.joinable()) return;
  if (d.program) (void)end_program(std::chrono::milliseconds(500));  // never leave the arm streaming
  asio::post(d.io, [&d] { d.shut_down(); });
  d.thread.join();
}

bool RobotClient::latest(RobotState& out) const noexcept {
  const Impl& d = *impl_;
  if (d.box.read(out) == 0) return false;
  if (!d.has_state.load(std::memory_order_acquire)) return false;
  const std::int64_t age_ns = runtime::steady_now_ns() - out.receive_time_ns;
  return age_ns <= runtime::s_to_ns(d.config.stale_after_s());
}

SendResult RobotClient::send(const Command& command) noexcept {
  Impl& d = *impl_;
  if (d.program) {
    ProgramSetpoint setpoint;
    if (const auto error = to_setpoint(command, d.next_sequence, setpoint)) {
      return {SendStatus::invalid_command, *error, 0};
    }
    // A read torn throughout (the I/O thread preempted while publishing, seen under TSan) is
    // not a lost connection: the program's state from the last good read decides then.
    RobotState newest;
    if (d.box.read(newest) != 0) d.send_state = newest;
    if (!d.has_state.load(std::memory_order_acquire) || d.send_state.sequence == 0) {
      return {SendStatus::not_connected, {}, 0};
    }
    if (!program_ready(d.send_state)) return {SendStatus::program_not_running, {}, 0};
    const SendResult result = d.write_setpoint(setpoint);
    if (result.ok()) (void)d.take_sequence();
    return result;
  }
  if (const auto error = format_script(command, d.script_buffer)) {
    return {SendStatus::invalid_command, *error, 0};
  }
  return d.write_script(d.script_buffer.view());
}

SendResult RobotClient::send_script(std::string_view text) noexcept {
  if (text.size() > kMaxScriptBytes) {
    return {SendStatus::invalid_command, {"script", "is longer than RobotClient::kMaxScriptBytes"}, 0};
  }
  return impl_->write_script(text);
}

SendResult RobotClient::flush() noexcept {
  Impl& d = *impl_;
  if (d.program) {
    const SendResult rtde = Impl::write_to(d.rtde_out, {});
    if (!rtde.ok() && rtde.status != SendStatus::not_connected) return rtde;
  }
  return d.write_script({});
}

SendResult RobotClient::upload_program() noexcept {
  Impl& d = *impl_;
  if (!d.program)
    return {SendStatus::invalid_command, {"transport", "is not program: there is no program to upload"}, 0};
  const SendResult result = send_script(d.program_script);
  if (result.ok()) d.program_uploads.fetch_add(1, std::memory_order_relaxed);
  return result;
}

SendResult RobotClient::engage() noexcept {
  Impl& d = *impl_;
  if (!d.program) return {SendStatus::sent, {}, 0};
  RobotState newest;
  if (d.box.read(newest) == 0 || !d.has_state.load(std::memory_order_acquire)) {
    return {SendStatus::not_connected, {}, 0};
  }
  if (program_ready(newest)) return {SendStatus::sent, {}, 0};
  const std::int64_t now = runtime::steady_now_ns();
  if (d.last_upload_ns != 0 && now - d.last_upload_ns < runtime::s_to_ns(1.0)) return {SendStatus::sent, {}, 0};
  const SendResult result = upload_program();
  if (result.ok()) d.last_upload_ns = now;
  return result;
}

bool RobotClient::program_ready(const RobotState& state) noexcept {
  if (!state.program_running) return false;
  switch (static_cast<ProgramStatus>(state.program_status)) {
    case ProgramStatus::ready:
    case ProgramStatus::streaming:
    case ProgramStatus::extrapolating:
    case ProgramStatus::stopped:
      return true;
    default:
      return false;
  }
}

bool RobotClient::wait_for_program(std::chrono::milliseconds timeout) const {
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  RobotState scratch;
  while (!latest(scratch) || !program_ready(scratch)) {
    if (std::chrono::steady_clock::now() >= give_up) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

bool RobotClient::end_program(std::chrono::milliseconds timeout) noexcept {
  Impl& d = *impl_;
  if (!d.program) return true;
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  RobotState s;
  if (d.box.read(s) == 0 || !d.has_state.load(std::memory_order_acquire) || !s.program_running) return true;
  const std::int32_t sequence = d.next_sequence;
  SendResult sent = d.write_setpoint(exit_setpoint(sequence));
  while (sent.status == SendStatus::would_block && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    sent = d.write_setpoint(exit_setpoint(sequence));
  }
  if (!sent.ok()) return false;
  (void)d.take_sequence();
  const std::uint64_t after = s.sequence;
  while (std::chrono::steady_clock::now() < give_up) {
    if (sent.status == SendStatus::queued) sent = Impl::write_to(d.rtde_out, {});
    if (d.box.read(s) != 0 && s.sequence > after && !s.program_running) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return false;
}

std::string_view RobotClient::program_text() const noexcept { return impl_->program_script; }

RobotClientStatus RobotClient::status() const noexcept {
  const Impl& d = *impl_;
  RobotClientStatus s;
  s.connection = d.connection.load(std::memory_order_acquire);
  s.has_state = d.has_state.load(std::memory_order_acquire);
  s.stale = d.stale.load(std::memory_order_acquire);
  s.protective_stop = d.protective_stop.load(std::memory_order_acquire);
  s.packets = d.packets.load(std::memory_order_relaxed);
  s.state_reads = d.state_reads.load(std::memory_order_relaxed);
  s.decode_errors = d.decode_errors.load(std::memory_order_relaxed);
  s.connects = d.connects.load(std::memory_order_relaxed);
  s.connection_losses = d.connection_losses.load(std::memory_order_relaxed);
  s.failed_attempts = d.failed_attempts.load(std::memory_order_relaxed);
  s.script_bytes_sent = d.script_bytes_sent.load(std::memory_order_relaxed);
  s.script_bytes_received = d.script_bytes_received.load(std::memory_order_relaxed);
  s.events_dropped = d.events_dropped.load(std::memory_order_relaxed);
  s.out_of_order = d.out_of_order.load(std::memory_order_relaxed);
  s.rtde_protocol_version = d.rtde_version.load(std::memory_order_relaxed);
  s.transport = d.config.transport;
  s.program_uploads = d.program_uploads.load(std::memory_order_relaxed);
  s.setpoints_sent = d.setpoints_sent.load(std::memory_order_relaxed);
  s.last_setpoint_sequence = d.last_setpoint_sequence.load(std::memory_order_relaxed);
  s.program_errors = d.program_errors.load(std::memory_order_relaxed);
  ErrorText error;
  if (d.last_error.read(error) != 0) s.last_error = error.text;
  return s;
}

bool RobotClient::poll_event(ClientEvent& out) noexcept { return impl_->events.try_pop(out); }

std::int32_t RobotClient::last_setpoint_sequence() const noexcept {
  return impl_->last_setpoint_sequence.load(std::memory_order_relaxed);
}

std::uint64_t RobotClient::wait_for_state_after(std::uint64_t sequence, std::int64_t deadline_ns) const noexcept {
  const Impl& d = *impl_;
  for (;;) {
    const std::uint32_t seen = d.state_signal.current();
    const std::uint64_t newest = d.packets.load(std::memory_order_acquire);
    if (newest > sequence || runtime::steady_now_ns() >= deadline_ns) return newest;
    d.state_signal.wait_until(seen, deadline_ns);
  }
}

bool RobotClient::wait_for_state(std::chrono::milliseconds timeout) const {
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  RobotState scratch;
  while (!latest(scratch)) {
    if (std::chrono::steady_clock::now() >= give_up) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

}  // namespace urteleop::ur
