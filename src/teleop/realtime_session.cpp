#include "urteleop/teleop/realtime_session.hpp"

#include "urteleop/teleop/force_cue.hpp"

#include "urteleop/runtime/clock.hpp"
#include "urteleop/runtime/cyclic_thread.hpp"
#include "urteleop/telemetry/csv_log.hpp"
#include "urteleop/telemetry/tcp_derivatives.hpp"

#include <algorithm>
#include <chrono>
#include <memory>
#include <thread>

namespace urteleop::teleop {

namespace {

// Passes everything to the real link and notes when the last send returned (the moment the
// script bytes are in the socket, which the session needs for the sample-to-send latency) and
// when the link last had fresh state (a lost robot). Control thread only, like send() itself.
class SendTimingLink final : public ur::RobotLink {
 public:
  SendTimingLink(ur::RobotLink& link, std::int64_t start_ns) noexcept : link_(&link), fresh_ns_(start_ns) {}

  bool latest(ur::RobotState& out) const noexcept override {
    const bool fresh = link_->latest(out);
    if (fresh) fresh_ns_ = runtime::steady_now_ns();
    return fresh;
  }
  ur::SendResult send(const ur::Command& command) noexcept override {
    const ur::SendResult result = link_->send(command);
    returned_ns_ = runtime::steady_now_ns();
    return result;
  }
  ur::SendResult engage() noexcept override { return link_->engage(); }
  std::uint64_t wait_for_state_after(std::uint64_t sequence, std::int64_t deadline_ns) const noexcept override {
    return link_->wait_for_state_after(sequence, deadline_ns);
  }
  std::int32_t last_setpoint_sequence() const noexcept override { return link_->last_setpoint_sequence(); }
  std::int64_t last_send_returned_ns() const noexcept { return returned_ns_; }
  std::int64_t last_fresh_ns() const noexcept { return fresh_ns_; }

