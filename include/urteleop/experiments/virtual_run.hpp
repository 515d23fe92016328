#pragma once
// A whole teleoperation session in virtual time: a scripted (or replayed) operator, the
// Teleoperator, and the simulator in the same process through InProcessLink. Deterministic and
// much faster than real time; the experiments and the acceptance tests are built on it.

#include "urteleop/device/scripted.hpp"
#include "urteleop/sim/server/sim_controller.hpp"
#include "urteleop/telemetry/run_statistics.hpp"
#include "urteleop/teleop/teleoperator.hpp"
#include "urteleop/ur/robot_client.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

namespace urteleop::experiments {

/// Faults injected at given virtual times (negative: never).
struct VirtualFaults {
  double device_stall_at_s{-1.0};  // the device stops producing
  double device_resume_at_s{-1.0};
  double disconnect_at_s{-1.0};  // the link drops
  double reconnect_at_s{-1.0};
  double protective_stop_at_s{-1.0};  // the controller raises a protective stop
  double unlock_at_s{-1.0};           // ... and it is unlocked (as from the dashboard)
  /// Between these times the state the control cycle reads reports TCP x = corrupt_tcp_x_m
  /// (a proxy corrupting realtime packets): the arm itself is where it is.
  double corrupt_state_at_s{-1.0};
  double corrupt_state_until_s{-1.0};
  double corrupt_tcp_x_m{50.0};
};

struct VirtualRunConfig {
  sim::SimControllerConfig robot{};     // model, series, initial joints, lag, noise
  teleop::TeleoperatorConfig teleop{};  // period, mapping, controller
  double duration_s{10.0};              // control time; the operator source decides its motion
  /// How commands reach the simulated controller (ur::Transport): one script per command, or
  /// set-points to urteleop's control program through the RTDE input registers.
  ur::Transport transport{ur::Transport::scripts};
  ur::ControlProgramConfig program{};
  VirtualFaults faults{};
  /// Makes the Teleoperator's controller (a custom one); empty: the built-in one that
  /// teleop.controller names.
  std::function<std::unique_ptr<teleop::Controller>(const kinematics::Kinematics&)> make_controller{};
  /// Called after every control cycle (progress bars, custom probes). May be empty.
  std::function<void(const teleop::CycleResult&)> on_cycle{};
};

struct VirtualRunResult {
  std::vector<telemetry::CycleRecord> records;  // one per control cycle
  telemetry::RunSummary summary;
  std::uint64_t protective_stops{0};
  std::uint64_t scripts_sent{0};    // scripts: one per command; program: the uploads
  std::uint64_t setpoints_sent{0};  // program transport: set-points written to the registers
  std::uint64_t program_uploads{0};
  teleop::SupervisorState final_state{teleop::SupervisorState::waiting_for_robot};
  math::UrPoseVector final_actual_pose{};
  math::UrPoseVector final_target_pose{};
};

/// Runs the session. `operator_source` is sampled at its own timing (e.g. 1 kHz with jitter);
/// the control cycle sees the newest sample, as it would a real device's latest-value box.
VirtualRunResult run_virtual(const device::SampleSource& operator_source, const VirtualRunConfig& config);

}  // namespace urteleop::experiments
