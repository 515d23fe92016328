// The connection side of SimServer: the session base (reads, bounded two-part send buffer,
// stall detection), the dashboard and script-port sessions, and the state encodings they send.

#include "server_internal.hpp"

#include "urteleop/kinematics/model.hpp"
#include "urteleop/runtime/clock.hpp"
#include "urteleop/ur/dashboard.hpp"
#include "urteleop/ur/primary.hpp"
#include "urteleop/ur/realtime.hpp"

#include <algorithm>
#include <cstring>

namespace urteleop::sim::detail {

// ---- QueuedMessage ---------------------------------------------------------------------------

void QueuedMessage::set_title(std::string_view s) {
  title_length = static_cast<std::uint8_t>(std::min(s.size(), title.size()));
  std::memcpy(title.data(), s.data(), title_length);
}

void QueuedMessage::set_text(std::string_view s) {
  text_length = static_cast<std::uint16_t>(std::min(s.size(), text.size()));
  std::memcpy(text.data(), s.data(), text_length);
}

// ---- Session ---------------------------------------------------------------------------------

Session::Session(ServerCore& core, asio::ip::tcp::socket socket, ServerPort port, std::uint64_t id)
    : core_{core}, socket_{std::move(socket)}, port_{port}, id_{id} {
  asio::error_code ignored;
  socket_.set_option(asio::ip::tcp::no_delay(true), ignored);
  writing_.reserve(core.config().client_buffer_bytes);
  pending_.reserve(core.config().client_buffer_bytes);
}

void Session::start() {
  on_connect();
  if (!closed_) read_more();
}

void Session::close(const char* /*why*/) {
  if (closed_) return;
  closed_ = true;
  asio::error_code ignored;
  socket_.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
  socket_.close(ignored);
  on_close();
  core_.forget(*this);
}

void Session::read_more() {
  read_in_flight_ = true;
  socket_.async_read_some(
      asio::buffer(read_buffer_), [self = shared_from_this()](const asio::error_code& error, std::size_t n) {
        self->read_in_flight_ = false;
        if (self->closed_) return;
        if (error == asio::error::eof) {
          // Half-closed: what the peer sent still counts, and it may still be reading.
          self->end_of_input_ = true;
          self->on_end_of_input();
          return;
        }
        if (error) {
          self->close("read failed");
          return;
        }
        self->core_.count_received(self->port_, n);
        self->on_bytes(ur::Bytes{self->read_buffer_.data(), n});
        if (!self->closed_ && !self->reading_paused_) self->read_more();
      });
}

void Session::resume_reading() {
  if (!reading_paused_) return;
  reading_paused_ = false;
  if (!closed_ && !end_of_input_ && !read_in_flight_) read_more();
}

void Session::close_when_flushed() {
  if (pending_.empty() && written_ == writing_.size()) {
    close("peer closed");
    return;
  }
  close_when_flushed_ = true;
}

bool Session::send(ur::Bytes bytes, bool droppable) {
  if (closed_ || bytes.empty()) return !closed_;
  const std::size_t queued = pending_.size() + (writing_.size() - written_);
  if (queued + bytes.size() > core_.config().client_buffer_bytes) {
    if (droppable) {
      core_.count_slow_drop();
      return false;
    }
    core_.count_slow_disconnect();
    close("reply does not fit the send buffer");
    return false;
  }
  pending_.insert(pending_.end(), bytes.begin(), bytes.end());
  if (!write_in_flight_) write_more();
  return true;
}

void Session::write_more() {
  if (written_ == writing_.size()) {
    writing_.clear();
    written_ = 0;
    if (pending_.empty()) {
      write_in_flight_ = false;
      if (close_when_flushed_) close("peer closed, replies sent");
      return;
    }
    writing_.swap(pending_);
  }
  if (!write_in_flight_) waiting_since_ns_ = runtime::steady_now_ns();
  write_in_flight_ = true;
  socket_.async_write_some(
      asio::buffer(writing_.data() + written_, writing_.size() - written_),
      [self = shared_from_this()](const asio::error_code& error, std::size_t n) {
        if (self->closed_) return;
        if (error) {
          self->close("write failed");
          return;
        }
        self->core_.count_sent(self->port_, n);
        self->written_ += n;
        self->waiting_since_ns_ = runtime::steady_now_ns();
        self->write_more();
      });
}

void Session::check_stall(std::int64_t now_ns) {
  if (closed_ || !write_in_flight_) return;
  if (now_ns - waiting_since_ns_ > runtime::s_to_ns(core_.config().client_stall_timeout_s)) {
    core_.count_slow_disconnect();
    close("client stopped reading");
  }
}

// ---- Dashboard -------------------------------------------------------------------------------

namespace {

class DashboardSession final : public Session {
 public:
  DashboardSession(ServerCore& core, asio::ip::tcp::socket socket, std::uint64_t id)
      : Session(core, std::move(socket), ServerPort::dashboard, id) {}

