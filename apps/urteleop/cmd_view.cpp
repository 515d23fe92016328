// `urteleop view --robot HOST`: the live 3D view of a robot's state, read-only (no script
// connection: nothing is ever sent to the arm). `urteleop view --replay LOG.csv`: a telemetry
// log played back in the same page, with a time slider. docs/VIEW.md.

#include "args.hpp"
#include "command.hpp"
#include "view_wiring.hpp"

#include "urteleop/kinematics/kinematics.hpp"
#include "urteleop/runtime/clock.hpp"
#include "urteleop/sim/model/controller_model.hpp"
#include "urteleop/telemetry/tcp_derivatives.hpp"
#include "urteleop/ur/robot_client.hpp"
#include "urteleop/view/replay.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <thread>

namespace urteleop::app {
namespace {

struct ViewCommandOptions {
  std::string robot{};
  std::string replay{};
  std::string model{"ur10"};
  std::string interface { "realtime" };
  int port{0};
  double duration_s{0.0};
  double speed{1.0};
  ViewCliOptions view{};
};

bool view_should_stop(const std::atomic<bool>& stop, std::int64_t end_ns) {
  return stop.load() || (end_ns > 0 && runtime::steady_now_ns() >= end_ns);
}

int view_robot(const ViewCommandOptions& o, const view::ServerConfig& server_config,
               const kinematics::Kinematics& kin) {
  ur::RobotClientConfig config;
  config.host = o.robot;
  config.connect_script = false;  // read-only
  config.state_interface = o.interface == "rtde" ? ur::StateInterface::rtde : ur::StateInterface::realtime;
  if (o.port > 0) {
    (config.state_interface == ur::StateInterface::rtde ? config.rtde_port : config.realtime_port) =
        static_cast<std::uint16_t>(o.port);
  }
  ur::RobotClient client(config);
  client.start();
  runtime::LatestBox<teleop::StatusSnapshot> box;
  view::HelloInfo hello;
  hello.mode = view::ViewMode::robot;
  hello.kinematics = &kin;
  hello.source = "robot " + o.robot;
  view::FrameExtras extras;
  extras.has_target = false;
  auto server = start_snapshot_view(server_config, hello, box, extras);
  announce_view("view", *server);

  const std::atomic<bool>& stop = install_stop_signals();
  const std::int64_t start_ns = runtime::steady_now_ns();
  const std::int64_t end_ns = o.duration_s > 0 ? start_ns + runtime::s_to_ns(o.duration_s) : 0;
  telemetry::TcpDerivatives derivatives;
  std::int64_t last_fresh_ns = start_ns;
  ur::RobotState state;
  // Polled at 500 Hz (the e-Series rate): the box always holds the newest state.
  while (!view_should_stop(stop, end_ns)) {
    const std::int64_t now_ns = runtime::steady_now_ns();
    const bool fresh = client.latest(state);
    if (fresh) last_fresh_ns = now_ns;
    teleop::StatusSnapshot s = view::snapshot_of_robot(state, runtime::ns_to_s(now_ns - start_ns));
    derivatives.update(state.sequence, state.controller_time_s, state.tcp_twist);
    s.tcp_acceleration_mps2 = derivatives.acceleration_mps2;
    s.tcp_jerk_mps3 = derivatives.jerk_mps3;
    if (state.sequence != 0 && now_ns - last_fresh_ns > runtime::s_to_ns(0.5)) {
      s.state = teleop::SupervisorState::robot_stale;
    }
    box.publish(s);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  server->stop();
  client.stop();
  return exit_ok;
}

int view_replay(const ViewCommandOptions& o, const view::ServerConfig& server_config,
                const kinematics::Kinematics& kin) {
  view::ReplayLog log;
  try {
    log = view::load_replay(o.replay, kin, sim::SimControllerConfig{}.initial_q_rad);
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());  // a bad file is the user's to fix
  }
  if (log.unreachable_rows > 0) {
    std::fprintf(stderr,
                 "view: %zu of %zu rows have a TCP pose that %s cannot reach; their joints repeat the row before\n",
                 log.unreachable_rows, log.rows.size(), std::string(kin.model().name).c_str());
  }
  view::HelloInfo hello;
  hello.mode = view::ViewMode::replay;
  hello.kinematics = &kin;
  hello.source = "replay " + o.replay;
  hello.replay_duration_s = log.duration_s;

  // The replay clock lives on the server's thread (frame and message both run there).
  struct Clock {
    bool playing{true};
    double at_s{0.0};  // replay time when `since_ns` was taken
    std::int64_t since_ns{0};
    std::size_t last_row{SIZE_MAX};
    bool last_playing{false};
  };
  auto clock = std::make_shared<Clock>();
  clock->since_ns = runtime::steady_now_ns();
  const double speed = o.speed;
  const auto now_s = [clock, speed] {
    if (!clock->playing) return clock->at_s;
    return clock->at_s + speed * runtime::ns_to_s(runtime::steady_now_ns() - clock->since_ns);
  };
  view::FrameSource source;
  const std::string hello_text = view::hello_json(hello);
  source.hello = [hello_text, clock] {
    clock->last_row = SIZE_MAX;  // a new page gets the current frame at once
    return hello_text;
  };
  auto shared_log = std::make_shared<view::ReplayLog>(std::move(log));
  source.frame = [shared_log, clock, now_s](std::string& out) {
    double t = now_s();
    if (t >= shared_log->duration_s && clock->playing) {  // the end: hold the last row
      clock->playing = false;
      clock->at_s = t = shared_log->duration_s;
    }
    const std::size_t row = view::row_at(*shared_log, t);
    if (row == clock->last_row && clock->playing == clock->last_playing) return false;
    clock->last_row = row;
    clock->last_playing = clock->playing;
    view::FrameExtras extras;
    extras.has_wrench = false;  // a telemetry log records no wrench
    extras.replay_playing = clock->playing;
    view::frame_json(shared_log->rows[row], extras, out);
    return true;
  };
  source.message = [clock, now_s, shared_log](std::string_view text) {
    // {"cmd":"play"}, {"cmd":"pause"}, {"cmd":"seek","t":S}; anything else is ignored.
    const nlohmann::json m = nlohmann::json::parse(text, nullptr, false);
    if (!m.is_object() || !m.contains("cmd") || !m["cmd"].is_string()) return;
    const std::string cmd = m["cmd"];
    const double t = now_s();
    if (cmd == "pause") {
      clock->playing = false;
      clock->at_s = t;
    } else if (cmd == "play") {
      clock->at_s = t >= shared_log->duration_s ? 0.0 : t;
      clock->since_ns = runtime::steady_now_ns();
      clock->playing = true;
    } else if (cmd == "seek" && m.contains("t") && m["t"].is_number()) {
      const double to = m["t"];
      clock->at_s = std::isfinite(to) ? std::clamp(to, 0.0, shared_log->duration_s) : 0.0;
      clock->since_ns = runtime::steady_now_ns();
    }
  };
  view::ViewServer server(server_config, std::move(source));
  server.start();
  announce_view("view", server);
  const std::atomic<bool>& stop = install_stop_signals();
  const std::int64_t end_ns = o.duration_s > 0 ? runtime::steady_now_ns() + runtime::s_to_ns(o.duration_s) : 0;
  while (!view_should_stop(stop, end_ns)) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  server.stop();
  return exit_ok;
}

Runner setup_view(CLI::App& top) {
  auto o = std::make_shared<ViewCommandOptions>();
  CLI::App* cmd = top.add_subcommand(
      "view", "a live 3D view in the browser of a robot (read-only) or of a telemetry log (--replay)");
  auto* robot = cmd->add_option("--robot", o->robot, "controller host to watch (read-only: nothing is sent)");
  auto* replay = cmd->add_option("--replay", o->replay, "a telemetry log written by --log (columns: docs/TELEMETRY.md)")
                     ->check(CLI::ExistingFile);
  robot->excludes(replay);
  cmd->add_option("--model", o->model, "the arm's model, for the drawing (default ur10)");
  cmd->add_option("--interface", o->interface, "with --robot: realtime (default, 30003) or rtde (30004)")
      ->check(CLI::IsMember({"realtime", "rtde"}));
  cmd->add_option("--port", o->port, "with --robot: port of that interface (default: its standard port)")
      ->check(CLI::Range(1, 65535));
  cmd->add_option("--speed", o->speed, "with --replay: playback speed (default 1)")->check(positive_number());
  cmd->add_option("--duration", o->duration_s, "seconds to serve, then exit (default 0: until Ctrl-C)")
      ->check(CLI::Range(0.0, 1e6));
  add_view_options(*cmd, o->view, true);
  return [o]() {
    if (o->robot.empty() && o->replay.empty()) throw UsageError("say what to show: --robot HOST or --replay LOG.csv");
    const auto model = kinematics::parse_model(o->model);
    if (!model) throw UsageError("--model: unknown model '" + o->model + "'");
    const kinematics::Kinematics kin(kinematics::model(*model));
    const view::ServerConfig server_config = *resolve_view(o->view, true);
    return o->replay.empty() ? view_robot(*o, server_config, kin) : view_replay(*o, server_config, kin);
  };
}

const CommandRegistration kViewRegistration{65, &setup_view};

}  // namespace
}  // namespace urteleop::app
