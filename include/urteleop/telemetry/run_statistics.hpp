#pragma once
// The run summary: cycle timing, tracking error, peak TCP speed and acceleration. Accumulated
// one record at a time on the control thread (no allocation: timing goes into a fixed histogram).

#include "urteleop/runtime/timing_stats.hpp"
#include "urteleop/telemetry/record.hpp"

#include <array>
#include <cstdint>

namespace urteleop::telemetry {

struct RunSummary {
  std::uint64_t cycles{0};
  std::uint64_t missed_deadlines{0};
  std::uint64_t overruns{0};
  double duration_s{0.0};
  double rate_hz{0.0};                   // cycles per second actually run
  runtime::TimingSummary period_jitter;  // |period − nominal period|
  runtime::TimingSummary cycle_time;
  // Device sample produced → its cycle's script handed to the socket (real time only; empty in
  // virtual time). One value per cycle that sent a whole command while the sample was fresh.
  runtime::TimingSummary sample_to_send;
  // Tracking: distance between the operator's target and the robot's TCP, engaged cycles only.
  double rms_error_mm{0.0};
  double max_error_mm{0.0};
  double final_error_mm{0.0};
  double rms_error_rad{0.0};
  double max_error_rad{0.0};
  double final_error_rad{0.0};
  // The same against the mapping's raw target, before the target filter.
  double raw_rms_error_mm{0.0};
  double raw_max_error_mm{0.0};
  double raw_final_error_mm{0.0};
  double raw_rms_error_rad{0.0};
  double raw_max_error_rad{0.0};
  double raw_final_error_rad{0.0};
  double peak_tcp_speed_mps{0.0};
  // From the reported TCP speed, differenced over the controller's own time stamps, once per new
  // state: a late or early control cycle changes neither.
  double peak_tcp_acceleration_mps2{0.0};
  double peak_tcp_jerk_mps3{0.0};
  std::uint64_t engaged_cycles{0};  // cycles whose tracking error counted (teleoperating)
  double last_engaged_s{-1.0};      // run time of the last of them (negative: never engaged)
  std::uint64_t commands_sent{0};
  std::uint64_t corrections{0};
  std::uint64_t send_failures{0};
  std::uint64_t telemetry_dropped{0};
  /// Cycles with each bit of CycleRecord::mapping_flags set (bit k at index k): how often the
  /// limits, the guard or the state check held the motion back, and why.
  std::array<std::uint64_t, 32> flag_cycles{};
  /// Cycles whose state (CycleRecord::state) was each supervisor state, by its number.
  std::array<std::uint64_t, 16> state_cycles{};
  /// Gaps in the device's samples and in the robot's state (runs of cycles without fresh data
  /// after some had come), whether ridden out or not, and the longest: from the last cycle with
  /// fresh data to the last one without (one control period of resolution).
  std::uint64_t device_gaps{0};
  double longest_device_gap_s{0.0};
  std::uint64_t robot_gaps{0};
  double longest_robot_gap_s{0.0};
};

class RunStatistics {
 public:
  explicit RunStatistics(double nominal_period_s) : nominal_period_s_(nominal_period_s) {}

  /// Adds one cycle. `engaged`: whether tracking error counts this cycle.
  void add(const CycleRecord& record, bool engaged) noexcept;
  void set_missed_deadlines(std::uint64_t missed, std::uint64_t overruns) noexcept {
    missed_ = missed;
    overruns_ = overruns;
  }
  void set_telemetry_dropped(std::uint64_t dropped) noexcept { dropped_ = dropped; }
  /// Adds one sample-to-send latency (ns), measured by the real-time loop around the send.
  void add_sample_to_send_ns(std::int64_t latency_ns) noexcept { sample_to_send_.record_ns(latency_ns); }

  RunSummary summary() const noexcept;

 private:
  double nominal_period_s_;
  std::uint64_t cycles_{0};
  std::uint64_t tracked_{0};
  std::uint64_t missed_{0};
  std::uint64_t overruns_{0};
  std::uint64_t dropped_{0};
  std::uint64_t commands_{0};
  std::uint64_t corrections_{0};
  std::uint64_t send_failures_{0};
  std::array<std::uint64_t, 32> flag_cycles_{};
  std::array<std::uint64_t, 16> state_cycles_{};
  std::uint64_t device_gaps_{0};
  std::uint64_t robot_gaps_{0};
  double longest_device_gap_s_{0.0};
  double longest_robot_gap_s_{0.0};
  double previous_device_gap_s_{0.0};
  double previous_robot_gap_s_{0.0};
  double first_time_s_{0.0};
  double last_time_s_{0.0};
  // One tracking error's sum of squares, maximum and last value over the engaged cycles.
  struct ErrorTrack {
    double sum_sq{0.0};
    double max{0.0};
    double last{0.0};
    void add(double e) noexcept {
      sum_sq += e * e;
      max = max > e ? max : e;
      last = e;
    }
  };
  ErrorTrack error_m_;
  ErrorTrack error_rad_;
  ErrorTrack raw_error_m_;
  ErrorTrack raw_error_rad_;
  double peak_speed_{0.0};
  double peak_acceleration_{0.0};
  double peak_jerk_{0.0};
  double last_engaged_s_{-1.0};
  bool have_previous_twist_{false};
  bool have_previous_acceleration_{false};
  std::array<double, 3> previous_velocity_{};
  std::array<double, 3> previous_acceleration_{};
  double previous_stamp_s_{0.0};
  runtime::TimingStats jitter_;
  runtime::TimingStats cycle_time_;
  runtime::TimingStats sample_to_send_;
};

}  // namespace urteleop::telemetry
