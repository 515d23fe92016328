#include "urteleop/sim/server/dashboard_server.hpp"

#include "urteleop/ur/dashboard.hpp"
#include "urteleop/ur/realtime.hpp"

#include <algorithm>
#include <array>
#include <optional>
#include <cctype>
#include <string>

namespace urteleop::sim {

namespace {

std::string_view trim(std::string_view text) {
  const std::size_t first = text.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const std::size_t last = text.find_last_not_of(" \t\r");
  return text.substr(first, last - first + 1);
}

std::string lower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

// Words of a command are separated by any run of blanks ("power   on" is "power on"); case is
// kept (arguments keep theirs, ur::parse_request compares command words without case).
std::string normalise(std::string_view text) {
  std::string out;
  bool blank = false;
  for (const char c : text) {
    if (c == ' ' || c == '\t') {
      blank = true;
      continue;
    }
    if (blank && !out.empty()) out.push_back(' ');
    blank = false;
    out.push_back(c);
  }
  return out;
}

// The request as echoed in an error: control bytes shown as '?', so a reply stays one line.
std::string printable(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7F) c = '?';
  }
  return out;
}

std::string version_number(const SoftwareVersion& v) {
  return std::to_string(v.major) + "." + std::to_string(v.minor) + "." + std::to_string(v.bugfix) +
         "." + std::to_string(v.build);
}

DashboardReply reply(std::string text, DashboardAction action = DashboardAction::none) {
  text.push_back('\n');
  return {std::move(text), action, false};
}

std::string model_label(std::string_view model_name) {
  // "get robot model" names the arm family: UR10 for both ur10 and ur10e.
  std::string out = lower(model_name);
  if (out.size() > 3 && out.back() == 'e') out.pop_back();
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return out;
}

}  // namespace

DashboardReply answer_dashboard(std::string_view line, const DashboardView& view) {
  using ur::DashboardCommand;
  const std::string_view request = trim(line);
  const std::string command = normalise(request);
  const ur::DashboardRequest parsed = ur::parse_request(command);
  const bool running_program = view.program_state == ProgramState::running ||
                               view.program_state == ProgramState::pausing;
  const bool capitalised = ur::profile_of(view.series).dashboard_capitalises_booleans;
  std::array<char, 128> buffer{};
  auto formatted = [&](std::optional<std::size_t> n) {
    return DashboardReply{std::string(buffer.data(), n.value_or(0)), DashboardAction::none, false};
  };

  switch (parsed.command) {
    case DashboardCommand::robotmode:
      return formatted(ur::format_robotmode_reply(view.robot_mode, buffer));
    case DashboardCommand::safetymode: return formatted(ur::format_safety_reply(view.safety_mode, true, buffer));
    case DashboardCommand::safetystatus: return formatted(ur::format_safety_reply(view.safety_mode, false, buffer));
    case DashboardCommand::program_state: {
      const ur::DashboardProgramState state = running_program ? ur::DashboardProgramState::playing
                                              : view.program_state == ProgramState::paused
                                                  ? ur::DashboardProgramState::paused
                                                  : ur::DashboardProgramState::stopped;
      return formatted(ur::format_program_state_reply({state, "<unnamed>"}, buffer));
    }
    case DashboardCommand::running:
      // CB3 capitalises the boolean, e-Series does not.
      return reply(std::string("Program running: ") +
                   (capitalised ? (running_program ? "True" : "False") : (running_program ? "true" : "false")));
    case DashboardCommand::power_on: return reply("Powering on", DashboardAction::power_on);
    case DashboardCommand::power_off: return reply("Powering off", DashboardAction::power_off);
    case DashboardCommand::brake_release: return reply("Brake releasing", DashboardAction::brake_release);
    case DashboardCommand::play: {
      const bool can_play = view.has_program && view.robot_mode == RobotMode::running &&
                            view.safety_mode == SafetyMode::normal && !running_program;
      if (!can_play) return reply("Failed to execute: play");
      return reply("Starting program", DashboardAction::play);
    }
    case DashboardCommand::stop:
      if (view.program_state == ProgramState::stopped) return reply("Failed to execute: stop");
      return reply("Stopped", DashboardAction::stop);
    case DashboardCommand::pause:
      if (!running_program) return reply("Failed to execute: pause");
      return reply("Pausing program", DashboardAction::pause);
    case DashboardCommand::unlock_protective_stop:
      if (view.safety_mode == SafetyMode::protective_stop && view.protective_stop_age_s < view.unlock_delay_s) {
        return reply(
            "Cannot unlock protective stop until 5s after occurrence. Always inspect cause of "
            "protective stop before unlocking");
      }
      return reply("Protective stop releasing", DashboardAction::unlock_protective_stop);
    case DashboardCommand::close_safety_popup: return reply("closing safety popup");
    case DashboardCommand::close_popup: return reply("closing popup");
    case DashboardCommand::restart_safety: return reply("Restarting safety", DashboardAction::restart_safety);
    case DashboardCommand::polyscope_version: {
      const SoftwareVersion v = simulated_software(view.series);
      return reply("URSoftware " + version_number(v) + " (" + std::string(v.build_date) + ")");
    }
    case DashboardCommand::is_in_remote_control: return reply("true");
    case DashboardCommand::get_loaded_program: return reply("No program loaded");
    case DashboardCommand::load:
      // No file system of programs: every .urp is missing.
      return reply("File not found: " + printable(trim(request.substr(std::min(request.size(), std::size_t{4})))));
    case DashboardCommand::get_robot_model: return reply(model_label(view.model_name));
    case DashboardCommand::get_serial_number: return reply("20000000000");
    case DashboardCommand::quit: {
      DashboardReply out = reply("Disconnected");
      out.close = true;
      return out;
    }
    case DashboardCommand::shutdown:  // the simulator is not shut down by a client
    case DashboardCommand::unknown: break;
  }
  const std::string lowered = lower(command);
  if (lowered == "version") return reply(version_number(simulated_software(view.series)));
  if (lowered == "isprogramsaved") return reply("true <unnamed>");
  if (lowered == "get operational mode") return reply("NONE");
  if (lowered.starts_with("popup ")) return reply("showing popup");
  if (lowered.starts_with("addtolog ")) return reply("Added log message");
  return reply("could not understand: '" + printable(request) + "'");
}

}  // namespace urteleop::sim
