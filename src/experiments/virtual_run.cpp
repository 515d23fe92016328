#include "urteleop/experiments/virtual_run.hpp"

#include "urteleop/kinematics/kinematics.hpp"
#include "urteleop/runtime/clock.hpp"
#include "urteleop/sim/server/in_process_link.hpp"

#include <cmath>
#include <stdexcept>

namespace urteleop::experiments {

namespace {

bool crossed(double at_s, double previous_s, double now_s) { return at_s >= 0.0 && previous_s < at_s && at_s <= now_s; }

// Between the cycle and the simulator: reports a corrupted TCP x while `corrupt` is set.
class CorruptingLink final : public ur::RobotLink {
 public:
  CorruptingLink(ur::RobotLink& inner, double tcp_x_m) : inner_(&inner), tcp_x_m_(tcp_x_m) {}
  bool latest(ur::RobotState& out) const noexcept override {
    const bool fresh = inner_->latest(out);
    if (corrupt) out.tcp_pose[0] = tcp_x_m_;
    return fresh;
  }
  ur::SendResult send(const ur::Command& command) noexcept override { return inner_->send(command); }
  ur::SendResult engage() noexcept override { return inner_->engage(); }
  bool corrupt{false};

 private:
  ur::RobotLink* inner_;
  double tcp_x_m_;
};

}  // namespace

VirtualRunResult run_virtual(const device::SampleSource& operator_source, const VirtualRunConfig& config) {
  if (!(config.teleop.period_s > 0.0) || !(config.duration_s > 0.0)) {
    throw std::invalid_argument("run_virtual: period and duration must be positive");
  }
  sim::SimController controller(config.robot);
  sim::InProcessLink link(controller, ur::profile_of(config.robot.series).realtime_layout, config.transport,
                          config.program);
  const kinematics::Kinematics kinematics(kinematics::model(config.robot.model), config.robot.tcp_offset);
  CorruptingLink corrupting(link, config.faults.corrupt_tcp_x_m);
  teleop::Teleoperator teleop = config.make_controller ? teleop::Teleoperator(corrupting, kinematics, config.teleop,
                                                                              config.make_controller(kinematics))
                                                       : teleop::Teleoperator(corrupting, kinematics, config.teleop);
  telemetry::RunStatistics statistics(config.teleop.period_s);

  // Integer nanoseconds, so that the controller's and the control loop's ticks meet exactly.
  const std::int64_t controller_period = runtime::s_to_ns(controller.cycle_period_s());
  const std::int64_t control_period = runtime::s_to_ns(config.teleop.period_s);
  const std::int64_t end = runtime::s_to_ns(config.duration_s);
  std::int64_t next_controller = 0;
  std::int64_t next_control = 0;

  // The device's sample stream, at its own timing.
  std::uint64_t sample_index = 0;
  double sample_time = 0.0;
  teleop::DeviceInput device;
  device.kind = operator_source.caps().kind;
  bool device_stalled = false;

  VirtualRunResult result;
  result.records.reserve(static_cast<std::size_t>(end / control_period + 2));
  bool was_protective = false;
  double previous_s = -1.0;

  while (next_control <= end) {
    if (next_controller <= next_control) {
      // The controller cycle first at equal times: the control cycle then sees its state.
      link.step();
      const bool protective = controller.state().protective_stopped;
      if (protective && !was_protective) ++result.protective_stops;
      was_protective = protective;
      next_controller += controller_period;
      continue;
    }
    const double now_s = runtime::ns_to_s(next_control);
    const VirtualFaults& f = config.faults;
    if (crossed(f.device_stall_at_s, previous_s, now_s)) device_stalled = true;
    if (crossed(f.device_resume_at_s, previous_s, now_s)) device_stalled = false;
    if (crossed(f.disconnect_at_s, previous_s, now_s)) link.set_connected(false);
    if (crossed(f.reconnect_at_s, previous_s, now_s)) link.set_connected(true);
    if (crossed(f.protective_stop_at_s, previous_s, now_s)) controller.model().trigger_protective_stop();
    if (crossed(f.unlock_at_s, previous_s, now_s)) controller.model().unlock_protective_stop();
    if (crossed(f.corrupt_state_at_s, previous_s, now_s)) corrupting.corrupt = true;
    if (crossed(f.corrupt_state_until_s, previous_s, now_s)) corrupting.corrupt = false;
    previous_s = now_s;

    if (!device_stalled) {
      while (sample_time <= now_s) {
        device.sample = operator_source.sample_at(sample_time, sample_index);
        device.sample.sequence = sample_index + 1;
        sample_time += operator_source.period_s(sample_index);
        ++sample_index;
      }
      device.status = device::ReadStatus::fresh;
    } else {
      device.status = device::ReadStatus::stale;
    }

    teleop::CycleResult cycle = teleop.cycle(now_s, device);
    statistics.add(cycle.record, cycle.state == teleop::SupervisorState::teleoperating);
    result.records.push_back(cycle.record);
    if (config.on_cycle) config.on_cycle(cycle);
    result.final_state = cycle.state;
    next_control += control_period;
  }
  teleop.stop();
  result.summary = statistics.summary();
  result.scripts_sent = link.scripts_sent();
  result.setpoints_sent = link.setpoints_sent();
  result.program_uploads = link.program_uploads();
  if (!result.records.empty()) {
    result.final_actual_pose = result.records.back().actual_pose;
    result.final_target_pose = result.records.back().target_pose;
  }
  return result;
}

}  // namespace urteleop::experiments