  void on_connect() override {
    send(ur::as_bytes(ur::kDashboardGreeting), false);
    send(ur::as_bytes("\n"), false);
  }

  void on_bytes(ur::Bytes bytes) override {
    std::string_view text{reinterpret_cast<const char*>(bytes.data()), bytes.size()};
    while (!text.empty() && !closed()) {
      const std::size_t taken = lines_.push(text);
      text.remove_prefix(taken);
      bool answered = false;
      for (ur::LineFramer::Output out = lines_.next(); !closed(); out = lines_.next()) {
        if (out.event == ur::LineFramer::Event::need_more) break;
        if (out.event == ur::LineFramer::Event::error) {
          close("dashboard request line too long");
          return;
        }
        answer(out.line);
        answered = true;
      }
      if (taken == 0 && !answered) {
        close("dashboard request line too long");
        return;
      }
    }
  }

 private:
  void answer(std::string_view request) {
    const Snapshot& latest = core_.latest();
    const ControllerState& s = latest.state;
    const ServerConfig& config = core_.config();
    DashboardView view{};
    view.series = config.controller.series;
    view.model_name = kinematics::model(config.controller.model).name;
    view.robot_mode = s.robot_mode;
    view.safety_mode = s.safety_mode;
    view.program_state = s.program_state;
    view.has_program = latest.has_program;
    view.protective_stop_age_s = s.time_s - latest.protective_stop_since_s;
    view.unlock_delay_s = config.unlock_delay_s;
    DashboardReply reply = answer_dashboard(request, view);
    if (reply.action != DashboardAction::none) {
      InboxItem item{};
      item.kind = InboxItem::Kind::dashboard;
      item.port = ServerPort::dashboard;
      item.connection = id();
      item.action = reply.action;
      if (!core_.to_cycle(std::move(item))) {
        reply.text = "Failed to execute: controller busy\n";
      }
    }
    send(ur::as_bytes(reply.text), false);
    if (reply.close) close("quit");
  }

  ur::LineFramer lines_{};
};

// ---- Primary, secondary, realtime: state out, scripts in --------------------------------------

class ScriptSession final : public Session {
 public:
  ScriptSession(ServerCore& core, asio::ip::tcp::socket socket, ServerPort port, std::uint64_t id)
      : Session(core, std::move(socket), port, id) {}

  void on_connect() override {
    if (port() == ServerPort::primary || port() == ServerPort::secondary) {
      const std::vector<std::uint8_t> version = core_.version_message();
      send(version, false);
    }
  }

  void on_bytes(ur::Bytes bytes) override {
    framer_.push({reinterpret_cast<const char*>(bytes.data()), bytes.size()});
    take_scripts();
  }

  /// A client that sends its script and half-closes still gets it run (a last line without
  /// '\n' is a line) and keeps getting state until it goes away (the next send fails) or
  /// stops reading (the stall timeout).
  void on_end_of_input() override {
    framer_.finish();
    take_scripts();
  }

  void on_state(PublishCache& cache) override {
    if (port() == ServerPort::realtime) {
      send({cache.realtime.data(), cache.realtime_size}, true);
      return;
    }
    if (!cache.robot_state_due) return;
    const ServerConfig& config = core_.config();
    if (!sent_first_state_) {
      if (cache.first_robot_state.empty()) {
        cache.first_robot_state = encode_robot_state_of(*cache.snapshot, config.controller, true);
      }
      // The first state carries the arm's description: a client needs it, so it is not dropped.
      sent_first_state_ = send(cache.first_robot_state, false);
      return;
    }
    if (cache.robot_state.empty()) {
      cache.robot_state = encode_robot_state_of(*cache.snapshot, config.controller, false);
    }
    send(cache.robot_state, true);
  }

