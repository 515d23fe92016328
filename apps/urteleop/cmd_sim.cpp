// `urteleop sim`: the simulated UR controller as a server (dashboard, primary, secondary,
// realtime, RTDE), until SIGINT/SIGTERM or --duration. Configuration: docs/SIMULATOR_SERVER.md.

#include "args.hpp"
#include "command.hpp"

#include "urteleop/calibration/calibration.hpp"
#include "urteleop/kinematics/model.hpp"
#include "urteleop/sim/server/server.hpp"
#include "urteleop/sim/server/server_config.hpp"

#include <pthread.h>

#include <algorithm>
#include <array>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <memory>
#include <sstream>
#include <string>

namespace urteleop::app {
namespace {

struct SimOptions {
  std::string config_file{};
  std::string calibration_file{};
  std::string model{};
  std::string series{};
  std::string host{};
  std::array<int, sim::kServerPortCount> ports{};
  std::array<CLI::Option*, sim::kServerPortCount> port_options{};
  std::string initial_q{};
  double duration_s{0.0};
  double unlock_delay_s{0.0};
  double script_latency_s{0.0};
  double drop_probability{0.0};
  unsigned drop_every{0};
  double delay_probability{0.0};
  unsigned delay_every{0};
  double delay_s{0.0};
  std::uint64_t fault_seed{1};
  double disconnect_at_s{0.0};
  std::string disconnect_ports{};
  double protective_stop_at_s{0.0};
  bool realtime{false};
  CLI::App* app{nullptr};
};

// --realtime: the cycle thread's SCHED_FIFO priority (the I/O thread one below), as a session's
// control thread asks for with `realtime: true`.
constexpr int kSimFifoPriority = 80;

bool given(const SimOptions& o, const char* name) { return o.app->count(name) > 0; }

// The documented range of a time option, checked here so that the message names the flag
// (`--delay: must be in [0, 10] s, got 1e+308`) instead of meaning "no fault" after overflowing.
double seconds_in_range(const char* flag, double value, double max_s) {
  if (!(value >= 0.0 && value <= max_s)) {
    std::ostringstream message;
    message << flag << ": must be in [0, " << max_s << "] s, got " << value;
    throw UsageError(message.str());
  }
  return value;
}

std::uint32_t every_in_range(const char* flag, unsigned value) {
  if (value > sim::kMaxFaultEveryN) {
    throw UsageError(std::string(flag) + ": must be at most " + std::to_string(sim::kMaxFaultEveryN) + ", got " +
                     std::to_string(value));
  }
  return value;
}

// A calibration (urteleop identify) over the configuration; its command latency is what the
// server's script latency models, so the two add up.
void apply_sim_calibration(const std::string& file, sim::ServerConfig& config) {
  calibration::Calibration c;
  try {
    c = calibration::load_calibration(file);
  } catch (const std::exception& e) {
    throw UsageError(std::string("--calibration: ") + e.what());
  }
  calibration::apply(c, config.controller);
  config.faults.script_start_latency_s += config.controller.command_latency_s;
  config.controller.command_latency_s = 0.0;
}

sim::ServerConfig build_config(const SimOptions& o) {
  sim::ServerConfig config{};
  if (!o.config_file.empty()) {
    try {
      config = sim::load_server_config(o.config_file);
    } catch (const sim::ConfigError& e) {
      throw UsageError(std::string("--config: ") + e.what());
    }
  }
  if (given(o, "--model")) {
    const auto id = kinematics::parse_model(o.model);
    if (!id) throw UsageError("--model: unknown model '" + o.model + "' (ur3, ur5, ur10, ur3e, ur5e, ur10e, ur16e)");
    config.controller.model = *id;
    // An e-Series arm comes with an e-Series controller unless --series says otherwise.
    config.controller.series = ur::series_for(kinematics::model(*id).e_series);
  }
  if (given(o, "--series")) {
    config.controller.series = ur::parse_series(o.series).value_or(ur::ControllerSeries::cb3);
  }
  if (given(o, "--host")) {
    config.host = o.host;
    config.allow_non_loopback = true;  // the user named the address explicitly
    if (const std::string problem = sim::check_host(o.host, true, {}); !problem.empty()) {
      throw UsageError("--host: " + problem);
    }
  }
  for (std::uint8_t i = 0; i < sim::kServerPortCount; ++i) {
    if (o.port_options[i]->count() > 0) {
      config.ports[static_cast<sim::ServerPort>(i)] = static_cast<std::uint16_t>(o.ports[i]);
    }
  }
  if (given(o, "--initial-q")) {
    config.controller.initial_q_rad = parse_numbers<6>("--initial-q", o.initial_q);
    if (const std::string problem = sim::validate(config); problem.starts_with("initial_q: ")) {
      throw UsageError("--initial-q: " + problem.substr(11));
    }
  }
  if (given(o, "--unlock-delay")) {
    config.unlock_delay_s = seconds_in_range("--unlock-delay", o.unlock_delay_s, sim::kMaxUnlockDelay_s);
  }

  sim::FaultPlan& f = config.faults;
  if (given(o, "--script-latency")) {
    f.script_start_latency_s = seconds_in_range("--script-latency", o.script_latency_s, sim::kMaxScriptLatency_s);
  }
  if (given(o, "--drop-probability")) f.drop_state.probability = o.drop_probability;
  if (given(o, "--drop-every")) f.drop_state.every_n = every_in_range("--drop-every", o.drop_every);
  if (given(o, "--delay-probability")) f.delay_state.probability = o.delay_probability;
  if (given(o, "--delay-every")) f.delay_state.every_n = every_in_range("--delay-every", o.delay_every);
  if (given(o, "--delay")) f.delay_s = seconds_in_range("--delay", o.delay_s, sim::kMaxPacketDelay_s);
  if (given(o, "--fault-seed")) f.seed = o.fault_seed;
  if (given(o, "--disconnect-at")) {
    f.disconnect_at_s = seconds_in_range("--disconnect-at", o.disconnect_at_s, sim::kMaxFaultTime_s);
  }
  if (given(o, "--protective-stop-at")) {
    f.protective_stop_at_s = seconds_in_range("--protective-stop-at", o.protective_stop_at_s, sim::kMaxFaultTime_s);
  }
  if (given(o, "--disconnect-ports")) {
    std::uint8_t mask = 0;
    std::stringstream list{o.disconnect_ports};
    for (std::string name; std::getline(list, name, ',');) {
      const auto port = sim::parse_server_port(name);
      if (!port) {
        throw UsageError("--disconnect-ports: unknown port '" + name +
                         "' (dashboard, primary, secondary, realtime, rtde)");
      }
      mask = static_cast<std::uint8_t>(mask | sim::port_bit(*port));
    }
    f.disconnect_ports = mask;
  }
  if (!o.calibration_file.empty()) apply_sim_calibration(o.calibration_file, config);
  if (o.realtime) config.fifo_priority = kSimFifoPriority;
  if (const std::string problem = sim::validate(config); !problem.empty()) throw UsageError(problem);
  return config;
}

// What --realtime got, once the cycle thread asked (it does first thing): a refusal is said, the
// simulator runs on regardless.
void report_scheduling(const sim::SimServer& server, int priority) {
  sim::ServerStats stats = server.stats();
  for (int waited_ms = 0; stats.cycle_scheduling == runtime::Scheduling::not_started && waited_ms < 1000; ++waited_ms) {
    const timespec one_ms{0, 1'000'000};
    nanosleep(&one_ms, nullptr);
    stats = server.stats();
  }
  const auto said = [](int error) { return "refused (" + std::string(std::strerror(error)) + ")"; };
  const std::string cycle =
      stats.cycle_scheduling == runtime::Scheduling::fifo
          ? "SCHED_FIFO " + std::to_string(priority)
          : std::string(runtime::to_string(stats.cycle_scheduling)) +
                (stats.cycle_scheduling_error != 0 ? ": " + said(stats.cycle_scheduling_error) : "");
  const std::string io = stats.io_scheduling_error == 0 ? "SCHED_FIFO " + std::to_string(std::max(1, priority - 1))
                                                        : "SCHED_FIFO " + said(stats.io_scheduling_error);
  std::fprintf(stderr, "sim: realtime: cycle thread %s, I/O thread %s\n", cycle.c_str(), io.c_str());
}

int run_sim(const SimOptions& options) {
  const sim::ServerConfig config = build_config(options);

  // Block the stop signals in every thread (the server's threads inherit the mask) and take
  // them synchronously here.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  sim::SimServer server{config};
  server.start();
  for (std::uint8_t i = 0; i < sim::kServerPortCount; ++i) {
    const auto port = static_cast<sim::ServerPort>(i);
    std::printf("%s %s\n", sim::to_string(port), server.endpoint(port).c_str());
  }
  std::fflush(stdout);
  if (config.fifo_priority > 0) report_scheduling(server, config.fifo_priority);

  const timespec poll{0, 100'000'000};
  for (;;) {
    const int signal = sigtimedwait(&stop_signals, nullptr, &poll);
    if (signal == SIGINT || signal == SIGTERM) break;
    if (options.duration_s > 0.0 &&
        static_cast<double>(server.cycles()) * server.cycle_period_s() >= options.duration_s)
      break;
  }
  server.stop();
  const sim::ServerStats stats = server.stats();
  std::fprintf(stderr, "sim: stopped after %llu cycles (%llu overruns, at most %.1f ms behind), %llu scripts received\n",
               static_cast<unsigned long long>(stats.cycles), static_cast<unsigned long long>(stats.overruns),
               stats.longest_wake_delay_s * 1e3, static_cast<unsigned long long>(stats.scripts_received));
  return exit_ok;
}

Runner setup_sim(CLI::App& top) {
  auto o = std::make_shared<SimOptions>();
  CLI::App* sim = top.add_subcommand("sim", "Run the simulated UR controller as a server on 127.0.0.1");
  o->app = sim;
  sim->add_option("--config", o->config_file, "YAML configuration (keys: docs/SIMULATOR_SERVER.md)")
      ->check(CLI::ExistingFile);
  sim->add_option("--calibration", o->calibration_file,
                  "simulator calibration YAML from `urteleop identify` (keys: docs/CONFIG.md), over --config");
  sim->add_option("--model", o->model, "arm: ur3, ur5, ur10 (default), ur3e, ur5e, ur10e, ur16e");
  sim->add_option("--series", o->series, "controller: cb3 (8 ms cycle, default) or e (2 ms)")
      ->check(CLI::IsMember({"cb3", "e"}));
  sim->add_option("--host", o->host,
                  "address to listen on (default 127.0.0.1; a non-loopback address only when given here)");
  const std::array<const char*, sim::kServerPortCount> port_flags{"--dashboard-port", "--primary-port",
                                                                  "--secondary-port", "--realtime-port", "--rtde-port"};
  for (std::uint8_t i = 0; i < sim::kServerPortCount; ++i) {
    o->port_options[i] =
        sim->add_option(port_flags[i], o->ports[i], "port; 0 lets the system choose")->check(CLI::Range(0, 65535));
  }
  sim->add_flag("--realtime", o->realtime,
                "SCHED_FIFO for the cycle thread (priority 80) and the I/O thread (79), as a real controller's "
                "real-time kernel runs its loop; a refusal is reported, not an error");
  sim->add_option("--initial-q", o->initial_q, "initial joint angles Q1,...,Q6 (rad)");
  sim->add_option("--duration", o->duration_s, "stop after this many seconds of controller time")
      ->check(positive_number());
  sim->add_option("--unlock-delay", o->unlock_delay_s, "seconds before a protective stop can be unlocked (5; 0-3600)")
      ->check(non_negative_number());
  sim->add_option("--script-latency", o->script_latency_s, "fault: delay before a received script starts (s, 0-60)")
      ->check(non_negative_number());
  sim->add_option("--drop-probability", o->drop_probability, "fault: probability a cycle's state packets are dropped")
      ->check(CLI::Range(0.0, 1.0));
  sim->add_option("--drop-every", o->drop_every, "fault: drop the state packets of every N-th cycle");
  sim->add_option("--delay-probability", o->delay_probability, "fault: probability a cycle's state packets are delayed")
      ->check(CLI::Range(0.0, 1.0));
  sim->add_option("--delay-every", o->delay_every, "fault: delay the state packets of every N-th cycle");
  sim->add_option("--delay", o->delay_s, "fault: how long delayed packets are held (s, default 0.05; 0-10)")
      ->check(non_negative_number());
  sim->add_option("--fault-seed", o->fault_seed, "fault: seed of the drop/delay probabilities (1)");
  sim->add_option("--disconnect-at", o->disconnect_at_s, "fault: close client connections at this time (s, 0-1e6)")
      ->check(non_negative_number());
  sim->add_option("--disconnect-ports", o->disconnect_ports,
                  "fault: which ports --disconnect-at closes, e.g. realtime,rtde (default all)");
  sim->add_option("--protective-stop-at", o->protective_stop_at_s,
                  "fault: raise a protective stop at this time (s, 0-1e6)")
      ->check(non_negative_number());
  return [o]() { return run_sim(*o); };
}

const CommandRegistration kSimRegistration{40, setup_sim};

}  // namespace
}  // namespace urteleop::app
