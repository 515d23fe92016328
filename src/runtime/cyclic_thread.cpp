#include "urteleop/runtime/cyclic_thread.hpp"

#include <pthread.h>
#include <sched.h>
#include <time.h>
#include <algorithm>
#include <cerrno>
#include <stdexcept>
#include <system_error>

namespace urteleop::runtime {

namespace {
// The longest single sleep of the loop: how late stop() may be noticed.
constexpr std::int64_t kStopSliceNs = 50'000'000;
}  // namespace

const char* to_string(Scheduling s) noexcept {
  switch (s) {
    case Scheduling::not_started:
      return "not started";
    case Scheduling::other:
      return "SCHED_OTHER";
    case Scheduling::fifo:
      return "SCHED_FIFO";
    case Scheduling::fifo_refused:
      return "SCHED_OTHER (SCHED_FIFO refused)";
  }
  return "unknown";
}

std::int64_t next_deadline_ns(std::int64_t deadline_ns, std::int64_t end_ns, std::int64_t period_ns,
                              std::uint64_t& missed) noexcept {
  const std::int64_t next = deadline_ns + period_ns;
  if (end_ns <= next) {
    missed = 0;
    return next;
  }
  // Overran: the first boundary at or after the end, counting the boundaries passed over.
  const std::int64_t periods = (end_ns - deadline_ns + period_ns - 1) / period_ns;
  missed = static_cast<std::uint64_t>(periods - 1);
  return deadline_ns + periods * period_ns;
}

NextCycle next_catch_up_cycle(std::int64_t deadline_ns, std::int64_t start_ns, std::int64_t end_ns,
                              std::int64_t period_ns, std::int64_t spacing_ns, std::uint64_t max_catch_up) noexcept {
  NextCycle next;
  next.deadline_ns = deadline_ns + period_ns;
  next.overran = end_ns > next.deadline_ns;
  if (end_ns >= next.deadline_ns) {
    // Deadlines due by now, the next one included: the oldest beyond the bound are dropped.
    const auto due = static_cast<std::uint64_t>((end_ns - next.deadline_ns) / period_ns) + 1;
    if (due > max_catch_up) {
      next.skipped = due - max_catch_up;
      next.deadline_ns += static_cast<std::int64_t>(next.skipped) * period_ns;
    }
  }
  next.wake_ns = std::max(next.deadline_ns, start_ns + spacing_ns);
  return next;
}

CyclicThread::CyclicThread(CyclicThreadConfig config) : config_(std::move(config)) {}

CyclicThread::~CyclicThread() { stop(); }

void CyclicThread::start_erased(std::function<CycleControl(const CycleInfo&)> cycle) {
  if (config_.period_ns <= 0) {
    throw std::invalid_argument("CyclicThread '" + config_.name + "': period_ns must be positive, got " +
                                std::to_string(config_.period_ns));
  }
  if (config_.catch_up_spacing_ns < 0 || config_.catch_up_spacing_ns >= config_.period_ns) {
    throw std::invalid_argument("CyclicThread '" + config_.name + "': catch_up_spacing_ns must be 0.." +
                                std::to_string(config_.period_ns - 1) + ", got " +
                                std::to_string(config_.catch_up_spacing_ns));
  }
  if (thread_.joinable()) {
    throw std::invalid_argument("CyclicThread '" + config_.name + "': already started");
  }
  cycle_ = std::move(cycle);
  stop_requested_.store(false, std::memory_order_release);
  running_.store(true, std::memory_order_release);
  try {
    thread_ = std::thread([this] { loop(); });
  } catch (...) {
    running_.store(false, std::memory_order_release);
    throw;
  }
}

void CyclicThread::stop() {
  stop_requested_.store(true, std::memory_order_release);
  if (thread_.joinable() && thread_.get_id() != std::this_thread::get_id()) thread_.join();
}

void CyclicThread::apply_scheduling() noexcept {
  const std::string short_name = config_.name.substr(0, 15);
  ::pthread_setname_np(::pthread_self(), short_name.c_str());
  if (config_.cpu >= 0 && config_.cpu < CPU_SETSIZE) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(config_.cpu), &set);
    pinned_.store(::pthread_setaffinity_np(::pthread_self(), sizeof(set), &set) == 0, std::memory_order_relaxed);
  }
  if (config_.fifo_priority <= 0) {
    scheduling_.store(Scheduling::other, std::memory_order_release);
    return;
  }
  sched_param param{};
  param.sched_priority = config_.fifo_priority;
  const int error = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &param);
  scheduling_error_.store(error, std::memory_order_relaxed);
  scheduling_.store(error == 0 ? Scheduling::fifo : Scheduling::fifo_refused, std::memory_order_release);
}