  void on_message(ur::Bytes encoded) override {
    if (port() == ServerPort::primary) send(encoded, true);
  }

 private:
  void take_scripts() {
    bool keep_reading = true;
    while (!closed()) {
      const ScriptFramer::Output out = framer_.next();
      if (out.event == ScriptFramer::Event::need_more) break;
      if (out.event == ScriptFramer::Event::error) {
        core_.log(std::string(to_string(port())) + " connection " + std::to_string(id()) + ": " +
                  std::string(out.error) + " at byte " + std::to_string(out.stream_offset) +
                  (framer_.finished() ? "" : "; connection closed"));
        // At the end of the input (an unfinished def) there is nothing to refuse: keep sending.
        if (!framer_.finished()) close("not a script");
        return;
      }
      keep_reading = core_.submit_script(*this, out.script) && keep_reading;
    }
    if (!keep_reading) pause_reading();
  }

  ScriptFramer framer_{};
  bool sent_first_state_{false};
};

}  // namespace

std::shared_ptr<Session> make_dashboard_session(ServerCore& core, asio::ip::tcp::socket socket,
                                                std::uint64_t id) {
  return std::make_shared<DashboardSession>(core, std::move(socket), id);
}

std::shared_ptr<Session> make_script_session(ServerCore& core, asio::ip::tcp::socket socket,
                                             ServerPort port, std::uint64_t id) {
  return std::make_shared<ScriptSession>(core, std::move(socket), port, id);
}

// ---- State encodings -------------------------------------------------------------------------

ur::RealtimeState realtime_state_of(const ControllerState& s) {
  ur::RealtimeState r{};
  r.time_s = s.time_s;
  r.q_target = s.target.q_rad;
  r.qd_target = s.target.qd_radps;
  r.qdd_target = s.target.qdd_radps2;
  r.current_target_A = s.current_target_A;
  r.moment_target_Nm = s.moment_target_Nm;
  r.q_actual = s.actual.q_rad;
  r.qd_actual = s.actual.qd_radps;
  r.current_actual_A = s.current_actual_A;
  r.current_control = s.current_control_A;
  r.tcp_pose_actual = s.tcp_pose_actual;
  r.tcp_speed_actual = s.tcp_speed_actual;
  r.tcp_force = s.tcp_force;
  r.tcp_pose_target = s.tcp_pose_target;
  r.tcp_speed_target = s.tcp_speed_target;
  r.digital_input_bits = s.digital_inputs;
  r.motor_temperatures_C = s.motor_temperature_C;
  r.controller_timer = s.time_s;
  r.robot_mode = s.robot_mode;
  for (std::size_t i = 0; i < 6; ++i) {
    r.joint_modes[i] = s.joint_modes[i];
  }
  r.safety_mode = s.safety_mode;
  r.tool_accelerometer = s.tool_accelerometer_mps2;
  r.speed_scaling = s.speed_scaling;
  r.linear_momentum_norm = s.linear_momentum_norm;
  r.v_main_V = s.main_voltage_V;
  r.v_robot_V = s.robot_voltage_V;
  r.i_robot_A = s.robot_current_A;
  r.v_actual_V = s.joint_voltage_V;
  r.digital_outputs = s.digital_outputs;
  r.program_state = s.program_state;
  r.elbow_position_m = s.elbow_position_m;
  r.elbow_velocity_mps = s.elbow_velocity_mps;
  r.safety_status = static_cast<double>(static_cast<int>(s.safety_status));
  return r;
}

namespace {

std::uint64_t milliseconds(double time_s) { return static_cast<std::uint64_t>(time_s * 1000.0 + 0.5); }

// Robot type numbers as the configuration data carries them (the UR5e capture has type 1,
// subtype 3 and controller box 4).
std::int32_t robot_type_of(kinematics::ModelId id) {
  switch (id) {
    case kinematics::ModelId::ur5:
    case kinematics::ModelId::ur5e: return 1;
    case kinematics::ModelId::ur10:
    case kinematics::ModelId::ur10e: return 2;
    case kinematics::ModelId::ur3:
    case kinematics::ModelId::ur3e: return 3;
    case kinematics::ModelId::ur16e: return 4;
  }
  return 0;
}

}  // namespace

std::vector<std::uint8_t> encode_robot_state_of(const Snapshot& snapshot, const ControllerConfig& config,
                                                bool first) {
  const ControllerState& s = snapshot.state;
  ur::RobotStatePacket out{};
  ur::RobotModeData& mode = out.robot_mode_data.emplace();
  mode.timestamp = milliseconds(s.time_s);
  mode.real_robot_connected = true;
  mode.real_robot_enabled = true;
  mode.power_on = s.robot_mode == RobotMode::idle || s.robot_mode == RobotMode::running ||
                  s.robot_mode == RobotMode::power_on;
  mode.protective_stopped = s.protective_stopped;
  mode.program_running = s.program_running;
  mode.program_paused = s.program_state == ProgramState::paused;
  mode.robot_mode = static_cast<std::int8_t>(s.robot_mode);
  mode.target_speed_fraction = s.target_speed_fraction;
  mode.speed_scaling = s.speed_scaling;
  mode.target_speed_fraction_limit = 1.0;

  ur::JointData& joints = out.joint_data.emplace();
  joints.q_actual = s.actual.q_rad;
  joints.q_target = s.target.q_rad;
  joints.qd_actual = s.actual.qd_radps;
  for (std::size_t i = 0; i < 6; ++i) {
    joints.current_A[i] = static_cast<float>(s.current_actual_A[i]);
    joints.voltage_V[i] = static_cast<float>(s.joint_voltage_V[i]);
    joints.motor_temperature_C[i] = static_cast<float>(s.motor_temperature_C[i]);
    joints.micro_temperature_C[i] = static_cast<float>(s.motor_temperature_C[i]);
    joints.joint_mode[i] = static_cast<std::uint8_t>(static_cast<int>(s.joint_modes[i]));
  }

  ur::CartesianInfo& cartesian = out.cartesian_info.emplace();
  cartesian.tcp_pose = s.tcp_pose_actual;
  const math::UrPoseVector offset = math::to_ur_pose(config.tcp_offset);
  cartesian.tcp_offset = offset;

  ur::ToolData& tool = out.tool_data.emplace();
  tool.tool_voltage_48V = 24.0F;
  tool.tool_temperature_C = 30.0F;
  tool.tool_mode = 253;  // running

  if (first) {
    const kinematics::RobotModel& model = kinematics::model(config.model);
    ur::KinematicsInfo& kin = out.kinematics_info.emplace();
    kin.checksum.fill(0xFFFFFFFFU);  // as the capture: no calibration checksum
    kin.dh_a = model.dh.a_m;
    kin.dh_d = model.dh.d_m;
    kin.dh_alpha = model.dh.alpha_rad;

    ur::ConfigurationData& cfg = out.configuration_data.emplace();
    cfg.joint_min_rad = model.q_min_rad;
    cfg.joint_max_rad = model.q_max_rad;
    for (std::size_t i = 0; i < 6; ++i) {
      // A joint without end (UR3 wrist 3) is reported with the controller's wide limit.
      if (!std::isfinite(cfg.joint_min_rad[i])) cfg.joint_min_rad[i] = -1e10;
      if (!std::isfinite(cfg.joint_max_rad[i])) cfg.joint_max_rad[i] = 1e10;
    }
    cfg.joint_max_speed_radps = model.qd_max_radps;
    cfg.joint_max_acceleration_radps2.fill(40.0);
    cfg.v_joint_default = 1.0471975511965976;
    cfg.a_joint_default = 1.3962634015954636;
    cfg.v_tool_default = 0.25;
    cfg.a_tool_default = 1.2;
    cfg.eq_radius_m = 0.25;
    cfg.dh_a = model.dh.a_m;
    cfg.dh_d = model.dh.d_m;
    cfg.dh_alpha = model.dh.alpha_rad;
    const ur::SeriesProfile& series = ur::profile_of(config.series);
    cfg.masterboard_version = series.masterboard_version;
    cfg.controller_box_type = series.controller_box_type;
    cfg.robot_type = robot_type_of(config.model);
    cfg.robot_subtype = series.robot_subtype;
  }

  std::vector<std::uint8_t> bytes(2048);
  const auto written = ur::encode_robot_state(out, ur::PrimaryVersion::v3_5_plus, bytes);
  bytes.resize(written.ok() ? *written : 0);
  return bytes;
}

}  // namespace urteleop::sim::detail