 private:
  ur::RobotLink* link_;
  std::int64_t returned_ns_{0};
  mutable std::int64_t fresh_ns_;
};

}  // namespace

RealtimeSessionResult run_realtime(device::InputDevice& device, ur::RobotLink& link,
                                   const kinematics::Kinematics& kinematics, const RealtimeSessionConfig& config,
                                   const std::atomic<bool>& stop_requested,
                                   const std::function<void(const StatusSnapshot&)>& on_status) {
  // The caller waited for the robot's first state before starting: the silence counts from now.
  const std::int64_t start_ns = runtime::steady_now_ns();
  SendTimingLink timed_link(link, start_ns);
  Teleoperator teleop(timed_link, kinematics, config.teleop);
  telemetry::RunStatistics statistics(config.teleop.period_s);
  std::unique_ptr<telemetry::CsvLog> log;
  if (!config.log_path.empty()) log = std::make_unique<telemetry::CsvLog>(config.log_path);
  runtime::LatestBox<StatusSnapshot> status;
  std::atomic<bool> finished{false};
  std::atomic<bool> robot_lost{false};
  const std::int64_t robot_timeout_ns = config.robot_timeout_s > 0.0 ? runtime::s_to_ns(config.robot_timeout_s) : 0;
  std::atomic<std::uint8_t> final_state{0};

  runtime::CyclicThreadConfig thread_config;
  thread_config.name = "urteleop-control";
  thread_config.period_ns = runtime::s_to_ns(config.teleop.period_s);
  thread_config.fifo_priority = config.fifo_priority;
  std::uint64_t robot_sequence_seen = 0;  // control thread only
  SetpointEcho echo;                      // control thread only
  if (config.synchronise_to_robot) {
    thread_config.wake_on = [&timed_link, &robot_sequence_seen](std::int64_t deadline_ns) noexcept {
      const std::uint64_t newest = timed_link.wait_for_state_after(robot_sequence_seen, deadline_ns);
      const bool arrived = newest > robot_sequence_seen;
      robot_sequence_seen = newest;
      return arrived;
    };
    thread_config.event_slack_ns = thread_config.period_ns / 2;
  }
  runtime::CyclicThread thread(thread_config);
  const std::int64_t sample_wait_ns =
      config.synchronise_to_robot
          ? runtime::s_to_ns(std::clamp(config.sample_wait_s, 0.0, kMaxSampleWaitFraction * config.teleop.period_s))
          : 0;
  const double device_rate_hz = device.caps().nominal_rate_hz;
  const std::int64_t device_period_ns = device_rate_hz > 0.0 ? runtime::s_to_ns(1.0 / device_rate_hz) : 0;

  const std::int64_t end_ns = config.duration_s > 0.0 ? start_ns + runtime::s_to_ns(config.duration_s) : INT64_MAX;
  std::int64_t window_start_ns = start_ns;
  std::uint64_t window_cycles = 0;
  double window_rate = 0.0;
  telemetry::TcpDerivatives derivatives;

  thread.start([&](const runtime::CycleInfo& info) noexcept -> runtime::CycleControl {
    if (stop_requested.load(std::memory_order_relaxed) || info.now_ns >= end_ns) {
      teleop.stop();
      finished.store(true, std::memory_order_release);
      return runtime::CycleControl::stop;
    }
    DeviceInput input;
    input.kind = device.caps().kind;
    std::int64_t read_ns = info.now_ns;
    input.status = device.read(input.sample, read_ns);
    // The program takes the set-point at its next cycle: the device's next sample, when it is
    // due within the wait, is worth waiting for (bounded; a late one leaves the sample we have).
    // The wait ends a fixed time after the state package was due, not after it came: a late
    // package (the controller made up a stall, or the trip was slow) leaves less of the cycle to
    // answer in, and one later than the wait gets no wait at all.
    std::int64_t wait_until_ns = info.now_ns;
    if (sample_wait_ns > 0 && device_period_ns > 0 && input.status == device::ReadStatus::fresh) {
      ur::RobotState prompting;
      if (timed_link.latest(prompting)) wait_until_ns = echo.due_ns(prompting) + sample_wait_ns;
    }
    if (wait_until_ns > info.now_ns && input.sample.produced_ns + device_period_ns <= wait_until_ns) {
      (void)device.wait_for_sample_after(input.sample.sequence, wait_until_ns);
      read_ns = runtime::steady_now_ns();
      input.status = device.read(input.sample, read_ns);  // the same one, judged now, when none came
    }
    CycleResult result = teleop.cycle(runtime::ns_to_s(info.now_ns - start_ns), input);
    const std::int64_t done_ns = runtime::steady_now_ns();
    if (config.force_loop != nullptr)
      config.force_loop->publish_cue(make_force_cue(teleop, result, kinematics, done_ns));
    // Only whole lines count (a queued remainder leaves later), and only fresh samples: a stale
    // one's stopl was caused by the silence, not by the sample.
    if (result.sent && result.send_status == ur::SendStatus::sent && input.status == device::ReadStatus::fresh) {
      statistics.add_sample_to_send_ns(timed_link.last_send_returned_ns() - input.sample.produced_ns);
    }
    if (config.synchronise_to_robot) {
      if (result.sent && ur::SendResult{result.send_status}.ok()) {
        const bool from_sample = input.status == device::ReadStatus::fresh;
        echo.sent(timed_link.last_setpoint_sequence(), timed_link.last_send_returned_ns(),
                  from_sample ? input.sample.produced_ns : 0);
        if (from_sample) {
          echo.cycle({teleop.robot_state().receive_time_ns, info.now_ns, read_ns, input.sample.produced_ns,
                      timed_link.last_send_returned_ns()});
        }
      }
      ur::RobotState newest;
      (void)timed_link.latest(newest);
      echo.state(newest);
    }
    result.record.cycle_time_s = runtime::ns_to_s(done_ns - read_ns);  // the work, not the sample wait
    statistics.add(result.record, result.state == SupervisorState::teleoperating);
    if (log) log->push(result.record);
    final_state.store(static_cast<std::uint8_t>(result.state), std::memory_order_relaxed);
    if (robot_timeout_ns > 0 && info.now_ns - timed_link.last_fresh_ns() > robot_timeout_ns) {
      teleop.stop();  // stopl, if the link still takes it
      robot_lost.store(true, std::memory_order_relaxed);
      finished.store(true, std::memory_order_release);
      return runtime::CycleControl::stop;
    }

    ++window_cycles;
    if (info.now_ns - window_start_ns >= runtime::kNanosecondsPerSecond) {
      window_rate = static_cast<double>(window_cycles) / runtime::ns_to_s(info.now_ns - window_start_ns);
      window_start_ns = info.now_ns;
      window_cycles = 0;
    }
    StatusSnapshot s;
    s.time_s = result.record.time_s;
    s.cycles = info.index + 1;
    s.rate_hz = window_rate;
    s.cycle_time_us = result.record.cycle_time_s * 1e6;
    s.position_error_mm = result.record.position_error_m * 1e3;
    s.rotation_error_rad = result.record.rotation_error_rad;
    s.engaged = result.state == SupervisorState::teleoperating;
    s.state = result.state;
    s.flags = result.record.mapping_flags;
    s.robot_mode = result.robot_mode;
    s.safety_mode = result.safety_mode;
    s.missed_deadlines = info.missed_before;
    const ur::RobotState& robot = teleop.robot_state();
    derivatives.update(robot.sequence, robot.controller_time_s, robot.tcp_twist);
    s.robot_sequence = robot.sequence;
    s.q_rad = robot.q;
    s.tcp_pose = robot.tcp_pose;
    s.tcp_twist = robot.tcp_twist;
    s.target_pose = result.record.raw_target_pose;
    s.filtered_target_pose = result.record.target_pose;
    s.contact_wrench = robot.tcp_force;
    if (config.force_loop != nullptr) {
      // The device's force, turned into the base frame like the device's motion is.
      const std::array<double, 3> f = config.force_loop->report().force_n;
      const math::Vec3 base = teleop.mapping().config().device_to_robot * math::Vec3(f[0], f[1], f[2]);
      s.has_feedback_force = true;
      s.feedback_force_n = {base.x(), base.y(), base.z()};
    }
    s.tcp_speed_mps = derivatives.speed_mps;
    s.tcp_acceleration_mps2 = derivatives.acceleration_mps2;
    s.tcp_jerk_mps3 = derivatives.jerk_mps3;
    s.implausible_reason = teleop.last_implausible_reason();
    status.publish(s);
    if (config.status_out != nullptr) config.status_out->publish(s);
    return runtime::CycleControl::keep_running;
  });

  // The calling thread only watches and reports, and passes a stop request or the end of the
  // duration on at once: at a low rate the control thread would notice only at its next cycle.
  while (thread.running()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (stop_requested.load(std::memory_order_relaxed) || runtime::steady_now_ns() >= end_ns) break;
    StatusSnapshot s;
    if (on_status && status.read(s) != 0) {
      s.missed_deadlines = thread.missed_deadlines();
      on_status(s);
    }
  }
  thread.stop();
  if (config.force_loop != nullptr) config.force_loop->shut_down();  // zero force from the next tick
  if (!finished.load(std::memory_order_acquire)) teleop.stop();      // the loop ended some other way

  RealtimeSessionResult result;
  statistics.set_missed_deadlines(thread.missed_deadlines(), thread.overruns());
  if (log) {
    log->close();
    statistics.set_telemetry_dropped(log->dropped());
    result.log_path = log->path();
  }
  result.summary = statistics.summary();
  result.final_state = static_cast<SupervisorState>(final_state.load());
  result.scheduling = runtime::to_string(thread.scheduling());
  if (const char* why = teleop.last_implausible_reason()) result.implausible_reason = why;
  result.robot_lost = robot_lost.load(std::memory_order_relaxed);
  result.synchronised = config.synchronise_to_robot;
  if (config.synchronise_to_robot) result.program = echo.figures();
  result.last_fresh_state_s = runtime::ns_to_s(timed_link.last_fresh_ns() - start_ns);
  return result;
}

}  // namespace urteleop::teleop
