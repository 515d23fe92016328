#pragma once
// The seam between the control cycle and a robot: read the newest state, send a command. Both
// calls return at once (no allocation, no lock, no wait on a socket), so they are safe on the
// real-time thread. Implementations: RobotClient (TCP to a real or simulated controller) and the
// simulator's in-process link.

#include "urteleop/ur/command.hpp"
#include "urteleop/ur/robot_state.hpp"
#include "urteleop/ur/script.hpp"

#include <cstdint>
#include <string_view>

namespace urteleop::ur {

enum class SendStatus : std::uint8_t {
  sent,                 // the whole script line is in the socket's send buffer
  queued,               // part of it is; the rest goes out first on the next send (or flush)
  would_block,          // the send buffer is full: nothing of this command was written
  not_connected,        // no connection to the controller right now
  invalid_command,      // refused by the formatter (non-finite or out of range); see script_error
  io_error,             // the socket failed; the link reconnects by itself
  program_not_running,  // program transport: the control program does not run (upload it)
};
std::string_view to_string(SendStatus status) noexcept;

struct SendResult {
  SendStatus status{SendStatus::not_connected};
  ScriptError script_error{};  // for invalid_command
  int os_error{0};             // errno for io_error

  bool ok() const noexcept { return status == SendStatus::sent || status == SendStatus::queued; }
};

class RobotLink {
 public:
  virtual ~RobotLink() = default;

  /// Copies the newest state into `out`. True when that state is fresh: received on a live
  /// connection no longer ago than the link's stale limit. When false, `out` still receives
  /// the newest state if there ever was one (out.sequence != 0), else it is left alone.
  virtual bool latest(RobotState& out) const noexcept = 0;

  /// Called by the control cycle when the operator engages, and again on every re-engagement
  /// (after a fault, a reconnect, a stop). A link whose commands need something running on the
  /// controller (the program transport) starts it here when it does not run: non-blocking, and
  /// the program may take a few controller cycles to report ready (send() answers
  /// program_not_running until then). Links that need nothing (scripts) do nothing.
  virtual SendResult engage() noexcept { return {SendStatus::sent, {}, 0}; }

  /// Blocks the calling (control) thread until a state newer than `sequence` has arrived, or
  /// CLOCK_MONOTONIC reaches `deadline_ns`. Returns the newest state's sequence: greater than
  /// `sequence` when one arrived. No allocation, no lock: a control cycle can run on the
  /// controller's clock this way. The default (a link with no stream to wait on) sleeps to the
  /// deadline and returns `sequence`.
  virtual std::uint64_t wait_for_state_after(std::uint64_t sequence, std::int64_t deadline_ns) const noexcept;

  /// Program transport: the sequence number of the newest set-point sent (0: none, or scripts).
  virtual std::int32_t last_setpoint_sequence() const noexcept { return 0; }

  /// Formats `command` (scripts) or encodes it as a set-point (program transport) and writes it
  /// without blocking. Call from one thread only.
  virtual SendResult send(const Command& command) noexcept = 0;
};

}  // namespace urteleop::ur
