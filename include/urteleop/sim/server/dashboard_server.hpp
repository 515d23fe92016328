#pragma once
// The dashboard protocol (port 29999) of the simulated controller: one text command per line,
// one reply line per command, worded as a real controller words them. This part is a pure
// function of the request and the controller's state, so it is tested without a socket; the
// server (server.hpp) runs it per connection and carries out the returned action on the
// controller's cycle thread. Commands and replies: docs/SIMULATOR_SERVER.md ("Dashboard").

#include "urteleop/sim/model/controller_model.hpp"

#include <string>
#include <string_view>

namespace urteleop::sim {

/// The simulated controller software, one place for the dashboard's PolyscopeVersion, the
/// primary version message and RTDE's URControl version: the series profile's.
using SoftwareVersion = ur::SoftwareVersion;
inline const SoftwareVersion& simulated_software(ControllerSeries series) { return ur::profile_of(series).software; }

/// What the dashboard needs to know of the controller (taken from the latest published state).
struct DashboardView {
  ControllerSeries series{ControllerSeries::cb3};
  std::string_view model_name{"ur10"};
  RobotMode robot_mode{RobotMode::running};
  SafetyMode safety_mode{SafetyMode::normal};
  ProgramState program_state{ProgramState::stopped};
  /// A script has run since start (so `play` has something to restart).
  bool has_program{false};
  /// Seconds since the protective stop began (meaningful in protective stop).
  double protective_stop_age_s{0.0};
  /// A protective stop can be unlocked this long after it began (5 s on real controllers).
  double unlock_delay_s{5.0};
};

/// What the server must do after replying.
enum class DashboardAction : std::uint8_t {
  none,
  power_on,
  power_off,
  brake_release,
  play,
  stop,
  pause,
  unlock_protective_stop,
  restart_safety,
};

struct DashboardReply {
  std::string text;  // one line, '\n' included
  DashboardAction action{DashboardAction::none};
  bool close{false};  // `quit`: close the connection after the reply
};

/// Answers one request line, without its '\n' (a trailing '\r' and surrounding blanks are
/// ignored; command words are case-insensitive). Commands are recognised by ur::parse_request and
/// replies formatted with the ur/dashboard.hpp helpers, so client and server share one spelling.
DashboardReply answer_dashboard(std::string_view line, const DashboardView& view);

}  // namespace urteleop::sim
