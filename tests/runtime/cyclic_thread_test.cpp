#include "urteleop/runtime/cyclic_thread.hpp"

#include <gtest/gtest.h>

#include <time.h>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <thread>
#include <vector>

namespace urteleop::runtime {
namespace {

using namespace std::chrono_literals;

// Waits (generously) for a condition; tests never depend on how fast it becomes true.
template <typename Predicate>
bool eventually(Predicate done, std::chrono::milliseconds timeout = 20s) {
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > give_up) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

// Every schedule, however noisy the machine: deadlines advance by whole periods, one plus the
// number of deadlines reported skipped; a cycle never starts before its deadline.
void expect_consistent_schedule(const std::vector<CycleInfo>& infos, std::int64_t period_ns) {
  for (std::size_t i = 0; i < infos.size(); ++i) {
    EXPECT_EQ(infos[i].index, i);
    EXPECT_EQ(infos[i].period_ns, period_ns);
    EXPECT_GE(infos[i].now_ns, infos[i].deadline_ns) << "cycle " << i << " started early";
    if (i > 0) {
      EXPECT_EQ(infos[i].deadline_ns - infos[i - 1].deadline_ns,
                period_ns * static_cast<std::int64_t>(1 + infos[i].missed_before))
          << "cycle " << i;
    }
  }
}

TEST(NextDeadline, OnTimeCycleTakesTheNextPeriod) {
  std::uint64_t missed = 99;
  EXPECT_EQ(next_deadline_ns(1000, 1500, 1000, missed), 2000);
  EXPECT_EQ(missed, 0U);
  EXPECT_EQ(next_deadline_ns(1000, 2000, 1000, missed), 2000);  // ends exactly on the deadline
  EXPECT_EQ(missed, 0U);
}

TEST(NextDeadline, OverrunSkipsToTheNextBoundaryAfterTheEnd) {
  std::uint64_t missed = 0;
  EXPECT_EQ(next_deadline_ns(1000, 2001, 1000, missed), 3000);
  EXPECT_EQ(missed, 1U);
  EXPECT_EQ(next_deadline_ns(1000, 4500, 1000, missed), 5000);
  EXPECT_EQ(missed, 3U);
  EXPECT_EQ(next_deadline_ns(1000, 5000, 1000, missed), 5000);
  EXPECT_EQ(missed, 3U);
}

TEST(NextCatchUpCycle, OnTimeCycleTakesTheNextPeriod) {
  const NextCycle next = next_catch_up_cycle(1000, 1010, 1500, 1000, 500, 25);
  EXPECT_EQ(next.deadline_ns, 2000);
  EXPECT_EQ(next.wake_ns, 2000);
  EXPECT_EQ(next.skipped, 0U);
  EXPECT_FALSE(next.overran);
}

TEST(NextCatchUpCycle, PassedDeadlinesRunLateSpacedOutNotBackToBack) {
  // Started 3.2 periods late: the deadline 2000 is run, half a period after this cycle's start.
  NextCycle next = next_catch_up_cycle(1000, 4200, 4300, 1000, 500, 25);
  EXPECT_TRUE(next.overran);
  EXPECT_EQ(next.deadline_ns, 2000);
  EXPECT_EQ(next.wake_ns, 4700);
  EXPECT_EQ(next.skipped, 0U);
  // Each late one half a period after the one before, until the schedule is back on its grid.
  std::int64_t deadline = next.deadline_ns;
  std::int64_t start = next.wake_ns;
  std::vector<std::int64_t> wakes;
  for (int i = 0; i < 6; ++i) {
    next = next_catch_up_cycle(deadline, start, start + 50, 1000, 500, 25);
    wakes.push_back(next.wake_ns);
    deadline = next.deadline_ns;
    start = next.wake_ns;
  }
  EXPECT_EQ(wakes, (std::vector<std::int64_t>{5200, 5700, 6200, 6700, 7200, 8000}));
  EXPECT_EQ(deadline, 8000);  // back on the grid: the next one wakes at its deadline
}

TEST(NextCatchUpCycle, BeyondTheBoundTheOldestDeadlinesAreSkipped) {
  // Ten deadlines passed (2000..11000) with room for 3: 2000..8000 dropped, 9000..11000 run.
  const NextCycle next = next_catch_up_cycle(1000, 11400, 11500, 1000, 500, 3);
  EXPECT_TRUE(next.overran);
  EXPECT_EQ(next.skipped, 7U);
  EXPECT_EQ(next.deadline_ns, 9000);
  EXPECT_EQ(next.wake_ns, 11900);
  // Without room, the next boundary after the end, as the skipping schedule does.
  const NextCycle none = next_catch_up_cycle(1000, 11400, 11500, 1000, 500, 0);
  EXPECT_EQ(none.deadline_ns, 12000);
  std::uint64_t missed = 0;
  EXPECT_EQ(next_deadline_ns(1000, 11500, 1000, missed), 12000);
  EXPECT_EQ(none.skipped, missed);
}

TEST(CyclicThread, CatchUpRunsEveryDeadlineOfAnOverrunSpacedOut) {
  constexpr std::int64_t kPeriod = 2'000'000;
  constexpr std::int64_t kSpacing = 1'000'000;
  constexpr std::size_t kCycles = 12;
  std::vector<CycleInfo> infos(kCycles);
  CyclicThreadConfig config{"test-catch-up", kPeriod, 0, -1};
  config.catch_up_spacing_ns = kSpacing;
  config.max_catch_up = 1000;  // 2 s: no machine stalls this test long enough to skip one
  CyclicThread thread(config);
  thread.start([&](const CycleInfo& info) noexcept {
    infos[info.index] = info;
    // Cycle 2 stalls for 3.5 periods (a host that stops the thread).
    if (info.index == 2) std::this_thread::sleep_for(std::chrono::nanoseconds(kPeriod * 7 / 2));
    return info.index + 1 == kCycles ? CycleControl::stop : CycleControl::keep_running;
  });
  ASSERT_TRUE(eventually([&] { return !thread.running(); }));
  thread.stop();
  // No deadline is dropped, none started early, and no two cycles ran closer than the spacing
  // (the machine may make them later, never earlier).
  for (std::size_t i = 1; i < kCycles; ++i) {
    EXPECT_EQ(infos[i].deadline_ns - infos[i - 1].deadline_ns, kPeriod) << "cycle " << i;
    EXPECT_EQ(infos[i].missed_before, 0U);
    EXPECT_GE(infos[i].now_ns, infos[i].deadline_ns);
    EXPECT_GE(infos[i].now_ns - infos[i - 1].now_ns, kSpacing) << "cycle " << i;
  }
  EXPECT_GE(thread.overruns(), 1U);
  EXPECT_EQ(thread.missed_deadlines(), 0U);
}

TEST(CyclicThread, RefusesACatchUpSpacingOfAPeriodOrMore) {
  CyclicThreadConfig config{"test-spacing", 1'000'000, 0, -1};
  config.catch_up_spacing_ns = 1'000'000;
  CyclicThread thread(config);
  EXPECT_THROW(thread.start([](const CycleInfo&) noexcept { return CycleControl::stop; }), std::invalid_argument);
}

TEST(CyclicThread, RunsCyclesUntilTheCycleAsksToStop) {
  constexpr std::int64_t kPeriod = 1'000'000;
  constexpr std::size_t kCycles = 25;
  std::vector<CycleInfo> infos(kCycles);
  CyclicThread thread({"test-stop", kPeriod, 0, -1});
  const std::int64_t before = steady_now_ns();
  thread.start([&](const CycleInfo& info) noexcept {
    infos[info.index] = info;
    return info.index + 1 == kCycles ? CycleControl::stop : CycleControl::keep_running;
  });
  ASSERT_TRUE(eventually([&] { return !thread.running(); }));
  thread.stop();
  EXPECT_EQ(thread.cycles(), kCycles);
  EXPECT_GE(infos[0].deadline_ns, before + kPeriod);
  expect_consistent_schedule(infos, kPeriod);
  EXPECT_EQ(thread.wake_latency().count(), kCycles);
  EXPECT_EQ(thread.cycle_time().count(), kCycles);
  EXPECT_GE(thread.wake_latency().min_ns(), 0);
  const CyclicThreadReport report = thread.report();
  EXPECT_EQ(report.cycles, kCycles);
  EXPECT_EQ(report.scheduling, Scheduling::other);
  EXPECT_EQ(report.wake_latency.count, kCycles);
}

TEST(CyclicThread, StopFromOutsideJoinsAndNoCycleRunsAfterIt) {
  CyclicThread thread({"test-ext", 500'000, 0, -1});
  std::atomic<std::uint64_t> ran{0};
  thread.start([&](const CycleInfo&) noexcept {
    ran.fetch_add(1, std::memory_order_relaxed);
    return CycleControl::keep_running;
  });
  EXPECT_TRUE(thread.running());
  ASSERT_TRUE(eventually([&] { return ran.load() >= 10; }));
  thread.stop();
  EXPECT_FALSE(thread.running());
  const std::uint64_t after_stop = ran.load();
  EXPECT_EQ(after_stop, thread.cycles());
  std::this_thread::sleep_for(5ms);
  EXPECT_EQ(ran.load(), after_stop);
  thread.stop();  // idempotent
}

// Issue 10 item 4: at a long period, stop() used to wait for the rest of it (20 s at 0.05 Hz).
TEST(CyclicThread, StopDuringALongPeriodReturnsWithinTheSlice) {
  CyclicThread thread({"test-slow", 10'000'000'000, 0, -1});  // 10 s
  std::atomic<std::uint64_t> ran{0};
  thread.start([&](const CycleInfo&) noexcept {
    ran.fetch_add(1, std::memory_order_relaxed);
    return CycleControl::keep_running;
  });
  std::this_thread::sleep_for(200ms);  // asleep toward the first deadline
  const auto begin = std::chrono::steady_clock::now();
  thread.stop();
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  EXPECT_LT(took_s, 1.0);
  EXPECT_EQ(ran.load(), 0U);  // the deadline had not come: no cycle ran
}

TEST(CyclicThread, ASlicedSleepStillWakesOnTheDeadline) {
  CyclicThread thread({"test-sliced", 230'000'000, 0, -1});  // several 50 ms slices
  std::vector<CycleInfo> infos;
  thread.start([&](const CycleInfo& info) noexcept {
    infos.push_back(info);
    return infos.size() >= 3 ? CycleControl::stop : CycleControl::keep_running;
  });
  ASSERT_TRUE(eventually([&] { return !thread.running(); }));
  thread.stop();
  ASSERT_EQ(infos.size(), 3U);
  expect_consistent_schedule(infos, 230'000'000);
}

TEST(CyclicThread, OverrunSkipsMissedDeadlinesInsteadOfBursting) {
  constexpr std::int64_t kPeriod = 2'000'000;
  constexpr std::size_t kCycles = 12;
  constexpr std::size_t kSlowCycle = 4;
  std::vector<CycleInfo> infos(kCycles);
  std::vector<std::int64_t> ends(kCycles);
  CyclicThread thread({"test-overrun", kPeriod, 0, -1});
  thread.start([&](const CycleInfo& info) noexcept {
    infos[info.index] = info;
    // Sleeps well past three following deadlines.
    if (info.index == kSlowCycle) std::this_thread::sleep_for(std::chrono::nanoseconds(3 * kPeriod + kPeriod / 2));
    ends[info.index] = steady_now_ns();
    return info.index + 1 == kCycles ? CycleControl::stop : CycleControl::keep_running;
  });
  ASSERT_TRUE(eventually([&] { return !thread.running(); }));
  thread.stop();

  expect_consistent_schedule(infos, kPeriod);
  const CycleInfo& after = infos[kSlowCycle + 1];
  EXPECT_GE(after.missed_before, 3U);
  EXPECT_GT(after.deadline_ns, ends[kSlowCycle]) << "the cycle after an overrun must not start at once";
  EXPECT_LE(after.deadline_ns - ends[kSlowCycle], kPeriod);
  EXPECT_GE(thread.overruns(), 1U);
  std::uint64_t missed_total = 0;
  std::uint64_t overrun_cycles = 0;
  for (const CycleInfo& info : infos) {
    missed_total += info.missed_before;
    overrun_cycles += info.missed_before > 0 ? 1 : 0;
  }
  EXPECT_EQ(thread.missed_deadlines(), missed_total);
  EXPECT_EQ(thread.overruns(), overrun_cycles);
  EXPECT_GE(thread.cycle_time().max_ns(), 3 * kPeriod);
}

TEST(CyclicThread, FifoRequestIsGrantedOrReportedAsRefused) {
  CyclicThread thread({"test-fifo", 1'000'000, 10, -1});
  std::atomic<std::uint64_t> ran{0};
  thread.start([&](const CycleInfo&) noexcept {
    ran.fetch_add(1);
    return ran.load() >= 5 ? CycleControl::stop : CycleControl::keep_running;
  });
  ASSERT_TRUE(eventually([&] { return !thread.running(); }));
  thread.stop();
  EXPECT_EQ(ran.load(), 5U);
  const CyclicThreadReport report = thread.report();
  if (report.scheduling == Scheduling::fifo_refused) {
    EXPECT_NE(report.scheduling_error, 0);
  } else {
    EXPECT_EQ(report.scheduling, Scheduling::fifo);
    EXPECT_EQ(report.scheduling_error, 0);
  }
}

TEST(CyclicThread, RejectsABadPeriodAndASecondStart) {
  CyclicThread bad({"test-bad", 0, 0, -1});
  EXPECT_THROW(bad.start([](const CycleInfo&) noexcept { return CycleControl::stop; }), std::invalid_argument);
  EXPECT_FALSE(bad.running());

  CyclicThread twice({"test-twice", 1'000'000, 0, -1});
  twice.start([](const CycleInfo&) noexcept { return CycleControl::keep_running; });
  EXPECT_THROW(twice.start([](const CycleInfo&) noexcept { return CycleControl::stop; }), std::invalid_argument);
  twice.stop();
}

TEST(CyclicThread, DestructorStopsARunningThread) {
  std::atomic<std::uint64_t> ran{0};
  {
    CyclicThread thread({"test-dtor", 500'000, 0, -1});
    thread.start([&](const CycleInfo&) noexcept {
      ran.fetch_add(1);
      return CycleControl::keep_running;
    });
    ASSERT_TRUE(eventually([&] { return ran.load() >= 3; }));
  }
  const std::uint64_t after = ran.load();
  std::this_thread::sleep_for(3ms);
  EXPECT_EQ(ran.load(), after);
}

TEST(VirtualCycles, RunsOnExactDeadlinesAndSkipsAfterAnOverrun) {
  VirtualClock clock(5'000);
  constexpr std::int64_t kPeriod = 1'000;
  std::vector<CycleInfo> infos;
  infos.reserve(10);
  const std::uint64_t ran = run_virtual_cycles(clock, kPeriod, 10, [&](const CycleInfo& info) noexcept {
    infos.push_back(info);
    clock.advance_ns(info.index == 3 ? 3'500 : 400);  // cycle 3 overruns by 2.5 periods
    return CycleControl::keep_running;
  });
  EXPECT_EQ(ran, 10U);
  ASSERT_EQ(infos.size(), 10U);
  expect_consistent_schedule(infos, kPeriod);
  EXPECT_EQ(infos[0].deadline_ns, 6'000);
  EXPECT_EQ(infos[0].now_ns, 6'000);
  EXPECT_EQ(infos[3].deadline_ns, 9'000);
  // Cycle 3 ended at 12'500: deadlines 10'000, 11'000 and 12'000 are skipped.
  EXPECT_EQ(infos[4].missed_before, 3U);
  EXPECT_EQ(infos[4].deadline_ns, 13'000);
  EXPECT_EQ(infos[4].now_ns, 13'000);
  EXPECT_EQ(infos[9].deadline_ns, 18'000);
  EXPECT_EQ(clock.now_ns(), 18'400);
}

TEST(VirtualCycles, StopsWhenTheCycleSaysSo) {
  VirtualClock clock;
  const std::uint64_t ran = run_virtual_cycles(clock, 10, 100, [](const CycleInfo& info) noexcept {
    return info.index == 6 ? CycleControl::stop : CycleControl::keep_running;
  });
  EXPECT_EQ(ran, 7U);
  EXPECT_EQ(clock.now_ns(), 70);
}

TEST(CyclicThread, AWakeSourceRunsOneCyclePerEventAndTheDeadlineWhenOneIsLate) {
  CyclicThreadConfig config;
  config.name = "test-events";
  config.period_ns = 2'000'000;
  config.event_slack_ns = 1'000'000;
  std::atomic<int> events_left{20};
  config.wake_on = [&events_left](std::int64_t deadline_ns) {
    if (events_left.load() > 0) {
      events_left.fetch_sub(1);
      return true;  // an event at once
    }
    const timespec until = to_timespec(deadline_ns);
    while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &until, nullptr) == EINTR) {}
    return false;  // none before the deadline
  };
  CyclicThread thread(config);
  std::vector<CycleInfo> seen;
  seen.reserve(32);
  thread.start([&seen](const CycleInfo& info) noexcept {
    seen.push_back(info);
    return seen.size() < 25 ? CycleControl::keep_running : CycleControl::stop;
  });
  while (thread.running()) std::this_thread::sleep_for(1ms);
  thread.stop();
  ASSERT_EQ(seen.size(), 25U);
  for (std::size_t i = 0; i < 20; ++i) EXPECT_EQ(seen[i].missed_before, 0U) << i;
  for (std::size_t i = 20; i < 25; ++i) {
    EXPECT_EQ(seen[i].missed_before, 1U) << i;
    // The watchdog cycle comes no earlier than period + slack after the previous cycle started.
    EXPECT_GE(seen[i].now_ns - seen[i - 1].now_ns, config.period_ns + config.event_slack_ns) << i;
  }
  EXPECT_EQ(thread.missed_deadlines(), 5U);
  EXPECT_EQ(thread.cycles(), 25U);
}

}  // namespace
}  // namespace urteleop::runtime
