#pragma once
// Fault injection for the simulator's servers: what can go wrong between a controller and its
// clients, made to happen on purpose and reproducibly. A FaultPlan says what and when; the
// FaultInjector turns it into one decision per controller cycle, from the cycle index and a
// seeded generator only, so the same plan and seed give the same faults on every run and for
// any number of clients. Semantics in docs/SIMULATOR_SERVER.md ("Faults").

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <string_view>

namespace urteleop::sim {

/// The server ports, as bits of a mask (which ports a fault affects).
enum class ServerPort : std::uint8_t { dashboard, primary, secondary, realtime, rtde };
inline constexpr std::uint8_t kServerPortCount = 5;
inline constexpr std::uint8_t port_bit(ServerPort port) {
  return static_cast<std::uint8_t>(1U << static_cast<unsigned>(port));
}
inline constexpr std::uint8_t kAllServerPorts = 0x1F;
/// "dashboard", "primary", "secondary", "realtime", "rtde".
const char* to_string(ServerPort port);
std::optional<ServerPort> parse_server_port(std::string_view name);

/// Which cycles a packet fault hits: each cycle with `probability` (seeded), and/or every
/// `every_n`-th cycle (cycles n, 2n, 3n, ... counted from 1). Both off by default.
struct PacketFault {
  double probability{0.0};
  std::uint32_t every_n{0};

  bool enabled() const { return probability > 0.0 || every_n > 0; }
};

/// The ranges a plan's values must be in (docs/SIMULATOR_SERVER.md, "Faults"); outside them a
/// value is a configuration error, never silently "no fault" (a huge time would overflow the
/// cycle count it becomes).
inline constexpr double kMaxScriptLatency_s = 60.0;
inline constexpr double kMaxPacketDelay_s = 10.0;
inline constexpr double kMaxFaultTime_s = 1e6;  // disconnect_at, protective_stop_at
inline constexpr std::uint32_t kMaxFaultEveryN = 1U << 30U;

struct FaultPlan {
  /// Extra delay between a script's arrival and its start (virtual seconds).
  double script_start_latency_s{0.0};
  /// State packets withheld from every client for the hit cycle (realtime packet, the RTDE
  /// data package and the 10 Hz ROBOT_STATE when one falls due in that cycle).
  PacketFault drop_state{};
  /// State packets of the hit cycle held back for `delay_s` and then sent (out of order with
  /// the packets sent meanwhile, as a congested link delivers them).
  PacketFault delay_state{};
  double delay_s{0.05};
  /// Seed of the generator behind the probabilities.
  std::uint64_t seed{1};
  /// At this time (seconds since the server started) every connection on `disconnect_ports` is
  /// closed by the server; clients may connect again afterwards.
  std::optional<double> disconnect_at_s{};
  std::uint8_t disconnect_ports{kAllServerPorts};
  /// At this time the controller raises a protective stop (as if a limit had been hit).
  std::optional<double> protective_stop_at_s{};

  bool any() const {
    return script_start_latency_s > 0.0 || drop_state.enabled() || delay_state.enabled() ||
           disconnect_at_s.has_value() || protective_stop_at_s.has_value();
  }
};

/// Empty when the plan is usable; otherwise a message naming the first bad field
/// (e.g. "drop_probability: must be in [0, 1], got 1.5").
std::string validate(const FaultPlan& plan);

/// What happens in one controller cycle.
struct CycleFaults {
  bool drop_state{false};
  /// > 0: hold this cycle's state packets back for this many cycles.
  std::uint32_t delay_cycles{0};
  bool disconnect{false};
  bool protective_stop{false};
};

/// Pure per-cycle decisions from a plan. Call step() once per cycle with increasing indices.
class FaultInjector {
 public:
  FaultInjector() : FaultInjector(FaultPlan{}, 0.008) {}
  FaultInjector(const FaultPlan& plan, double cycle_period_s);

  /// Decisions for cycle `cycle` (0-based), whose end is at (cycle + 1) · period.
  CycleFaults step(std::uint64_t cycle);
  /// Cycles a script waits before it starts (script_start_latency_s rounded up to cycles).
  std::uint64_t script_latency_cycles() const { return script_latency_cycles_; }
  const FaultPlan& plan() const { return plan_; }

 private:
  bool hit(const PacketFault& fault, std::uint64_t cycle);

  FaultPlan plan_{};
  double period_s_{0.008};
  std::uint32_t delay_cycles_{0};
  std::uint64_t script_latency_cycles_{0};
  std::optional<std::uint64_t> disconnect_cycle_{};
  std::optional<std::uint64_t> protective_stop_cycle_{};
  std::mt19937_64 generator_{1};
};

}  // namespace urteleop::sim
