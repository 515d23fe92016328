#include "urteleop/sim/server/dashboard_server.hpp"

#include "sim/server/primary_commands.hpp"

#include "urteleop/ur/dashboard.hpp"
#include "urteleop/ur/realtime.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <optional>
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
  return std::to_string(v.major) + "." + std::to_string(v.minor) + "." + std::to_string(v.bugfix) + "." +
         std::to_string(v.build);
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

// What a row's handler sees of one request.
struct DashboardRequestContext {
  std::string_view request;  // the line as received, trimmed (arguments keep their blanks)
  const DashboardView& view;
  bool running_program;  // running or pausing
};

using DashboardHandler = DashboardReply (*)(const DashboardRequestContext&);

DashboardReply formatted(const std::array<char, 128>& buffer, std::optional<std::size_t> n) {
  return DashboardReply{std::string(buffer.data(), n.value_or(0)), DashboardAction::none, false};
}

DashboardReply answer_robotmode(const DashboardRequestContext& c) {
  std::array<char, 128> buffer{};
  return formatted(buffer, ur::format_robotmode_reply(c.view.robot_mode, buffer));
}

DashboardReply answer_safetymode(const DashboardRequestContext& c) {
  std::array<char, 128> buffer{};
  return formatted(buffer, ur::format_safety_reply(c.view.safety_mode, true, buffer));
}

DashboardReply answer_safetystatus(const DashboardRequestContext& c) {
  std::array<char, 128> buffer{};
  return formatted(buffer, ur::format_safety_reply(c.view.safety_mode, false, buffer));
}

DashboardReply answer_program_state(const DashboardRequestContext& c) {
  const ur::DashboardProgramState state = c.running_program ? ur::DashboardProgramState::playing
                                          : c.view.program_state == ProgramState::paused
                                              ? ur::DashboardProgramState::paused
                                              : ur::DashboardProgramState::stopped;
  std::array<char, 128> buffer{};
  return formatted(buffer, ur::format_program_state_reply({state, "<unnamed>"}, buffer));
}

DashboardReply answer_running(const DashboardRequestContext& c) {
  // CB3 capitalises the boolean, e-Series does not.
  const bool capitalised = ur::profile_of(c.view.series).dashboard_capitalises_booleans;
  return reply(std::string("Program running: ") +
               (capitalised ? (c.running_program ? "True" : "False") : (c.running_program ? "true" : "false")));
}

DashboardReply answer_play(const DashboardRequestContext& c) {
  const bool can_play = c.view.has_program && c.view.robot_mode == RobotMode::running &&
                        c.view.safety_mode == SafetyMode::normal && !c.running_program;
  if (!can_play) return reply("Failed to execute: play");
  return reply("Starting program", DashboardAction::play);
}

DashboardReply answer_stop(const DashboardRequestContext& c) {
  if (c.view.program_state == ProgramState::stopped) return reply("Failed to execute: stop");
  return reply("Stopped", DashboardAction::stop);
}

DashboardReply answer_pause(const DashboardRequestContext& c) {
  if (!c.running_program) return reply("Failed to execute: pause");
  return reply("Pausing program", DashboardAction::pause);
}

DashboardReply answer_unlock_protective_stop(const DashboardRequestContext& c) {
  if (!detail::unlock_allowed(c.view.safety_mode, c.view.protective_stop_age_s, c.view.unlock_delay_s)) {
    return reply(
        "Cannot unlock protective stop until 5s after occurrence. Always inspect cause of "
        "protective stop before unlocking");
  }
  return reply("Protective stop releasing", DashboardAction::unlock_protective_stop);
}

DashboardReply answer_polyscope_version(const DashboardRequestContext& c) {
  const SoftwareVersion v = simulated_software(c.view.series);
  return reply("URSoftware " + version_number(v) + " (" + std::string(v.build_date) + ")");
}

DashboardReply answer_load(const DashboardRequestContext& c) {
  // No file system of programs: every .urp is missing.
  return reply("File not found: " + printable(trim(c.request.substr(std::min(c.request.size(), std::size_t{4})))));
}

DashboardReply answer_quit(const DashboardRequestContext&) {
  DashboardReply out = reply("Disconnected");
  out.close = true;
  return out;
}

DashboardReply answer_version(const DashboardRequestContext& c) {
  return reply(version_number(simulated_software(c.view.series)));
}

DashboardReply answer_robot_model(const DashboardRequestContext& c) { return reply(model_label(c.view.model_name)); }

DashboardReply not_understood(const DashboardRequestContext& c) {
  return reply("could not understand: '" + printable(c.request) + "'");
}

DashboardReply answer_user_role(const DashboardRequestContext& c) {
  // A CB3 command (the e-Series has operational modes instead). No role is set on the
  // simulator, so it has no restrictions: "none" (docs/SIMULATOR_SERVER.md).
  if (c.view.series != ControllerSeries::cb3) return not_understood(c);
  return reply("none");
}

