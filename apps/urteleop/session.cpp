#include "session.hpp"

#include "command.hpp"

#include "urteleop/device/spec.hpp"
#include "urteleop/kinematics/kinematics.hpp"
#include "urteleop/runtime/realtime.hpp"
#include "urteleop/sim/server/server.hpp"
#include "urteleop/ur/robot_client.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace urteleop::app {

namespace {

std::string fixed(double v, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
  return buffer;
}

const char* robot_mode_name(ur::RobotMode m) {
  switch (m) {
    case ur::RobotMode::running:
      return "RUNNING";
    case ur::RobotMode::idle:
      return "IDLE";
    case ur::RobotMode::power_off:
      return "POWER_OFF";
    case ur::RobotMode::power_on:
      return "POWER_ON";
    case ur::RobotMode::disconnected:
      return "DISCONNECTED";
    default:
      return "OTHER";
  }
}

const char* safety_mode_name(ur::SafetyMode m) {
  switch (m) {
    case ur::SafetyMode::normal:
      return "NORMAL";
    case ur::SafetyMode::reduced:
      return "REDUCED";
    case ur::SafetyMode::protective_stop:
      return "PROTECTIVE_STOP";
    case ur::SafetyMode::safeguard_stop:
      return "SAFEGUARD_STOP";
    default:
      return "STOP/FAULT";
  }
}

// Real-time priorities when asked: the control cycle above the threads that feed it.
constexpr int kControlFifoPriority = 80;
constexpr int kIoFifoPriority = 79;

std::string refused(int error) { return "refused (" + std::string(std::strerror(error)) + ")"; }

std::string grant_text(runtime::IoThread kind) {
  const runtime::IoThreadGrant g = runtime::io_thread_grant(kind);
  if (!g.started || g.priority == 0) return "not ours (an SDK's thread, or none)";
  return g.error == 0 ? "SCHED_FIFO " + std::to_string(g.priority) : refused(g.error);
}

}  // namespace

