// The control program's text (embedded by CMake from resources/urteleop_control.script), its
// rendering with the configured registers and limits, and Command -> register values.

#include "urteleop/ur/control_program.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace urteleop::ur {

namespace detail {
extern const char kControlProgramText[];  // generated: control_program_text.cpp
}

namespace {

void require_program(bool ok, const char* field, const std::string& why) {
  if (!ok) throw std::invalid_argument(std::string("ControlProgramConfig.") + field + ": " + why);
}

std::string number_text(double v) {
  std::array<char, 32> text{};
  std::snprintf(text.data(), text.size(), "%.17g", v);
  return text.data();
}

std::string register_name(const ProgramRegister& r, int address) {
  const bool input = r.direction == RegisterDirection::input;
  const char* kind = r.type == RegisterType::int32 ? "int" : "double";
  return std::string(input ? "input_" : "output_") + kind + "_register_" + std::to_string(address);
}

std::string program_register_names(const ControlProgramConfig& config, RegisterDirection direction) {
  std::string out;
  for (const ProgramRegister& r : kProgramRegisters) {
    if (r.direction != direction) continue;
    if (!out.empty()) out += ',';
    out += register_name(r, config.register_of(r));
  }
  return out;
}

}  // namespace

std::string_view to_string(ProgramStatus status) noexcept {
  switch (status) {
    case ProgramStatus::not_running:
      return "not_running";
    case ProgramStatus::ready:
      return "ready";
    case ProgramStatus::streaming:
      return "streaming";
    case ProgramStatus::extrapolating:
      return "extrapolating";
    case ProgramStatus::stale_stop:
      return "stale_stop";
    case ProgramStatus::stopped:
      return "stopped";
    case ProgramStatus::exited:
      return "exited";
  }
  return "unknown";
}

void ControlProgramConfig::validate() const {
  const int last = register_base + std::max(kProgramIntRegisterSpan, kProgramFloatRegisterSpan) - 1;
  require_program(register_base >= 0 && last <= kRegisterLast, "register_base",
                  "must leave room for " + std::to_string(kProgramFloatRegisterSpan) + " float registers in 0.." +
                      std::to_string(kRegisterLast) + " (at most " +
                      std::to_string(kRegisterLast + 1 - kProgramFloatRegisterSpan) + "), got " +
                      std::to_string(register_base));
  require_program(extrapolate_cycles >= 0 && extrapolate_cycles <= 100, "extrapolate_cycles",
                  "must be in [0, 100], got " + std::to_string(extrapolate_cycles));
  require_program(std::isfinite(stop_linear_m_s2) && stop_linear_m_s2 > 0, "stop_linear_m_s2",
                  "must be a positive deceleration in m/s^2");
  require_program(std::isfinite(stop_joint_rad_s2) && stop_joint_rad_s2 > 0, "stop_joint_rad_s2",
                  "must be a positive deceleration in rad/s^2");
  require_program(std::isfinite(watchdog_min_hz) && watchdog_min_hz > 0, "watchdog_min_hz",
                  "must be a positive frequency in Hz");
}

std::string_view control_program_template() noexcept { return detail::kControlProgramText; }

std::string render_control_program(const ControlProgramConfig& config) {
  config.validate();
  const std::string_view text = control_program_template();
  std::string out;
  out.reserve(text.size() + 64);
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t open = text.find("{{", at);
    if (open == std::string_view::npos) {
      out.append(text.substr(at));
      break;
    }
    out.append(text.substr(at, open - at));
    const std::size_t close = text.find("}}", open);
    if (close == std::string_view::npos) throw std::logic_error("control program: unclosed {{ placeholder");
    const std::string_view key = text.substr(open + 2, close - open - 2);
    std::string value;
    for (const ProgramRegister& r : kProgramRegisters) {
      if (r.role == key) value = std::to_string(config.register_of(r));
    }
    if (key == "extrapolate_cycles") value = std::to_string(config.extrapolate_cycles);
    if (key == "stop_linear_m_s2") value = number_text(config.stop_linear_m_s2);
    if (key == "stop_joint_rad_s2") value = number_text(config.stop_joint_rad_s2);
    if (key == "watchdog_min_hz") value = number_text(config.watchdog_min_hz);
    if (value.empty()) throw std::logic_error("control program: unknown placeholder {{" + std::string(key) + "}}");
    out.append(value);
    at = close + 2;
  }
  return out;
}

std::string program_input_names(const ControlProgramConfig& config) {
  return program_register_names(config, RegisterDirection::input);
}
std::string program_output_names(const ControlProgramConfig& config) {
  return program_register_names(config, RegisterDirection::output);
}

std::optional<ScriptError> to_setpoint(const Command& command, std::int32_t sequence, ProgramSetpoint& out) noexcept {
  ScriptBuffer checked;  // the formatter's checks (finite, in range), not its text
  if (auto error = format_script(command, checked)) return error;
  ProgramSetpoint s;
  s.sequence = sequence;
  switch (command.kind) {
    case CommandKind::speedl:
      s.mode = static_cast<std::int32_t>(ProgramMode::speedl);
      break;
    case CommandKind::speedj:
      s.mode = static_cast<std::int32_t>(ProgramMode::speedj);
      break;
    case CommandKind::servoj:
      s.mode = static_cast<std::int32_t>(ProgramMode::servoj);
      break;
    case CommandKind::stopl:
      s.mode = static_cast<std::int32_t>(ProgramMode::stopl);
      break;
    case CommandKind::stopj:
      s.mode = static_cast<std::int32_t>(ProgramMode::stopj);
      break;
    case CommandKind::movel:
    case CommandKind::movej:
      return ScriptError{"kind", "is not streamed by the control program (speedl, speedj, servoj, stopl, stopj)"};
  }
  const bool has_target = command.kind != CommandKind::stopl && command.kind != CommandKind::stopj;
  for (std::size_t j = 0; j < 6; ++j) s.values[j] = has_target ? command.target[j] : 0.0;
  s.values[6] = command.acceleration;
  s.values[7] = command.time_s.value_or(0.0);
  s.values[8] = command.lookahead_time_s;
  s.values[9] = command.gain;
  out = s;
  return std::nullopt;
}

ProgramSetpoint exit_setpoint(std::int32_t sequence) noexcept {
  ProgramSetpoint s;
  s.mode = static_cast<std::int32_t>(ProgramMode::exit);
  s.sequence = sequence;
  return s;
}

}  // namespace urteleop::ur
