#pragma once
// The simulated controller as a network server: the controller runs on a cycle thread at its
// real rate (8 ms CB3, 2 ms e-Series, absolute deadlines, virtual time = cycles · period mapped
// onto the steady clock), and one I/O thread serves the dashboard (29999), primary (30001),
// secondary (30002), realtime (30003) and RTDE (30004) ports with standalone Asio.
//
// Received scripts are compiled on two low-priority compiler threads, never on the cycle or the
// I/O thread, so one client's large script delays nobody else. The cycle and the I/O thread meet
// only in lock-free bounded queues and a latest-value box: the I/O thread hands compiled scripts
// and dashboard actions to the cycle, and RTDE inputs through the box; the cycle hands each cycle's state, the robot messages and
// the programs it is done with to the I/O thread and wakes it through an eventfd. The
// cycle never touches a socket, never waits for the I/O thread and never sees a client, so a
// slow or stuck client cannot delay it. Each client has its own bounded send buffer: a state
// packet that does not fit is dropped for that client alone (counted), a reply that does not fit
// or a socket that takes nothing for `client_stall_timeout_s` closes that client.
// Ports, framing, commands and faults: docs/SIMULATOR_SERVER.md.

#include "urteleop/error.hpp"
#include "urteleop/runtime/cyclic_thread.hpp"
#include "urteleop/sim/model/controller_model.hpp"
#include "urteleop/sim/server/faults.hpp"
#include "urteleop/sim/server/server_config.hpp"

#include <array>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace urteleop::sim {

/// Binding or starting the server failed (the message names the port and address).
struct ServerError : Error {
  using Error::Error;
};

/// A script as the server received it.
struct ReceivedScript {
  ServerPort port{ServerPort::primary};
  std::uint64_t connection{0};  // server-wide connection number, from 1
  double received_at_s{0.0};    // server time (virtual seconds since start) when framed
  std::string text;
  /// Set once the controller has taken the script: accepted (compiled and started) or refused
  /// (syntax error, protective stop, not running; the reason went out as a robot message).
  bool handled{false};
  bool accepted{false};
};

struct PortStats {
  std::uint64_t accepted{0};  // connections accepted so far
  std::uint64_t open{0};      // connections open now
  std::uint64_t bytes_sent{0};
  std::uint64_t bytes_received{0};
};

struct ServerStats {
  std::uint64_t cycles{0};             // controller cycles run (virtual time = cycles · period)
  std::uint64_t overruns{0};           // cycles that ended after the next deadline
  std::uint64_t missed_deadlines{0};   // deadlines the cycle thread skipped (made up by extra steps)
  std::uint64_t state_queue_full{0};   // cycle states the I/O thread was too busy to take
  std::uint64_t inbox_full{0};         // client requests refused because the cycle was flooded
  std::uint64_t slow_client_drops{0};  // state packets dropped for clients that do not keep up
  std::uint64_t slow_client_disconnects{0};
  std::uint64_t fault_dropped_cycles{0};  // cycles whose state packets a fault withheld
  std::uint64_t fault_delayed_cycles{0};
  std::uint64_t fault_disconnects{0};  // connections closed by a disconnect fault
  std::uint64_t scripts_received{0};
  std::uint64_t accept_failures{0};  // accepts that failed for want of descriptors or memory
  /// The most CPU time one cycle took on the cycle thread (its own thread CPU clock, so that
  /// preemption by a loaded machine does not count): what the cycle itself costs.
  double longest_cycle_cpu_s{0.0};
  /// The furthest a cycle started behind its deadline (s): how long the host stalled the
  /// simulated controller at worst, a backlog being made up included (a real controller: 0).
  double longest_wake_delay_s{0.0};
  std::array<PortStats, kServerPortCount> ports{};
  /// What the cycle thread got ("SCHED_OTHER", "SCHED_FIFO", "SCHED_OTHER (SCHED_FIFO refused)";
  /// "not started" before its first cycle) and the I/O thread's errno when its FIFO request was
  /// refused (0: granted or not asked).
  runtime::Scheduling cycle_scheduling{runtime::Scheduling::not_started};
  int cycle_scheduling_error{0};
  int io_scheduling_error{0};
};

class SimServer {
 public:
  explicit SimServer(ServerConfig config);
  ~SimServer();  // stop()
  SimServer(const SimServer&) = delete;
  SimServer& operator=(const SimServer&) = delete;

  /// Binds every port (throws ServerError naming the port when one cannot be bound, or when the
  /// host is not a loopback address and allow_non_loopback is not set), then starts the I/O
  /// and the cycle threads. Call once.
  void start();
  /// Stops the cycle, closes every connection and joins both threads. Idempotent.
  void stop();
  bool running() const;

  const ServerConfig& config() const;
  /// The port actually bound (the chosen one when configured as 0). 0 before start().
  std::uint16_t port(ServerPort which) const;
  /// "127.0.0.1:30003".
  std::string endpoint(ServerPort which) const;
  double cycle_period_s() const;

  std::uint64_t cycles() const;
  ServerStats stats() const;
  /// The controller state published by the newest cycle (thread-safe copy).
  ControllerState latest_state() const;
  /// The scripts received, in arrival order (thread-safe copy): the newest 1000, and no more
  /// than 4 MiB of text (older ones are dropped from the log; stats() keeps counting).
  std::vector<ReceivedScript> received_scripts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace urteleop::sim
