#pragma once
// The program transport: urteleop's own control program (resources/urteleop_control.script,
// embedded at build time) runs once on the controller and reads one set-point per controller
// cycle from RTDE input registers. This header is the contract between that program and the
// client: the register layout (one table), the mode and status codes, the program's parameters,
// and the conversion of a Command into register values (allocation-free).

#include "urteleop/ur/command.hpp"
#include "urteleop/ur/script.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace urteleop::ur {

/// What the client asks the program to do (input_int_register base+0).
enum class ProgramMode : std::int32_t { idle = 0, speedl = 1, speedj = 2, servoj = 3, stopl = 4, stopj = 5, exit = 6 };

/// What the program reports (output_int_register base+1). 0 until a program wrote it.
enum class ProgramStatus : std::int32_t {
  not_running = 0,    // nothing written yet (no program, or the registers were reset)
  ready = 1,          // started, waiting for the first set-point
  streaming = 2,      // this cycle used a fresh set-point
  extrapolating = 3,  // this cycle had no fresh set-point: the last one was extended
  stale_stop = 4,     // too many cycles without a fresh set-point: decelerated, program ended
  stopped = 5,        // a stopl/stopj set-point brought the arm to rest; the program waits
  exited = 6,         // the client asked the program to end (after a stop)
};
std::string_view to_string(ProgramStatus status) noexcept;

enum class RegisterType : std::uint8_t { int32, float64 };
enum class RegisterDirection : std::uint8_t { input, output };

/// One register of the layout: its role (also the script's {{placeholder}}), type, direction and
/// offset from the configured base.
struct ProgramRegister {
  std::string_view role;
  RegisterType type;
  RegisterDirection direction;
  int offset;
};

/// The register layout. Inputs in this order form the RTDE input recipe; the outputs are added to
/// the state recipe. Integer and float registers are numbered separately on the controller.
inline constexpr std::array kProgramRegisters{
    ProgramRegister{"mode", RegisterType::int32, RegisterDirection::input, 0},
    ProgramRegister{"sequence", RegisterType::int32, RegisterDirection::input, 1},
    ProgramRegister{"value_0", RegisterType::float64, RegisterDirection::input, 0},
    ProgramRegister{"value_1", RegisterType::float64, RegisterDirection::input, 1},
    ProgramRegister{"value_2", RegisterType::float64, RegisterDirection::input, 2},
    ProgramRegister{"value_3", RegisterType::float64, RegisterDirection::input, 3},
    ProgramRegister{"value_4", RegisterType::float64, RegisterDirection::input, 4},
    ProgramRegister{"value_5", RegisterType::float64, RegisterDirection::input, 5},
    ProgramRegister{"acceleration", RegisterType::float64, RegisterDirection::input, 6},
    ProgramRegister{"time", RegisterType::float64, RegisterDirection::input, 7},
    ProgramRegister{"lookahead_time", RegisterType::float64, RegisterDirection::input, 8},
    ProgramRegister{"gain", RegisterType::float64, RegisterDirection::input, 9},
    ProgramRegister{"applied_sequence", RegisterType::int32, RegisterDirection::output, 0},
    ProgramRegister{"program_status", RegisterType::int32, RegisterDirection::output, 1},
};
inline constexpr std::size_t kProgramInputCount = 12;  // the first rows of kProgramRegisters
inline constexpr std::size_t kProgramOutputCount = kProgramRegisters.size() - kProgramInputCount;
inline constexpr int kProgramIntRegisterSpan = 2;     // per direction
inline constexpr int kProgramFloatRegisterSpan = 10;  // inputs only
inline constexpr int kRegisterLast = 47;              // int and float registers are 0..47

struct ControlProgramConfig {
  // 24..47 is the range the RTDE guide leaves to external RTDE clients (0..23 is reserved for
  // fieldbus/PLC adapters, and it is where ur_rtde puts its registers by default); UR's Client
  // Library uses no int or float input registers. Integers 24-25 in and out, floats 24-33 in.
  int register_base{24};
  int extrapolate_cycles{3};      // cycles a stale set-point is extended before the stop
  double stop_linear_m_s2{2.0};   // stopl deceleration after a speedl stream went stale
  double stop_joint_rad_s2{4.0};  // stopj deceleration otherwise (and on exit)
  double watchdog_min_hz{10.0};   // rtde_set_watchdog on the sequence register ("stop")

  /// Throws std::invalid_argument naming the field.
  void validate() const;
  int register_of(const ProgramRegister& r) const noexcept { return register_base + r.offset; }
};

/// The embedded program text, placeholders unfilled.
std::string_view control_program_template() noexcept;
/// The program with every {{placeholder}} filled from `config` (validated). Setup code only.
std::string render_control_program(const ControlProgramConfig& config);
/// Comma-separated RTDE names: the input recipe, and the outputs to add to the state recipe.
std::string program_input_names(const ControlProgramConfig& config);
std::string program_output_names(const ControlProgramConfig& config);

/// One set-point as the input recipe carries it, in kProgramRegisters order.
struct ProgramSetpoint {
  std::int32_t mode{0};
  std::int32_t sequence{0};
  std::array<double, kProgramFloatRegisterSpan> values{};
};

/// Converts a command into a set-point (no allocation). The command is checked by the same rules
/// as format_script; movel and movej are refused (they are not streamed; the program transport
/// carries speedl, speedj, servoj, stopl and stopj).
std::optional<ScriptError> to_setpoint(const Command& command, std::int32_t sequence, ProgramSetpoint& out) noexcept;
/// The exit set-point: stop (stopj at the configured deceleration) and end the program.
ProgramSetpoint exit_setpoint(std::int32_t sequence) noexcept;

}  // namespace urteleop::ur