SessionReport run_session(const SessionSetup& setup, const SessionOutput& output,
                          const std::atomic<bool>& stop_requested) {
  const teleop::SessionConfig& config = setup.session;
  const kinematics::RobotModel& model = kinematics::model(config.model);
  const ur::SeriesProfile& series = ur::profile_of(config.series);
  const math::Pose tcp_offset = math::from_ur_pose(config.tcp_offset);
  SessionReport report;
  report.controller = std::string(teleop::to_string(config.teleop.controller));
  report.device = config.device;
  report.transport = teleop::session_transport(config);
  const bool program = report.transport == ur::Transport::program;

  // The device first: a bad spec is the user's to fix (exit 2), before anything starts. The
  // force loop is declared before it, so the device (and its thread) goes first.
  std::unique_ptr<device::ForceLoop> force_loop;
  std::unique_ptr<device::InputDevice> device;
  try {
    device = device::make_device(config.device);
  } catch (const device::SpecError& e) {
    throw UsageError(std::string("device: ") + e.what());
  }

  // The embedded simulator: every port ephemeral on loopback.
  std::unique_ptr<sim::SimServer> server;
  ur::RobotClientConfig client_config;
  client_config.host = config.robot.host;
  client_config.script_port = config.robot.script_port;
  client_config.realtime_port = config.robot.realtime_port;
  client_config.rtde_port = config.robot.rtde_port;
  client_config.state_interface = config.robot.state_interface;
  client_config.controller_period_s = series.cycle_s;
  client_config.rtde_frequency_hz = series.rtde_frequency_hz;
  if (program) {
    // Set-points go to RTDE input registers; the state comes on the same connection, at the
    // controller's own rate (each package is one cycle of the program).
    client_config.transport = ur::Transport::program;
    client_config.program = config.robot.program;
    client_config.state_interface = ur::StateInterface::rtde;
    client_config.rtde_frequency_hz = 1.0 / series.cycle_s;
  }
  if (setup.sim.use_sim) {
    sim::ServerConfig sc;
    sc.host = "127.0.0.1";
    sc.ports = {0, 0, 0, 0, 0};
    sc.controller.model = config.model;
    sc.controller.series = config.series;
    sc.controller.tcp_offset = tcp_offset;
    if (setup.sim.initial_q) sc.controller.initial_q_rad = *setup.sim.initial_q;
    sc.controller.contact = setup.sim.contact;
    // A controller runs its cycle in real time; with `realtime: true` the embedded one does too
    // (as `urteleop sim --realtime`), so that a loaded machine delays the robot no more than us.
    if (config.realtime) sc.fifo_priority = kControlFifoPriority;
    server = std::make_unique<sim::SimServer>(sc);
    server->start();
    client_config.host = "127.0.0.1";
    // The program is uploaded on the primary port, where the controller reports its errors.
    client_config.script_port = server->port(program ? sim::ServerPort::primary : sim::ServerPort::secondary);
    client_config.realtime_port = server->port(sim::ServerPort::realtime);
    client_config.rtde_port = server->port(sim::ServerPort::rtde);
    report.robot = "simulator (" + std::string(model.name) + ", " + std::string(series.name) + ") at " +
                   server->endpoint(sim::ServerPort::realtime);
  } else {
    report.robot = std::string(model.name) + " at " + config.robot.host;
  }

  if (config.realtime) {
    // Before the threads start: they ask for the priority first thing.
    report.realtime.asked = true;
    const int locked = runtime::lock_all_memory();
    report.realtime.memory = locked == 0 ? "locked" : refused(locked);
    runtime::set_io_thread_priority(config.fifo_priority > 0 ? std::max(1, config.fifo_priority - 1) : kIoFifoPriority);
  }
  ur::RobotClient client(client_config);
  client.start();
  if (!output.quiet) std::fprintf(stderr, "connecting to %s ...\n", report.robot.c_str());
  // Waited for in short steps, so that Ctrl-C while connecting is not kept waiting 5 s.
  bool have_state = false;
  for (int waited_ms = 0; !have_state && waited_ms < 5000 && !stop_requested.load(); waited_ms += 50) {
    have_state = client.wait_for_state(std::chrono::milliseconds(50));
  }
  if (!have_state && stop_requested.load()) {
    client.stop();
    if (server) server->stop();
    return report;  // stopped before anything moved: no cycles, nothing to stop
  }
  if (!have_state) {
    const ur::RobotClientStatus st = client.status();
    const std::uint16_t state_port = client_config.state_interface == ur::StateInterface::rtde
                                         ? client_config.rtde_port
                                         : client_config.realtime_port;
    throw std::runtime_error("no robot state from " + client_config.host + ":" + std::to_string(state_port) +
                             " within 5 s" +
                             (st.last_error_text().empty() ? "" : ": " + std::string(st.last_error_text())));
  }

  device->start();

  const kinematics::Kinematics kin(model, tcp_offset);
  teleop::RealtimeSessionConfig rc;
  rc.teleop = config.teleop;
  rc.duration_s = config.duration_s;
  rc.log_path = config.log_path;
  rc.fifo_priority = config.fifo_priority > 0 ? config.fifo_priority : config.realtime ? kControlFifoPriority : 0;
  rc.robot_timeout_s = config.robot.state_timeout_s;
  if (config.force_feedback && device->caps().force_output) {
    force_loop = std::make_unique<device::ForceLoop>(config.force, config.teleop.mapping.clutch_buttons);
    if (device->set_force_loop(force_loop.get())) rc.force_loop = force_loop.get();
  } else if (config.force_feedback && !output.quiet) {
    std::fprintf(stderr, "force feedback: %s has no force output; running without it\n", config.device.c_str());
  }

  // The live view reads the control thread's snapshots on its own thread (it never waits on it).
  runtime::LatestBox<teleop::StatusSnapshot> view_box;
  std::unique_ptr<view::ViewServer> view_server;
  if (output.view) {
    rc.status_out = &view_box;
    view_server = start_snapshot_view(*output.view,
                                      live_hello(config, kin, output.command + ", " + report.robot,
                                                 setup.sim.use_sim ? setup.sim.contact : sim::ContactEnvironment{}),
                                      view_box);
    announce_view(output.command.c_str(), *view_server);
  }
  if (program) {
    // One control cycle per state package: the controller's period, on the controller's clock.
    rc.teleop.period_s = series.cycle_s;
    rc.synchronise_to_robot = true;
    rc.sample_wait_s = config.sample_wait_s;
  }

  const bool live = output.live_status && !output.quiet && ::isatty(STDERR_FILENO) != 0;
  if (!output.quiet) {
    std::fprintf(stderr, "teleoperating: %s controller at %.0f Hz over %s, device %s%s\n", report.controller.c_str(),
                 1.0 / rc.teleop.period_s,
                 program ? "the program transport (synchronised to the controller)" : "the script transport",
                 config.device.c_str(),
                 config.duration_s > 0 ? (", for " + fixed(config.duration_s, 0) + " s").c_str() : " (Ctrl-C stops)");
  }
  const auto on_status = [&](const teleop::StatusSnapshot& s) {
    if (!live) return;
    // What holds the motion back, so that a slowed or stopped arm is never a mystery.
    char held[160] = "";
    if (teleop::describe_flags(s.flags, held, sizeof held) == 0) std::snprintf(held, sizeof held, "-");
    std::fprintf(
        stderr,
        "\r%6.1f s  %5.1f Hz  cycle %6.1f us  error %7.3f mm %6.4f rad  %-3s  %-17s robot %s / %s  limits %-24s",
        s.time_s, s.rate_hz, s.cycle_time_us, s.position_error_mm, s.rotation_error_rad, s.engaged ? "ON" : "off",
        std::string(teleop::to_string(s.state)).c_str(), robot_mode_name(s.robot_mode), safety_mode_name(s.safety_mode),
        held);
    std::fflush(stderr);
  };
  ur::RobotState first_state;
  (void)client.latest(first_state);
  report.result = teleop::run_realtime(*device, client, kin, rc, stop_requested, on_status);
  view_server.reset();
  ur::RobotState last_state;
  if (client.latest(last_state) && first_state.sequence != 0) {
    report.robot_cycles = static_cast<std::uint64_t>(
        std::llround((last_state.controller_time_s - first_state.controller_time_s) / series.cycle_s));
  }
  if (live) std::fprintf(stderr, "\n");
  if (report.result.robot_lost) {
    // Said at once, before anything is shut down: the one line an operator must not miss.
    const ur::RobotClientStatus st = client.status();
    const std::uint16_t state_port = client_config.state_interface == ur::StateInterface::rtde
                                         ? client_config.rtde_port
                                         : client_config.realtime_port;
    const std::string why = st.connection == ur::ConnectionState::connected
                                ? "no state for " + fixed(config.robot.state_timeout_s, 2) + " s"
                                : "connection closed";
    report.robot_lost = "lost the robot at " + client_config.host + ":" + std::to_string(state_port) + ": " + why +
                        " after " + fixed(report.result.last_fresh_state_s, 1) + " s" +
                        (st.last_error_text().empty() ? "" : " (" + std::string(st.last_error_text()) + ")");
    std::fprintf(stderr, "%s: %s\n", output.command.c_str(), report.robot_lost.c_str());
    std::fflush(stderr);
  }
  if (config.realtime) {
    report.realtime.device = grant_text(runtime::IoThread::device);
    report.realtime.robot_io = grant_text(runtime::IoThread::robot_io);
    runtime::set_io_thread_priority(0);
  }
  device->stop();
  client.stop();
  if (server) server->stop();
  return report;
}

