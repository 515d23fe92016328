#pragma once
// Figures of the program transport, from the program's echo in every state package (the
// sequence it applied, its status; ur/control_program.hpp): robot cycles seen, cycles the
// program ran without a fresh set-point, how old a set-point was when the robot reported using
// it, and device sample -> that report. Control thread only; no allocation.

#include "urteleop/runtime/timing_stats.hpp"
#include "urteleop/ur/robot_state.hpp"

#include <array>
#include <cstdint>

namespace urteleop::teleop {

/// Why the program ran a cycle without a fresh set-point, judged from the package before the
/// one that reported it: the state the set-point should have answered.
struct MissedSetpointCauses {
  std::uint64_t state_late{0};        // that state came over half a cycle late, or never came
  std::uint64_t answer_not_taken{0};  // answered within half a cycle of when it was due; still missed
  std::uint64_t answer_late{0};       // answered later, or not at all: the client's share
};

struct SetpointEchoFigures {
  std::uint64_t robot_cycles{0};                   // state packages with the program streaming
  std::uint64_t robot_cycles_without_setpoint{0};  // of those: the program extrapolated
  MissedSetpointCauses without_setpoint_causes{};  // the same cycles, by cause
  runtime::TimingSummary setpoint_age{};           // send returned -> first package showing it applied
  runtime::TimingSummary device_to_robot{};        // device sample produced -> that package
  /// Where device -> robot goes, per set-point sent from a fresh sample (docs/PERFORMANCE.md):
  runtime::TimingSummary state_to_cycle{};   // state package received -> the cycle woke
  runtime::TimingSummary sample_wait{};      // the cycle waited for the device's next sample
  runtime::TimingSummary sample_age{};       // the sample's age when the cycle read it
  runtime::TimingSummary read_to_send{};     // read -> send() returned (compute and send)
  runtime::TimingSummary sample_at_state{};  // the sample's age when the state package arrived (0: newer)
  runtime::TimingSummary state_lateness{};   // package arrival behind the controller's clock, above the run's least
};

/// One cycle's times (CLOCK_MONOTONIC ns), for the breakdown.
struct CycleTimes {
  std::int64_t state_received_ns{0};  // the state package the cycle used
  std::int64_t woke_ns{0};            // the cycle started
  std::int64_t read_ns{0};            // the device sample was read (after any wait)
  std::int64_t sample_ns{0};          // the sample was produced
  std::int64_t sent_ns{0};            // send() returned
};

class SetpointEcho {
 public:
  /// A set-point left: its sequence, when send() returned, the device sample it came from (0: none).
  void sent(std::int32_t sequence, std::int64_t sent_ns, std::int64_t sample_ns) noexcept;
  /// The times of a cycle that sent a set-point from a fresh sample.
  void cycle(const CycleTimes& t) noexcept;
  /// A state package the cycle read (each one once; older or repeated ones are ignored).
  void state(const ur::RobotState& state) noexcept;
  /// When `state` would have arrived had it not been late: its controller time on this clock by
  /// the least trip seen so far; its arrival when no trip is known yet (or its clock is not one).
  std::int64_t due_ns(const ur::RobotState& state) const noexcept;
  SetpointEchoFigures figures() const noexcept;

 private:
  struct Sent {
    std::int32_t sequence{0};
    std::int64_t sent_ns{0};
    std::int64_t sample_ns{0};
  };
  static constexpr std::size_t kRing = 256;  // set-points in flight; far more than a few cycles

  void judge_miss(const ur::RobotState& state) noexcept;
  std::int64_t first_answer_after(std::int64_t received_ns) const noexcept;

  std::array<Sent, kRing> ring_{};
  std::uint64_t last_state_{0};
  std::int32_t last_sent_{0};
  bool any_sent_{false};
  std::int64_t period_ns_{0};  // least controller-clock step between packages: the controller's cycle
  MissedSetpointCauses causes_{};
  std::int32_t last_applied_{0};
  std::uint64_t robot_cycles_{0};
  std::uint64_t without_setpoint_{0};
  runtime::TimingStats age_;
  runtime::TimingStats device_to_robot_;
  runtime::TimingStats state_to_cycle_;
  runtime::TimingStats sample_wait_;
  runtime::TimingStats sample_age_;
  runtime::TimingStats read_to_send_;
  runtime::TimingStats sample_at_state_;
  runtime::TimingStats state_lateness_;
  std::int64_t least_offset_ns_{INT64_MAX};  // least (arrival - controller time) so far
};

}  // namespace urteleop::teleop