// How a row recognises its request.
enum class DashboardMatch : std::uint8_t {
  command,  // ur::parse_request names `command` (client and server share that spelling)
  words,    // the lower-cased, blank-normalised line equals `words` (requests ur:: does not send)
  prefix,   // ... starts with `words` (the rest is an argument)
};

// A reply that depends on nothing but the request's name.
struct FixedReply {
  std::string_view text;
  DashboardAction action{DashboardAction::none};
};

struct DashboardRow {
  DashboardMatch match;
  ur::DashboardCommand command;  // for DashboardMatch::command
  std::string_view words;        // for words and prefix: lower case, single blanks
  DashboardHandler answer;       // nullptr: the row answers `fixed`
  FixedReply fixed;
};

constexpr DashboardRow by_command(ur::DashboardCommand command, DashboardHandler answer) {
  return {DashboardMatch::command, command, {}, answer, {}};
}
constexpr DashboardRow by_command(ur::DashboardCommand command, FixedReply fixed) {
  return {DashboardMatch::command, command, {}, nullptr, fixed};
}
constexpr DashboardRow by_words(std::string_view words, DashboardHandler answer) {
  return {DashboardMatch::words, ur::DashboardCommand::unknown, words, answer, {}};
}
constexpr DashboardRow by_words(std::string_view words, FixedReply fixed) {
  return {DashboardMatch::words, ur::DashboardCommand::unknown, words, nullptr, fixed};
}
constexpr DashboardRow by_prefix(std::string_view words, FixedReply fixed) {
  return {DashboardMatch::prefix, ur::DashboardCommand::unknown, words, nullptr, fixed};
}

// One row per command the simulator answers. `shutdown` has no row on purpose: the simulator is
// not shut down by a client, so it is answered like an unknown command.
using ur::DashboardCommand;
constexpr std::array kDashboardRows{
    by_command(DashboardCommand::robotmode, answer_robotmode),
    by_command(DashboardCommand::safetymode, answer_safetymode),
    by_command(DashboardCommand::safetystatus, answer_safetystatus),
    by_command(DashboardCommand::program_state, answer_program_state),
    by_command(DashboardCommand::running, answer_running),
    by_command(DashboardCommand::power_on, FixedReply{"Powering on", DashboardAction::power_on}),
    by_command(DashboardCommand::power_off, FixedReply{"Powering off", DashboardAction::power_off}),
    by_command(DashboardCommand::brake_release, FixedReply{"Brake releasing", DashboardAction::brake_release}),
    by_command(DashboardCommand::play, answer_play),
    by_command(DashboardCommand::stop, answer_stop),
    by_command(DashboardCommand::pause, answer_pause),
    by_command(DashboardCommand::unlock_protective_stop, answer_unlock_protective_stop),
    by_command(DashboardCommand::close_safety_popup, FixedReply{"closing safety popup"}),
    by_command(DashboardCommand::close_popup, FixedReply{"closing popup"}),
    by_command(DashboardCommand::restart_safety, FixedReply{"Restarting safety", DashboardAction::restart_safety}),
    by_command(DashboardCommand::polyscope_version, answer_polyscope_version),
    by_command(DashboardCommand::is_in_remote_control, FixedReply{"true"}),
    by_command(DashboardCommand::get_loaded_program, FixedReply{"No program loaded"}),
    by_command(DashboardCommand::load, answer_load),
    by_command(DashboardCommand::get_robot_model, answer_robot_model),
    by_command(DashboardCommand::get_serial_number, FixedReply{"20000000000"}),
    by_command(DashboardCommand::quit, answer_quit),
    by_words("version", answer_version),
    by_words("isprogramsaved", FixedReply{"true <unnamed>"}),
    by_words("get operational mode", FixedReply{"NONE"}),
    by_words("get user role", answer_user_role),
    by_words("getuserrole", answer_user_role),
    by_words("savelog", FixedReply{"Log saved to disk"}),
    by_prefix("popup ", FixedReply{"showing popup"}),
    by_prefix("addtolog ", FixedReply{"Added log message"}),
};

bool matches(const DashboardRow& row, ur::DashboardCommand parsed, std::string_view lowered) {
  switch (row.match) {
    case DashboardMatch::command:
      return row.command == parsed;
    case DashboardMatch::words:
      return lowered == row.words;
    case DashboardMatch::prefix:
      return lowered.starts_with(row.words);
  }
  return false;
}

}  // namespace

DashboardReply answer_dashboard(std::string_view line, const DashboardView& view) {
  const std::string_view request = trim(line);
  const std::string command = normalise(request);
  const ur::DashboardCommand parsed = ur::parse_request(command).command;
  const std::string lowered = lower(command);
  const DashboardRequestContext context{
      request, view, view.program_state == ProgramState::running || view.program_state == ProgramState::pausing};
  for (const DashboardRow& row : kDashboardRows) {
    if (!matches(row, parsed, lowered)) continue;
    return row.answer != nullptr ? row.answer(context) : reply(std::string(row.fixed.text), row.fixed.action);
  }
  return not_understood(context);
}

}  // namespace urteleop::sim