namespace {

// Cycles in which each limit, guard or check held the motion back, by its short name.
std::vector<std::pair<std::string, std::uint64_t>> limited_list(const telemetry::RunSummary& s) {
  std::vector<std::pair<std::string, std::uint64_t>> list;
  for (std::size_t bit = 0; bit < s.flag_cycles.size(); ++bit) {
    if (s.flag_cycles[bit] == 0) continue;
    char name[64];
    if (teleop::describe_flags(std::uint32_t{1} << bit, name, sizeof name) == 0) continue;
    list.emplace_back(name, s.flag_cycles[bit]);
  }
  return list;
}

nlohmann::json limited_cycles(const telemetry::RunSummary& s) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, cycles] : limited_list(s)) j[name] = cycles;
  return j;
}

}  // namespace

bool never_engaged(const SessionReport& report) {
  const telemetry::RunSummary& s = report.result.summary;
  return s.cycles > 0 && s.engaged_cycles == 0;
}

std::string stopped_early(const SessionReport& report) {
  using teleop::SupervisorState;
  if (!report.robot_lost.empty()) return report.robot_lost;
  const SupervisorState state = report.result.final_state;
  const bool latched = state == SupervisorState::device_stale || state == SupervisorState::robot_stale ||
                       state == SupervisorState::robot_not_ready || state == SupervisorState::invalid_input;
  if (!latched || never_engaged(report)) return {};
  return std::string(teleop::to_string(state)) + " after " + fixed(report.result.summary.last_engaged_s, 2) +
         " s engaged";
}