// The loop driven by config_.wake_on: one cycle per event, or at the deadline without one.
void CyclicThread::event_loop() noexcept {
  const std::int64_t period = config_.period_ns;
  std::int64_t deadline = steady_now_ns() + period + config_.event_slack_ns;
  std::uint64_t missed = 0;
  std::uint64_t index = 0;
  while (!stop_requested_.load(std::memory_order_acquire)) {
    bool event = false;
    for (std::int64_t now = steady_now_ns(); now < deadline && !stop_requested_.load(std::memory_order_acquire);
         now = steady_now_ns()) {
      if (config_.wake_on(std::min(deadline, now + kStopSliceNs))) {
        event = true;
        break;
      }
    }
    if (stop_requested_.load(std::memory_order_acquire)) break;
    const std::int64_t start = steady_now_ns();
    if (!event) {
      missed = 1;  // the watchdog ran this cycle: the event was late
      overruns_.fetch_add(1, std::memory_order_relaxed);
      missed_.fetch_add(1, std::memory_order_relaxed);
      wake_latency_.record_ns(start - deadline);
    }
    const CycleInfo info{index, event ? start : deadline, start, period, missed};
    missed = 0;
    const CycleControl control = cycle_(info);
    const std::int64_t end = steady_now_ns();
    cycle_time_.record_ns(end - start);
    ++index;
    cycles_.store(index, std::memory_order_relaxed);
    deadline = start + period + config_.event_slack_ns;
    if (control == CycleControl::stop) break;
  }
  running_.store(false, std::memory_order_release);
}

void CyclicThread::loop() noexcept {
  apply_scheduling();
  if (config_.wake_on) {
    event_loop();
    return;
  }
  const std::int64_t period = config_.period_ns;
  const std::int64_t spacing = config_.catch_up_spacing_ns;
  std::int64_t deadline = steady_now_ns() + period;
  std::int64_t wake = deadline;  // later than the deadline only while catching up
  bool behind = false;           // the next cycle was due before the last one ended
  std::uint64_t missed = 0;
  std::uint64_t index = 0;
  while (!stop_requested_.load(std::memory_order_acquire)) {
    // A long period is slept in slices, so that stop() never waits a whole period; the last
    // slice ends on the wake-up time itself, so the wake-up is as precise as one sleep.
    for (std::int64_t now = steady_now_ns(); now < wake && !stop_requested_.load(std::memory_order_acquire);
         now = steady_now_ns()) {
      const timespec wake_at = to_timespec(std::min(wake, now + kStopSliceNs));
      while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake_at, nullptr) == EINTR) {}
    }
    if (stop_requested_.load(std::memory_order_acquire)) break;
    const std::int64_t start = steady_now_ns();
    wake_latency_.record_ns(start - deadline);
    const CycleInfo info{index, deadline, start, period, missed};
    const CycleControl control = cycle_(info);
    const std::int64_t end = steady_now_ns();
    cycle_time_.record_ns(end - start);
    ++index;
    cycles_.store(index, std::memory_order_relaxed);
    // The last cycle has no next deadline to miss: counting one here would report a miss that
    // no cycle's CycleInfo shows (seen when a loaded machine made the last cycle end late).
    if (control == CycleControl::stop) break;
    if (spacing > 0) {
      const NextCycle next = next_catch_up_cycle(deadline, start, end, period, spacing, config_.max_catch_up);
      if (next.overran && !behind) overruns_.fetch_add(1, std::memory_order_relaxed);
      behind = next.deadline_ns < end;
      missed = next.skipped;
      missed_.fetch_add(missed, std::memory_order_relaxed);
      deadline = next.deadline_ns;
      wake = next.wake_ns;
      continue;
    }
    deadline = next_deadline_ns(deadline, end, period, missed);
    wake = deadline;
    if (missed > 0) {
      overruns_.fetch_add(1, std::memory_order_relaxed);
      missed_.fetch_add(missed, std::memory_order_relaxed);
    }
  }
  running_.store(false, std::memory_order_release);
}

CyclicThreadReport CyclicThread::report() const noexcept {
  CyclicThreadReport r;
  r.cycles = cycles();
  r.overruns = overruns();
  r.missed_deadlines = missed_deadlines();
  r.scheduling = scheduling();
  r.scheduling_error = scheduling_error_.load(std::memory_order_relaxed);
  r.pinned = pinned_.load(std::memory_order_relaxed);
  r.wake_latency = wake_latency_.summary();
  r.cycle_time = cycle_time_.summary();
  return r;
}

}  // namespace urteleop::runtime
