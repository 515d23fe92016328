#pragma once
// A thread that runs a cycle function at a fixed period, sleeping to absolute deadlines on
// CLOCK_MONOTONIC (so the period never drifts, unlike a relative sleep), optionally under
// SCHED_FIFO, and measuring itself: wake-up latency, cycle time, overruns and missed deadlines.
// A cycle that ends after the next deadline does not cause a burst of catch-up cycles: by
// default the schedule skips to the next period boundary and the skipped deadlines are counted;
// with a catch-up spacing the passed deadlines are run late instead, spaced out, never back to
// back (CyclicThreadConfig::catch_up_spacing_ns).
//
// The same cycle function also runs in virtual time through run_virtual_cycles (deterministic
// experiments and tests), with the same CycleInfo.

#include "urteleop/runtime/clock.hpp"
#include "urteleop/runtime/timing_stats.hpp"

#include <atomic>
#include <concepts>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>
#include <type_traits>

namespace urteleop::runtime {

/// What the cycle function is told each cycle.
struct CycleInfo {
  std::uint64_t index{0};       // 0, 1, 2, ... (cycles actually run)
  std::int64_t deadline_ns{0};  // the scheduled wake-up time
  std::int64_t now_ns{0};       // when the cycle actually started
  std::int64_t period_ns{0};
  std::uint64_t missed_before{0};  // deadlines skipped just before this cycle (0 normally)
  double now_s() const noexcept { return ns_to_s(now_ns); }
  double period_s() const noexcept { return ns_to_s(period_ns); }
};

/// What the cycle function returns: keep going, or end the thread's loop.
enum class CycleControl { keep_running, stop };

template <typename F>
concept CycleFunction = std::is_nothrow_invocable_r_v<CycleControl, F&, const CycleInfo&>;

struct CyclicThreadConfig {
  std::string name{"cyclic"};  // thread name (first 15 characters are used)
  std::int64_t period_ns{10'000'000};
  int fifo_priority{0};  // 1..99 asks for SCHED_FIFO; 0 keeps the default policy
  int cpu{-1};           // pin to this CPU when >= 0
  /// Optional wake source: the loop then waits by calling it instead of sleeping, and a cycle
  /// runs as soon as it returns true (an event, e.g. a robot state package, arrived before
  /// `deadline_ns`). The deadline is `period_ns` + `event_slack_ns` after the previous cycle's
  /// start: when no event came by then the cycle runs anyway (a local watchdog) and the deadline
  /// counts as missed. Must not throw; it is called with deadlines at most 50 ms ahead.
  std::function<bool(std::int64_t deadline_ns)> wake_on{};
  std::int64_t event_slack_ns{0};
  /// 0: an overrun skips the deadlines it passed (CycleInfo::missed_before counts them). Above 0
  /// (and below the period): the passed deadlines are run late, one cycle each, each at least
  /// this long after the start of the one before, until the schedule is back on its period; at
  /// most `max_catch_up` of them, the older ones beyond that are skipped and counted. For a loop
  /// whose every period must happen (a simulated controller's clock) and whose cycles someone
  /// answers in between. Not used with wake_on.
  std::int64_t catch_up_spacing_ns{0};
  std::uint64_t max_catch_up{0};
};

/// The scheduling the thread actually got.
enum class Scheduling {
  not_started,
  other,         // SCHED_OTHER, as asked
  fifo,          // SCHED_FIFO at the asked priority
  fifo_refused,  // SCHED_FIFO was asked but not permitted; running under SCHED_OTHER
};
const char* to_string(Scheduling s) noexcept;

/// Counters and distributions, copied out for reporting.
struct CyclicThreadReport {
  std::uint64_t cycles{0};
  std::uint64_t overruns{0};          // cycles that ended after the following deadline (with a
                                      // catch-up spacing: once for each backlog)
  std::uint64_t missed_deadlines{0};  // deadlines skipped because of overruns
  Scheduling scheduling{Scheduling::not_started};
  int scheduling_error{0};  // errno of a refused request (EPERM, EINVAL), else 0
  bool pinned{false};
  TimingSummary wake_latency;  // actual wake-up minus deadline
  TimingSummary cycle_time;    // time spent in the cycle function
};

class CyclicThread {
 public:
  explicit CyclicThread(CyclicThreadConfig config);
  ~CyclicThread();  // stops and joins
  CyclicThread(const CyclicThread&) = delete;
  CyclicThread& operator=(const CyclicThread&) = delete;

