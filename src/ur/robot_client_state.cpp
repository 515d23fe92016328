// RobotState from the wire, and the names of the client's enums.

#include "urteleop/ur/robot_client.hpp"

#include "urteleop/runtime/clock.hpp"

#include <time.h>
#include <cerrno>

namespace urteleop::ur {

std::uint64_t RobotLink::wait_for_state_after(std::uint64_t sequence, std::int64_t deadline_ns) const noexcept {
  const timespec wake_at = runtime::to_timespec(deadline_ns);
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake_at, nullptr) == EINTR) {}
  return sequence;
}

void fill_from_realtime(const RealtimeState& packet, RobotState& out) noexcept {
  out.q = packet.q_actual;
  out.qd = packet.qd_actual;
  out.tcp_pose = packet.tcp_pose_actual;
  out.tcp_twist = packet.tcp_speed_actual;
  out.tcp_force = packet.tcp_force;
  out.robot_mode = packet.robot_mode;
  out.safety_mode = packet.safety_mode;
  out.program_running = packet.layout >= RealtimeLayout::v3_2 && packet.program_state == ProgramState::running;
  out.speed_scaling = packet.speed_scaling;
  out.controller_time_s = packet.time_s;
}

std::string_view to_string(SendStatus status) noexcept {
  switch (status) {
    case SendStatus::sent:
      return "sent";
    case SendStatus::queued:
      return "queued";
    case SendStatus::would_block:
      return "would block";
    case SendStatus::not_connected:
      return "not connected";
    case SendStatus::invalid_command:
      return "invalid command";
    case SendStatus::io_error:
      return "I/O error";
    case SendStatus::program_not_running:
      return "control program not running";
  }
  return "unknown";
}

std::string_view to_string(StateInterface interface) noexcept {
  switch (interface) {
    case StateInterface::realtime:
      return "realtime";
    case StateInterface::rtde:
      return "rtde";
  }
  return "unknown";
}

std::string_view to_string(Transport transport) noexcept {
  switch (transport) {
    case Transport::scripts:
      return "scripts";
    case Transport::program:
      return "program";
  }
  return "unknown";
}

std::optional<Transport> parse_transport(std::string_view text) noexcept {
  if (text == "scripts") return Transport::scripts;
  if (text == "program") return Transport::program;
  return std::nullopt;
}

std::string_view to_string(ConnectionState state) noexcept {
  switch (state) {
    case ConnectionState::stopped:
      return "stopped";
    case ConnectionState::connecting:
      return "connecting";
    case ConnectionState::connected:
      return "connected";
    case ConnectionState::backing_off:
      return "backing off";
  }
  return "unknown";
}

std::string_view to_string(ClientEventKind kind) noexcept {
  switch (kind) {
    case ClientEventKind::connected:
      return "connected";
    case ClientEventKind::connection_lost:
      return "connection lost";
    case ClientEventKind::connect_failed:
      return "connect failed";
    case ClientEventKind::stale:
      return "stale";
    case ClientEventKind::fresh:
      return "fresh";
    case ClientEventKind::protective_stop:
      return "protective stop";
    case ClientEventKind::protective_stop_cleared:
      return "protective stop cleared";
    case ClientEventKind::protocol_error:
      return "protocol error";
    case ClientEventKind::program_error:
      return "program error";
  }
  return "unknown";
}

namespace {
std::string_view c_text(const std::array<char, 120>& text) noexcept {
  std::size_t n = 0;
  while (n < text.size() && text[n] != '\0') ++n;
  return {text.data(), n};
}
}  // namespace

std::string_view ClientEvent::text() const noexcept { return c_text(detail); }
std::string_view RobotClientStatus::last_error_text() const noexcept { return c_text(last_error); }

}  // namespace urteleop::ur
