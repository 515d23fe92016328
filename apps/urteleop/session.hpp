#pragma once
// One teleoperation session as `run` and `demo` start it: the embedded simulator when asked,
// the robot client, the device, the real-time loop, the live status line and the summary.

#include "sim_wiring.hpp"
#include "view_wiring.hpp"

#include "urteleop/teleop/realtime_session.hpp"
#include "urteleop/teleop/session_config.hpp"

#include <nlohmann/json.hpp>

#include <atomic>
#include <optional>
#include <string>

namespace urteleop::app {

struct SessionOutput {
  bool live_status{true};                    // a one-line status, redrawn, when stderr is a terminal
  bool quiet{false};                         // no progress lines at all (JSON mode)
  std::string command{"run"};                // prefixes the lost-robot line
  std::optional<view::ServerConfig> view{};  // also serve the live view (docs/VIEW.md)
};

/// What `realtime` asked for and got (empty texts when it was not asked).
struct RealtimeReport {
  bool asked{false};
  std::string memory;    // "locked" or "refused (reason)"
  std::string device;    // "SCHED_FIFO 79", "refused (reason)", or "not ours" (an SDK's thread)
  std::string robot_io;  // the robot client's I/O thread, the same way
};

struct SessionReport {
  RealtimeReport realtime;
  teleop::RealtimeSessionResult result;
  std::string controller;
  std::string device;
  std::string robot;       // "sim (ur10, cb3) at 127.0.0.1:40123" or the host
  std::string robot_lost;  // "lost the robot at HOST:PORT: connection closed after 12.3 s"; empty if not
  ur::Transport transport{ur::Transport::scripts};
  std::uint64_t robot_cycles{0};  // controller cycles the run spanned (its clock), either transport
};

/// Runs the session `setup` describes (on the embedded simulator when setup.sim.use_sim) until
/// its duration, `stop_requested` or a lost robot (then `robot_lost` says why, and that line is
/// on stderr at once, even in JSON mode).
SessionReport run_session(const SessionSetup& setup, const SessionOutput& output,
                          const std::atomic<bool>& stop_requested);

/// The run cycled but never teleoperated (a clutch never pressed): said in the summary, exit 1.
bool never_engaged(const SessionReport& report);
/// Why the run stopped before its end ("device-stale after 3.16 s engaged", the lost robot);
/// empty when it ran to the end (engaged, idle with the clutch open, or stopped by its duration).
std::string stopped_early(const SessionReport& report);
/// exit_ok, or exit_failure for a lost robot or an operator who never engaged.
int session_exit_status(const SessionReport& report);

/// The summary as JSON (every key is documented in docs/TELEMETRY.md).
nlohmann::json summary_json(const SessionReport& report);
/// The summary for a person: a few aligned lines.
std::string summary_text(const SessionReport& report);
/// Two summaries side by side (demo --compare).
std::string compare_text(const SessionReport& a, const SessionReport& b);

}  // namespace urteleop::app
