#pragma once
// The teleoperation cycle: device sample → safety supervisor → mapping → controller → link →
// telemetry record. One call per control period, from a real-time thread (CyclicThread) or from
// a virtual-time loop that also steps the in-process simulator. Nothing in cycle() allocates,
// blocks or throws.

#include "urteleop/device/input_device.hpp"
#include "urteleop/kinematics/kinematics.hpp"
#include "urteleop/teleop/command_guard.hpp"
#include "urteleop/teleop/controller.hpp"
#include "urteleop/teleop/mapping.hpp"
#include "urteleop/teleop/state_check.hpp"
#include "urteleop/telemetry/record.hpp"
#include "urteleop/ur/robot_link.hpp"

#include <cstdint>
#include <memory>
#include <string_view>

namespace urteleop::teleop {

/// What the supervisor let the cycle do.
enum class SupervisorState : std::uint8_t {
  waiting_for_robot,  // no robot state yet: nothing is sent
  idle,               // clutch open: the arm is stopped and holds
  teleoperating,      // engaged: commands stream
  device_stale,       // the device stopped producing: stopped, waits for the operator
  robot_stale,        // robot state stopped arriving: stopped, no motion commands
  robot_not_ready,    // protective stop, or the robot is not running: paused
  invalid_input,      // a non-finite number from the device, or an implausible robot state: stopped
  stopped,            // stop() was called: nothing more is sent but stopl
};
std::string_view to_string(SupervisorState state);

/// What the cycle reads from the device this period.
struct DeviceInput {
  device::ReadStatus status{device::ReadStatus::kNoSample};
  device::DeviceSample sample;
  device::DeviceKind kind{device::DeviceKind::kAbsolute};
};

struct TeleoperatorConfig {
  double period_s{0.008};
  MappingConfig mapping{};
  ControllerKind controller{ControllerKind::feedback};
  ControllerConfig controller_config{};
  /// stopl deceleration on a fault, on clutch release and on exit (m/s²).
  double stop_acceleration_mps2{2.0};
  /// What makes a robot state implausible (an implausible state stops the arm like a NaN).
  StateCheckConfig state_check{};
};

struct CycleResult {
  SupervisorState state{SupervisorState::waiting_for_robot};
  bool sent{false};
  ur::SendStatus send_status{ur::SendStatus::not_connected};
  bool correction{false};
  ur::RobotMode robot_mode{ur::RobotMode::disconnected};
  ur::SafetyMode safety_mode{ur::SafetyMode::normal};
  telemetry::CycleRecord record;
};

class Teleoperator {
 public:
  Teleoperator(ur::RobotLink& link, const kinematics::Kinematics& kinematics, const TeleoperatorConfig& config);
  /// With a controller of the caller's (config.controller is then not used); nullptr: the
  /// built-in one config.controller names.
  Teleoperator(ur::RobotLink& link, const kinematics::Kinematics& kinematics, const TeleoperatorConfig& config,
               std::unique_ptr<Controller> controller);

  const TeleoperatorConfig& config() const { return config_; }
  SupervisorState state() const { return state_; }

  /// One control cycle at time `now_s` (seconds on the run's clock) with this period's device
  /// reading.
  CycleResult cycle(double now_s, const DeviceInput& device) noexcept;

  /// Sends stopl now and sends nothing else afterwards. Call on exit, on a signal or when an
  /// exception escapes; safe to call more than once.
  void stop() noexcept;

  /// For devices without a clutch button (always engaged): lets teleoperation resume after a
  /// fault. With a clutch, releasing and pressing it again does the same.
  void rearm() noexcept { rearm_requested_ = true; }

  /// Why the last implausible robot state was refused (nullptr: none so far).
  const char* last_implausible_reason() const noexcept { return last_implausible_; }

 private:
  bool send(const ur::Command& command, CycleResult& result) noexcept;
  void halt(SupervisorState reason, CycleResult& result) noexcept;

  ur::RobotLink* link_;
  const kinematics::Kinematics* kinematics_;
  TeleoperatorConfig config_;
  Mapping mapping_;
  std::unique_ptr<Controller> controller_;
  CommandGuard guard_;
  StateCheck state_check_;
  const char* last_implausible_{nullptr};
  SupervisorState state_{SupervisorState::waiting_for_robot};
  bool moving_{false};          // a motion command went out since the last stopl
  bool fault_latched_{false};   // a fault happened: wait for the operator to re-engage
  bool clutch_seen_open_{false};
  bool rearm_requested_{false};
  bool was_engaged_{false};
  double start_time_s_{0.0};
  double previous_time_s_{-1.0};
  std::uint64_t cycles_{0};
  ur::RobotState robot_{};
};

}  // namespace urteleop::teleop
