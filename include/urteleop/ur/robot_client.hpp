#pragma once
// RobotClient: a RobotLink over TCP to a UR controller (real or simulated). One background
// thread connects (with a timeout), receives state from the realtime interface (30003) or RTDE
// (30004) into a latest-value box, reads and discards what the controller sends on the script
// socket (so that it keeps our scripts), watches for stale state, connection loss and protective
// stops, and reconnects with exponential backoff. The control thread only reads the box and
// writes script bytes with a non-blocking send.

#include "urteleop/runtime/latest_box.hpp"
#include "urteleop/ur/control_program.hpp"
#include "urteleop/ur/robot_link.hpp"
#include "urteleop/ur/series.hpp"

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace urteleop::ur {

/// Where the state stream comes from.
enum class StateInterface : std::uint8_t { realtime, rtde };
std::string_view to_string(StateInterface interface) noexcept;

/// How commands reach the arm. `scripts`: every send() is a one-line URScript program on the
/// script port (the paper's method). `program`: the control program (ur/control_program.hpp)
/// is uploaded once by upload_program() and every send() is one RTDE data package to its input
/// registers; needs the RTDE state interface.
enum class Transport : std::uint8_t { scripts, program };
std::string_view to_string(Transport transport) noexcept;
std::optional<Transport> parse_transport(std::string_view text) noexcept;

struct RobotClientConfig {
  std::string host{"127.0.0.1"};
  std::uint16_t script_port{30002};  // secondary interface: accepts URScript
  std::uint16_t realtime_port{30003};
  std::uint16_t rtde_port{30004};
  StateInterface state_interface{StateInterface::realtime};
  bool connect_script{true};  // false: state only (monitoring)
  double connect_timeout_s{2.0};
  double controller_period_s{profile_of(ControllerSeries::cb3).cycle_s};  // ur/series.hpp
  int stale_after_cycles{10};       // state older than this many controller periods is stale
  double stale_reconnect_s{2.0};    // no state for this long: drop and reconnect (0: never)
  double reconnect_initial_s{0.1};  // first backoff; doubles after each failed attempt
  double reconnect_max_s{2.0};
  bool reconnect{true};  // false: stay disconnected after the first loss
  double rtde_frequency_hz{profile_of(ControllerSeries::cb3).rtde_frequency_hz};  // output recipe rate (RTDE v2 only)
  int rtde_protocol_version{2};  // asked first; version 1 is the fallback
  Transport transport{Transport::scripts};
  ControlProgramConfig program{};  // transport == program: registers and the program's limits

  /// Throws std::invalid_argument naming the field for a bad value (non-finite, <= 0, ...).
  void validate() const;
  double stale_after_s() const noexcept { return controller_period_s * stale_after_cycles; }
};

enum class ConnectionState : std::uint8_t { stopped, connecting, connected, backing_off };
std::string_view to_string(ConnectionState state) noexcept;

/// Things that happened, in order, for one consumer (a status printer, a supervisor).
enum class ClientEventKind : std::uint8_t {
  connected,        // all sockets up (state streaming is expected next)
  connection_lost,  // a socket closed or failed; `detail` says which and why
  connect_failed,   // an attempt failed; the next one follows after `backoff_s`
  stale,            // no state for stale_after_s
  fresh,            // state flows again after `stale`
  protective_stop,  // safety mode became PROTECTIVE_STOP
  protective_stop_cleared,
  protocol_error,  // a malformed packet; the connection is dropped and rebuilt
  program_error,   // the controller reported an error on the script port (runtime exception,
                   // refused program, RTDE watchdog); `detail` has its text
};
std::string_view to_string(ClientEventKind kind) noexcept;

struct ClientEvent {
  ClientEventKind kind{ClientEventKind::connected};
  std::int64_t time_ns{0};         // local CLOCK_MONOTONIC
  double backoff_s{0};             // connect_failed: wait before the next attempt
  std::array<char, 120> detail{};  // NUL-terminated text
  std::string_view text() const noexcept;
};

/// A snapshot of the client, readable from any thread without blocking.
struct RobotClientStatus {
  ConnectionState connection{ConnectionState::stopped};
  bool has_state{false};  // a state arrived on the current connection
  bool stale{false};
  bool protective_stop{false};
  std::uint64_t packets{0};        // state packets decoded, over the client's lifetime
  std::uint64_t state_reads{0};    // socket reads on the state stream (packets split or joined)
  std::uint64_t decode_errors{0};  // framing or decoding failures
  std::uint64_t connects{0};       // successful connections
  std::uint64_t connection_losses{0};
  std::uint64_t failed_attempts{0};
  std::uint64_t script_bytes_sent{0};
  std::uint64_t script_bytes_received{0};  // what the controller sent on the script socket
  std::uint64_t events_dropped{0};         // events lost because nobody polled them
  std::uint64_t out_of_order{0};           // state packets dropped: older than the newest one published
  int rtde_protocol_version{0};            // negotiated (RTDE mode, once connected)
  Transport transport{Transport::scripts};
  std::uint64_t program_uploads{0};        // upload_program() calls that reached the socket
  std::uint64_t setpoints_sent{0};         // program transport: data packages written whole
  std::int32_t last_setpoint_sequence{0};  // program transport: the newest sequence sent
  std::uint64_t program_errors{0};         // error messages the controller sent on the script port
  std::array<char, 120> last_error{};      // NUL-terminated; empty when none so far
  std::string_view last_error_text() const noexcept;
};

class RobotClient final : public RobotLink {
 public:
  /// Validates the config; nothing connects until start().
  explicit RobotClient(RobotClientConfig config);
  ~RobotClient() override;  // stop()
  RobotClient(const RobotClient&) = delete;
  RobotClient& operator=(const RobotClient&) = delete;

  /// Starts the I/O thread, which connects and keeps reconnecting. Returns at once.
  void start();
  /// Closes the sockets and joins the I/O thread. Idempotent.
  void stop();

  // RobotLink
  bool latest(RobotState& out) const noexcept override;
  SendResult send(const Command& command) noexcept override;
  /// Program transport: upload_program() unless the program runs or an upload is under a second
  /// old; scripts: nothing.
  SendResult engage() noexcept override;
  /// Waits on a futex the I/O thread bumps with every state it publishes.
  std::uint64_t wait_for_state_after(std::uint64_t sequence, std::int64_t deadline_ns) const noexcept override;
  std::int32_t last_setpoint_sequence() const noexcept override;

  /// Writes raw script text (a whole program, say) without blocking, as send() does. The text
  /// must fit the pending buffer (kMaxScriptBytes) when the socket does not take it at once.
  SendResult send_script(std::string_view text) noexcept;
  /// Retries writing what an earlier send left queued. Same thread as send().
  SendResult flush() noexcept;
  static constexpr std::size_t kMaxScriptBytes = 16384;

  RobotClientStatus status() const noexcept;
  /// Takes the oldest unread event; false when there is none. One consumer thread only.
  bool poll_event(ClientEvent& out) noexcept;

  /// Blocks the caller (never the control thread!) until a fresh state arrives, or the timeout.
  bool wait_for_state(std::chrono::milliseconds timeout) const;

  // ---- Program transport (config().transport == program) ------------------------------------
  /// Sends the control program over the script port (non-blocking, as send_script). Call it when
  /// a session engages, and again after a reconnect or a program stop when the operator
  /// re-engages: the client never re-uploads by itself. Same thread as send().
  SendResult upload_program() noexcept;
  /// True when `state` shows the control program running and ready for (or using) set-points.
  static bool program_ready(const RobotState& state) noexcept;
  /// Blocks the caller (setup code) until the newest state shows program_ready, or the timeout.
  bool wait_for_program(std::chrono::milliseconds timeout) const;
  /// Asks the program to stop the arm and end (the exit set-point), then waits up to `timeout`
  /// for it to stop running. True when it no longer runs. Same thread as send(); stop() calls it.
  bool end_program(std::chrono::milliseconds timeout) noexcept;
  /// The rendered program text (what upload_program() sends).
  std::string_view program_text() const noexcept;

  const RobotClientConfig& config() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace urteleop::ur
