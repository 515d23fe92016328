#pragma once
// The simulated controller as one in-process object: the ControllerModel (arm, generators,
// limits, modes) plus the URScript interpreter running the current program. The protocol
// servers and in-process users (tests, experiments) drive it the same way:
//
//   sim::SimController controller(config);
//   controller.submit_script("speedl([0.1,0,0,0,0,0], 0.5, 0.1)\n");
//   controller.step();                     // one controller cycle of virtual time
//   const auto& s = controller.state();    // everything the realtime packet carries
//   while (controller.pop_message(m)) ...  // robot messages for the primary interface
//
// step() allocates nothing; submit_script() compiles (and allocates) on the caller's thread. A
// server that must not compile or free on its cycle compiles elsewhere, hands the result to
// submit_compiled() and takes the programs it is done with back through take_retired().
// Rules (new script aborts the running one, refusals, protective stops): docs/SIMULATOR.md.

#include "urteleop/sim/model/controller_model.hpp"
#include "urteleop/sim/model/dropping_ring.hpp"
#include "urteleop/sim/urscript/urscript.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <string_view>

namespace urteleop::sim {

/// A robot message for the primary interface, in a fixed buffer (no allocation on the cycle).
struct ControllerMessage {
  enum class Kind : std::uint8_t {
    text,             // textmsg() output
    program_started,  // text: the program's name
    program_stopped,  // text: the program's name
    error,            // syntax or runtime error, refusal, protective stop; line/column when known
    safety,           // a protective stop: code = its ProtectiveStopCause, argument = the joint
                      // or plane (−1: none), text as the error's
  };
  Kind kind{Kind::text};
  int line{0};
  int column{0};
  int code{0};
  int argument{0};
  double time_s{0.0};
  std::array<char, 240> buffer{};
  std::uint8_t length{0};

  std::string_view text() const { return {buffer.data(), length}; }
  void set_text(std::string_view text);
};

/// One received script, as recorded by the controller.
struct ScriptRecord {
  std::uint64_t sequence{0};  // 0, 1, 2, ... over the controller's life
  std::uint64_t cycle{0};     // the cycle count when it arrived
  double time_s{0.0};
  std::string text;
  bool accepted{false};  // compiled and started
};

struct SimControllerOptions {
  ScriptLimits script_limits{};
  /// Scripts kept in the log (the oldest are dropped); the total count is kept regardless.
  std::size_t script_log_capacity{10000};
  /// ... and at most this many bytes of script text in it (the oldest are dropped first).
  std::size_t script_log_max_bytes{16U * 1024U * 1024U};
};

class SimController {
 public:
  explicit SimController(const SimControllerConfig& config = {}, const SimControllerOptions& options = {});
  SimController(const SimController&) = delete;
  SimController& operator=(const SimController&) = delete;

  /// A script as received on a controller port. Recorded; refused (error message, false) while
  /// motion is not allowed (not running, protective stop) or when it does not compile (error
  /// message with line and column; the running program goes on). Otherwise it aborts the
  /// running program and starts on the next step().
  bool submit_script(std::string_view text);
  /// The same for a script compiled by compile_script() on another thread: refused or started
  /// exactly as submit_script would, but nothing is compiled here. `text` is only for the log
  /// (empty: not logged); with script_log_capacity 0 nothing is allocated.
  bool submit_compiled(CompileResult compiled, std::string_view text = {});
  /// A program the controller no longer needs (replaced, or no longer the one `play` repeats),
  /// for the caller to destroy on another thread; false when there is none. Programs nobody
  /// takes are destroyed here, when more than a few wait, or by the next submit_script().
  bool take_retired(std::optional<Program>& out);

  /// One controller cycle: the program runs until it blocks, then the model advances.
  void step();

  const ControllerState& state() const { return model_.state(); }
  ControllerModel& model() { return model_; }
  const ControllerModel& model() const { return model_; }
  double cycle_period_s() const { return model_.cycle_period_s(); }

  /// The oldest queued robot message; false when there is none. The queue holds 128; when
  /// it overflows the oldest are dropped.
  bool pop_message(ControllerMessage& message) { return messages_.pop(message); }

  // --- Program control, as the dashboard offers it.
  bool program_loaded() const { return program_.has_value(); }
  bool program_running() const { return program_.has_value() && !paused_; }
  bool program_paused() const { return program_.has_value() && paused_; }
  /// A main program play() can act on: loaded, or ended and kept to run again. A `sec` program
  /// is never one.
  bool has_playable_program() const { return program_.has_value() || replay_.has_value(); }
  std::string_view program_name() const;
  /// Aborts the running program; the arm decelerates to rest. False when none runs.
  bool stop_program();
  /// Holds the program where it is and decelerates the arm; play() resumes it (the motion that
  /// was interrupted is not resumed: the program goes on with its next statement).
  bool pause_program();
  /// Resumes a paused program, or runs the last accepted script again (from its start, without
  /// compiling it again). False when neither.
  bool play();

  // --- Secondary programs (`sec name(): ... end`): they run beside the main program, stepped
  // after it in each cycle, without aborting it, and never move the arm (the compiler refuses
  // motion in them). Accepted whenever they compile, whatever the robot's mode (assumed: they
  // cannot move it); at most kMaxSecondaryPrograms at once, more are refused. They start and
  // end without program started/stopped messages; a runtime error is reported as an error
  // message and ends only that program.
  static constexpr std::size_t kMaxSecondaryPrograms = 4;
  std::size_t secondary_programs_running() const;

  // --- The script log.
  const std::deque<ScriptRecord>& script_log() const { return script_log_; }
  std::uint64_t scripts_received() const { return scripts_received_; }

 private:
  static void on_text(void* context, std::string_view text);
  ControllerMessage& push_message(ControllerMessage::Kind kind, std::string_view text, int line = 0, int column = 0);
  /// `for_switch`: a new script replaces it (the script-switching model, not the stop rule).
  void end_program(bool aborted, bool for_switch = false);
  void report_events();
  void apply_rtde_watchdog();
  /// Why a script cannot start now (protective stop, not running); empty when it can.
  std::string_view refusal() const;
  void start(Program program);
  bool start_secondary(Program& program);
  void step_secondary();
  void retire(std::optional<Program>& program);
  void log_script(ScriptRecord record);

  ControllerModel model_;
  SimControllerOptions options_;
  std::optional<Program> program_{};
  std::optional<Program> replay_{};                  // the last accepted program once it ended: what play() runs
  std::array<std::optional<Program>, 4> retired_{};  // waiting for take_retired()
  bool paused_{false};
  std::array<std::optional<Program>, kMaxSecondaryPrograms> secondary_{};
  int takeover_cycles_{0};  // cycles before a program that replaced another may run

  DroppingRing<ControllerMessage, 128> messages_{};

  std::deque<ScriptRecord> script_log_{};
  std::size_t script_log_bytes_{0};
  std::uint64_t scripts_received_{0};
};

}  // namespace urteleop::sim