int session_exit_status(const SessionReport& report) {
  return report.robot_lost.empty() && !never_engaged(report) ? exit_ok : exit_failure;
}

nlohmann::json summary_json(const SessionReport& report) {
  const telemetry::RunSummary& s = report.result.summary;
  const auto us = [](double seconds) { return seconds * 1e6; };
  nlohmann::json j;
  j["controller"] = report.controller;
  j["device"] = report.device;
  j["robot"] = report.robot;
  j["cycles"] = s.cycles;
  j["duration_s"] = s.duration_s;
  j["rate_hz"] = s.rate_hz;
  j["missed_deadlines"] = s.missed_deadlines;
  j["overruns"] = s.overruns;
  j["period_jitter_us"] = {
      {"p50", us(s.period_jitter.p50_s)}, {"p99", us(s.period_jitter.p99_s)}, {"max", us(s.period_jitter.max_s)}};
  j["cycle_time_us"] = {
      {"p50", us(s.cycle_time.p50_s)}, {"p99", us(s.cycle_time.p99_s)}, {"max", us(s.cycle_time.max_s)}};
  j["sample_to_send_latency_us"] = {
      {"p50", us(s.sample_to_send.p50_s)}, {"p99", us(s.sample_to_send.p99_s)}, {"max", us(s.sample_to_send.max_s)}};
  j["final_error_mm"] = s.final_error_mm;
  j["rms_error_mm"] = s.rms_error_mm;
  j["max_error_mm"] = s.max_error_mm;
  j["final_error_rad"] = s.final_error_rad;
  j["rms_error_rad"] = s.rms_error_rad;
  j["max_error_rad"] = s.max_error_rad;
  j["raw_final_error_mm"] = s.raw_final_error_mm;
  j["raw_rms_error_mm"] = s.raw_rms_error_mm;
  j["raw_max_error_mm"] = s.raw_max_error_mm;
  j["raw_final_error_rad"] = s.raw_final_error_rad;
  j["raw_rms_error_rad"] = s.raw_rms_error_rad;
  j["raw_max_error_rad"] = s.raw_max_error_rad;
  j["peak_tcp_speed_mps"] = s.peak_tcp_speed_mps;
  j["peak_tcp_acceleration_mps2"] = s.peak_tcp_acceleration_mps2;
  j["peak_jerk_mps3"] = s.peak_tcp_jerk_mps3;
  j["engaged_cycles"] = s.engaged_cycles;
  j["never_engaged"] = never_engaged(report);
  if (const std::string why = stopped_early(report); !why.empty()) j["stopped_early"] = why;
  j["commands_sent"] = s.commands_sent;
  j["corrections"] = s.corrections;
  j["send_failures"] = s.send_failures;
  j["telemetry_dropped"] = s.telemetry_dropped;
  j["final_state"] = std::string(teleop::to_string(report.result.final_state));
  j["limited_cycles"] = limited_cycles(s);
  j["device_gaps"] = {{"count", s.device_gaps}, {"longest_s", s.longest_device_gap_s}};
  j["robot_gaps"] = {{"count", s.robot_gaps}, {"longest_s", s.longest_robot_gap_s}};
  if (!report.result.implausible_reason.empty()) j["implausible_state"] = report.result.implausible_reason;
  j["scheduling"] = report.result.scheduling;
  j["transport"] = std::string(ur::to_string(report.transport));
  j["robot_cycles"] = report.robot_cycles;
  // The program's echo: only the program transport has one (null for scripts).
  const teleop::SetpointEchoFigures& p = report.result.program;
  const auto timing = [&](const runtime::TimingSummary& t) -> nlohmann::json {
    if (t.count == 0) return nullptr;
    return {{"p50", us(t.p50_s)}, {"p99", us(t.p99_s)}, {"max", us(t.max_s)}};
  };
  if (report.result.synchronised) {
    j["program_cycles"] = p.robot_cycles;
    j["robot_cycles_without_setpoint"] = p.robot_cycles_without_setpoint;
    const teleop::MissedSetpointCauses& c = p.without_setpoint_causes;
    j["without_setpoint_causes"] = {{"state_late", c.state_late},
                                    {"answer_not_taken", c.answer_not_taken},
                                    {"answer_late", c.answer_late}};
    j["setpoint_age_us"] = timing(p.setpoint_age);
    j["device_to_robot_latency_us"] = timing(p.device_to_robot);
    j["device_to_robot_breakdown_us"] = {{"state_to_cycle", timing(p.state_to_cycle)},
                                         {"sample_wait", timing(p.sample_wait)},
                                         {"sample_age", timing(p.sample_age)},
                                         {"read_to_send", timing(p.read_to_send)},
                                         {"sample_age_at_state", timing(p.sample_at_state)},
                                         {"state_lateness", timing(p.state_lateness)}};
  } else {
    j["program_cycles"] = nullptr;
    j["robot_cycles_without_setpoint"] = nullptr;
    j["without_setpoint_causes"] = nullptr;
    j["setpoint_age_us"] = nullptr;
    j["device_to_robot_latency_us"] = nullptr;
    j["device_to_robot_breakdown_us"] = nullptr;
  }
  if (report.realtime.asked) {
    j["realtime"] = {{"control", report.result.scheduling},
                     {"device", report.realtime.device},
                     {"robot_io", report.realtime.robot_io},
                     {"memory", report.realtime.memory}};
  }
  if (!report.robot_lost.empty()) j["robot_lost"] = report.robot_lost;
  if (!report.result.log_path.empty()) j["log"] = report.result.log_path;
  return j;
}

