#pragma once
// TCP speed, acceleration and jerk by finite differences over fresh robot states (the
// controller's own clock), so that cycles that see the same state again neither divide by zero
// nor count twice. Pure and allocation-free: the control thread and the live view both use it.

#include <array>
#include <cmath>
#include <cstdint>

namespace urteleop::telemetry {

struct TcpDerivatives {
  std::uint64_t sequence{0};
  double time_s{0.0};
  double speed_mps{0.0};
  double acceleration_mps2{0.0};
  double jerk_mps3{0.0};
  int samples{0};

  /// One robot state: its sequence number (0: none yet), controller time and TCP twist.
  void update(std::uint64_t state_sequence, double controller_time_s, const std::array<double, 6>& twist) noexcept {
    if (state_sequence == 0 || state_sequence == sequence) return;
    const double speed = std::sqrt(twist[0] * twist[0] + twist[1] * twist[1] + twist[2] * twist[2]);
    if (!std::isfinite(speed) || !std::isfinite(controller_time_s)) return;
    const double dt = controller_time_s - time_s;
    if (samples > 0 && dt > 0.0) {
      const double acceleration = (speed - speed_mps) / dt;
      if (samples > 1) jerk_mps3 = (acceleration - acceleration_mps2) / dt;
      acceleration_mps2 = acceleration;
    }
    samples = samples < 2 ? samples + 1 : samples;
    sequence = state_sequence;
    time_s = controller_time_s;
    speed_mps = speed;
  }
};

}  // namespace urteleop::telemetry
