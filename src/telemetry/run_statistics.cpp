#include "urteleop/telemetry/run_statistics.hpp"

#include "urteleop/runtime/clock.hpp"

#include <algorithm>
#include <cmath>

namespace urteleop::telemetry {

void RunStatistics::add(const CycleRecord& r, bool engaged) noexcept {
  if (cycles_ == 0) first_time_s_ = r.time_s;
  ++cycles_;
  last_time_s_ = r.time_s;
  if (cycles_ > 1 && r.period_s > 0.0) {
    jitter_.record_ns(runtime::s_to_ns(std::abs(r.period_s - nominal_period_s_)));
  }
  cycle_time_.record_ns(runtime::s_to_ns(r.cycle_time_s));
  if (r.command_kind != 255) ++commands_;
  if (r.correction) ++corrections_;
  for (std::size_t bit = 0; bit < flag_cycles_.size(); ++bit) {
    if ((r.mapping_flags >> bit) & 1U) ++flag_cycles_[bit];
  }
  if (r.state < state_cycles_.size()) ++state_cycles_[r.state];
  if (r.command_kind != 255 && r.send_status > 1) ++send_failures_;  // not sent or queued
  if (r.device_gap_s > 0.0 && !(previous_device_gap_s_ > 0.0)) ++device_gaps_;
  if (r.robot_gap_s > 0.0 && !(previous_robot_gap_s_ > 0.0)) ++robot_gaps_;
  longest_device_gap_s_ = std::max(longest_device_gap_s_, r.device_gap_s);
  longest_robot_gap_s_ = std::max(longest_robot_gap_s_, r.robot_gap_s);
  previous_device_gap_s_ = r.device_gap_s;
  previous_robot_gap_s_ = r.robot_gap_s;

  if (engaged) {
    ++tracked_;
    error_m_.add(r.position_error_m);
    error_rad_.add(r.rotation_error_rad);
    raw_error_m_.add(r.raw_position_error_m);
    raw_error_rad_.add(r.raw_rotation_error_rad);
    last_engaged_s_ = r.time_s;
  }

  const std::array<double, 3> v{r.actual_twist[0], r.actual_twist[1], r.actual_twist[2]};
  const double speed = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  peak_speed_ = std::max(peak_speed_, speed);
  // The controller's clock when the link gives one, else the cycle's.
  const double stamp = r.robot_time_s > 0.0 ? r.robot_time_s : r.time_s;
  if (!have_previous_twist_) {
    previous_velocity_ = v;
    previous_stamp_s_ = stamp;
    have_previous_twist_ = true;
  } else if (stamp > previous_stamp_s_) {  // else the same state again: nothing new
    const double dt = stamp - previous_stamp_s_;
    const std::array<double, 3> a{(v[0] - previous_velocity_[0]) / dt, (v[1] - previous_velocity_[1]) / dt,
                                  (v[2] - previous_velocity_[2]) / dt};
    peak_acceleration_ = std::max(peak_acceleration_, std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]));
    if (have_previous_acceleration_) {
      const double jx = a[0] - previous_acceleration_[0];
      const double jy = a[1] - previous_acceleration_[1];
      const double jz = a[2] - previous_acceleration_[2];
      peak_jerk_ = std::max(peak_jerk_, std::sqrt(jx * jx + jy * jy + jz * jz) / dt);
    }
    previous_acceleration_ = a;
    have_previous_acceleration_ = true;
    previous_velocity_ = v;
    previous_stamp_s_ = stamp;
  }
}

RunSummary RunStatistics::summary() const noexcept {
  RunSummary s;
  s.cycles = cycles_;
  s.missed_deadlines = missed_;
  s.overruns = overruns_;
  s.duration_s =
      cycles_ > 1 ? last_time_s_ - first_time_s_ + nominal_period_s_ : nominal_period_s_ * static_cast<double>(cycles_);
  s.rate_hz = s.duration_s > 0.0 ? static_cast<double>(cycles_) / s.duration_s : 0.0;
  s.period_jitter = jitter_.summary();
  s.cycle_time = cycle_time_.summary();
  s.sample_to_send = sample_to_send_.summary();
  if (tracked_ > 0) {
    s.rms_error_mm = 1e3 * std::sqrt(error_m_.sum_sq / static_cast<double>(tracked_));
    s.rms_error_rad = std::sqrt(error_rad_.sum_sq / static_cast<double>(tracked_));
    s.raw_rms_error_mm = 1e3 * std::sqrt(raw_error_m_.sum_sq / static_cast<double>(tracked_));
    s.raw_rms_error_rad = std::sqrt(raw_error_rad_.sum_sq / static_cast<double>(tracked_));
  }
  s.max_error_mm = 1e3 * error_m_.max;
  s.max_error_rad = error_rad_.max;
  s.final_error_mm = 1e3 * error_m_.last;
  s.final_error_rad = error_rad_.last;
  s.raw_max_error_mm = 1e3 * raw_error_m_.max;
  s.raw_max_error_rad = raw_error_rad_.max;
  s.raw_final_error_mm = 1e3 * raw_error_m_.last;
  s.raw_final_error_rad = raw_error_rad_.last;
  s.peak_tcp_speed_mps = peak_speed_;
  s.peak_tcp_acceleration_mps2 = peak_acceleration_;
  s.peak_tcp_jerk_mps3 = peak_jerk_;
  s.engaged_cycles = tracked_;
  s.last_engaged_s = last_engaged_s_;
  s.commands_sent = commands_;
  s.corrections = corrections_;
  s.flag_cycles = flag_cycles_;
  s.state_cycles = state_cycles_;
  s.device_gaps = device_gaps_;
  s.longest_device_gap_s = longest_device_gap_s_;
  s.robot_gaps = robot_gaps_;
  s.longest_robot_gap_s = longest_robot_gap_s_;
  s.send_failures = send_failures_;
  s.telemetry_dropped = dropped_;
  return s;
}

}  // namespace urteleop::telemetry