  /// Starts the thread running `cycle` once per period, first deadline one period from now.
  /// Throws std::invalid_argument for a non-positive period or a second start,
  /// std::system_error when the thread cannot be created.
  template <CycleFunction F>
  void start(F cycle) {
    start_erased(std::function<CycleControl(const CycleInfo&)>(std::move(cycle)));
  }

  /// Asks the loop to end after the current cycle and joins the thread. Idempotent. The loop
  /// notices within one period or 50 ms, whichever is shorter (long periods sleep in slices).
  void stop();

  /// True between start() and the loop's end (stop(), or a cycle returning CycleControl::stop).
  bool running() const noexcept { return running_.load(std::memory_order_acquire); }

  const CyclicThreadConfig& config() const noexcept { return config_; }
  std::uint64_t cycles() const noexcept { return cycles_.load(std::memory_order_relaxed); }
  std::uint64_t overruns() const noexcept { return overruns_.load(std::memory_order_relaxed); }
  std::uint64_t missed_deadlines() const noexcept { return missed_.load(std::memory_order_relaxed); }
  Scheduling scheduling() const noexcept { return scheduling_.load(std::memory_order_acquire); }
  const TimingStats& wake_latency() const noexcept { return wake_latency_; }
  const TimingStats& cycle_time() const noexcept { return cycle_time_; }
  /// Readable from any thread at any time.
  CyclicThreadReport report() const noexcept;

 private:
  void start_erased(std::function<CycleControl(const CycleInfo&)> cycle);
  void loop() noexcept;
  void event_loop() noexcept;
  void apply_scheduling() noexcept;

  CyclicThreadConfig config_;
  std::function<CycleControl(const CycleInfo&)> cycle_;
  std::thread thread_;
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> running_{false};
  std::atomic<std::uint64_t> cycles_{0};
  std::atomic<std::uint64_t> overruns_{0};
  std::atomic<std::uint64_t> missed_{0};
  std::atomic<Scheduling> scheduling_{Scheduling::not_started};
  std::atomic<int> scheduling_error_{0};
  std::atomic<bool> pinned_{false};
  TimingStats wake_latency_;
  TimingStats cycle_time_;
};

/// The deadline after `deadline_ns` for a cycle that ended at `end_ns`: the next period boundary
/// strictly after `end_ns` when the cycle overran, else `deadline_ns + period_ns`. `missed`
/// receives the number of skipped deadlines. Shared by the real and the virtual loop.
std::int64_t next_deadline_ns(std::int64_t deadline_ns, std::int64_t end_ns, std::int64_t period_ns,
                              std::uint64_t& missed) noexcept;

/// The cycle after one with deadline `deadline_ns` that started at `start_ns` and ended at
/// `end_ns`, when passed deadlines are run late (CyclicThreadConfig::catch_up_spacing_ns).
struct NextCycle {
  std::int64_t deadline_ns{0};  // its place on the period grid
  std::int64_t wake_ns{0};      // when it runs: its deadline, or later while catching up
  std::uint64_t skipped{0};     // deadlines beyond max_catch_up, dropped
  bool overran{false};          // the cycle ended after the following deadline
};
NextCycle next_catch_up_cycle(std::int64_t deadline_ns, std::int64_t start_ns, std::int64_t end_ns,
                              std::int64_t period_ns, std::int64_t spacing_ns, std::uint64_t max_catch_up) noexcept;

/// Runs `cycle` `cycles` times in virtual time: before each cycle the clock is set to the
/// deadline. The cycle may advance the clock itself (to model its own duration); an overrun then
/// skips deadlines exactly as CyclicThread does. Returns the number of cycles run.
template <CycleFunction F>
std::uint64_t run_virtual_cycles(VirtualClock& clock, std::int64_t period_ns, std::uint64_t cycles, F&& cycle) {
  std::int64_t deadline = clock.now_ns() + period_ns;
  std::uint64_t missed = 0;
  std::uint64_t run = 0;
  while (run < cycles) {
    if (clock.now_ns() < deadline) clock.set_ns(deadline);
    const CycleInfo info{run, deadline, clock.now_ns(), period_ns, missed};
    ++run;
    if (cycle(info) == CycleControl::stop) break;
    deadline = next_deadline_ns(deadline, clock.now_ns(), period_ns, missed);
  }
  return run;
}

}  // namespace urteleop::runtime