namespace {

// Label, then one column per report.
std::string table(const std::vector<const SessionReport*>& reports) {
  std::ostringstream out;
  const auto row = [&](const char* label, auto cell) {
    char head[48];
    std::snprintf(head, sizeof head, "  %-28s", label);
    out << head;
    for (const SessionReport* r : reports) {
      char col[40];
      std::snprintf(col, sizeof col, " %-24s", cell(*r).c_str());
      out << col;
    }
    out << "\n";
  };
  const auto sum = [](const SessionReport& r) -> const telemetry::RunSummary& { return r.result.summary; };
  row("controller", [](const SessionReport& r) { return r.controller; });
  row("transport", [](const SessionReport& r) { return std::string(ur::to_string(r.transport)); });
  row("cycles",
      [&](const SessionReport& r) { return std::to_string(sum(r).cycles) + " (" + fixed(sum(r).rate_hz, 1) + " Hz)"; });
  row("engaged", [&](const SessionReport& r) {
    const double share = sum(r).cycles > 0
                             ? 100.0 * static_cast<double>(sum(r).engaged_cycles) / static_cast<double>(sum(r).cycles)
                             : 0.0;
    return std::to_string(sum(r).engaged_cycles) + " cycles (" + fixed(share, 0) + " %)";
  });
  row("ran to the end", [](const SessionReport& r) {
    if (never_engaged(r)) return std::string("never engaged");
    const std::string why = stopped_early(r);
    return why.empty() ? std::string("yes") : "NO: " + std::string(teleop::to_string(r.result.final_state));
  });
  row("scheduling", [](const SessionReport& r) { return r.result.scheduling; });
  row("missed deadlines", [&](const SessionReport& r) { return std::to_string(sum(r).missed_deadlines); });
  row("cycles without set-point", [](const SessionReport& r) {
    const teleop::SetpointEchoFigures& p = r.result.program;
    return r.result.synchronised
               ? std::to_string(p.robot_cycles_without_setpoint) + " of " + std::to_string(p.robot_cycles)
               : std::string("-");
  });
  row("  of those: late state", [](const SessionReport& r) {
    return r.result.synchronised ? std::to_string(r.result.program.without_setpoint_causes.state_late)
                                 : std::string("-");
  });
  row("  answered in time", [](const SessionReport& r) {
    return r.result.synchronised ? std::to_string(r.result.program.without_setpoint_causes.answer_not_taken)
                                 : std::string("-");
  });
  row("  answered late (client)", [](const SessionReport& r) {
    return r.result.synchronised ? std::to_string(r.result.program.without_setpoint_causes.answer_late)
                                 : std::string("-");
  });
  row("period jitter p50/p99", [&](const SessionReport& r) {
    return fixed(sum(r).period_jitter.p50_s * 1e6, 0) + " / " + fixed(sum(r).period_jitter.p99_s * 1e6, 0) + " us";
  });
  row("period jitter max", [&](const SessionReport& r) { return fixed(sum(r).period_jitter.max_s * 1e6, 0) + " us"; });
  row("sample-to-send p50/p99", [&](const SessionReport& r) {
    return fixed(sum(r).sample_to_send.p50_s * 1e6, 0) + " / " + fixed(sum(r).sample_to_send.p99_s * 1e6, 0) + " us";
  });
  row("sample-to-send max",
      [&](const SessionReport& r) { return fixed(sum(r).sample_to_send.max_s * 1e6, 0) + " us"; });
  row("tracking error final", [&](const SessionReport& r) {
    return fixed(sum(r).final_error_mm, 3) + " mm " + fixed(sum(r).final_error_rad, 4) + " rad";
  });
  row("tracking error rms", [&](const SessionReport& r) {
    return fixed(sum(r).rms_error_mm, 3) + " mm " + fixed(sum(r).rms_error_rad, 4) + " rad";
  });
  row("tracking error max", [&](const SessionReport& r) {
    return fixed(sum(r).max_error_mm, 3) + " mm " + fixed(sum(r).max_error_rad, 4) + " rad";
  });
  row("error vs raw target rms", [&](const SessionReport& r) {
    return fixed(sum(r).raw_rms_error_mm, 3) + " mm " + fixed(sum(r).raw_rms_error_rad, 4) + " rad";
  });
  row("error vs raw target final", [&](const SessionReport& r) {
    return fixed(sum(r).raw_final_error_mm, 3) + " mm " + fixed(sum(r).raw_final_error_rad, 4) + " rad";
  });
  row("peak TCP speed", [&](const SessionReport& r) { return fixed(sum(r).peak_tcp_speed_mps, 3) + " m/s"; });
  row("peak TCP acceleration",
      [&](const SessionReport& r) { return fixed(sum(r).peak_tcp_acceleration_mps2, 2) + " m/s^2"; });
  row("peak TCP jerk", [&](const SessionReport& r) { return fixed(sum(r).peak_tcp_jerk_mps3, 1) + " m/s^3"; });
  row("device gaps (longest)", [&](const SessionReport& r) {
    return std::to_string(sum(r).device_gaps) + " (" + fixed(sum(r).longest_device_gap_s * 1e3, 1) + " ms)";
  });
  row("robot state gaps (longest)", [&](const SessionReport& r) {
    return std::to_string(sum(r).robot_gaps) + " (" + fixed(sum(r).longest_robot_gap_s * 1e3, 1) + " ms)";
  });
  row("corrections (movel)", [&](const SessionReport& r) { return std::to_string(sum(r).corrections); });
  row("final state", [](const SessionReport& r) { return std::string(teleop::to_string(r.result.final_state)); });
  // One row per limit that acted in any of the runs: "joint-speed   312 cycles".
  std::vector<std::string> names;
  for (const SessionReport* r : reports) {
    for (const auto& entry : limited_list(sum(*r))) {
      if (std::find(names.begin(), names.end(), entry.first) == names.end()) names.push_back(entry.first);
    }
  }
  for (const std::string& name : names) {
    const std::string label = "limited: " + name;
    row(label.c_str(), [&](const SessionReport& r) {
      for (const auto& entry : limited_list(sum(r))) {
        if (entry.first == name) return std::to_string(entry.second) + " cycles";
      }
      return std::string("0 cycles");
    });
  }
  for (const SessionReport* r : reports) {
    if (r->realtime.asked) {
      out << "  realtime (" << r->controller << "): control " << r->result.scheduling << ", device "
          << r->realtime.device << ", robot I/O " << r->realtime.robot_io << ", memory " << r->realtime.memory << "\n";
    }
  }
  for (const SessionReport* r : reports) {
    if (never_engaged(*r)) {
      out << "  the operator never engaged (" << r->controller
          << "): no cycle teleoperated, nothing moved; a clutch that was never pressed? (a scripted device holds it "
             "with clutch=always or clutch=A-B)\n";
    } else if (const std::string why = stopped_early(*r); !why.empty()) {
      out << "  stopped early (" << r->controller << "): " << why << "\n";
    }
  }
  for (const SessionReport* r : reports) {
    if (!r->result.implausible_reason.empty()) {
      out << "  implausible robot state (" << r->controller << "): " << r->result.implausible_reason << "\n";
    }
  }
  return out.str();
}

}  // namespace

std::string summary_text(const SessionReport& report) {
  std::string text = "summary: " + report.robot + ", device " + report.device + "\n" + table({&report});
  if (!report.result.log_path.empty()) text += "  telemetry CSV: " + report.result.log_path + "\n";
  return text;
}

std::string compare_text(const SessionReport& a, const SessionReport& b) {
  return "comparison on the same operator motion (" + a.device + "):\n" + table({&a, &b});
}

}  // namespace urteleop::app
