#include "fake_controller.hpp"

#include <asio/post.hpp>
#include <asio/write.hpp>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace urteleop::testing {

using asio::ip::tcp;

namespace {
std::vector<std::uint8_t> read_fixture(const char* name) {
  const std::string path = std::string(URTELEOP_TEST_DATA_DIR) + "/primary/" + name;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("fake controller: cannot read fixture " + path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

tcp::endpoint loopback_any_port() { return {asio::ip::address_v4::loopback(), 0}; }
}  // namespace

FakeController::FakeController(FakeControllerOptions options)
    : options_(options),
      realtime_acceptor_(io_, loopback_any_port()),
      script_acceptor_(io_, loopback_any_port()),
      rtde_acceptor_(io_, loopback_any_port()),
      timer_(io_),
      rng_(options.seed) {
  realtime_port_ = realtime_acceptor_.local_endpoint().port();
  script_port_ = script_acceptor_.local_endpoint().port();
  rtde_port_ = rtde_acceptor_.local_endpoint().port();
  if (options_.greet_on_script_port) {
    version_message_ = read_fixture("ur-5.24-version-message.bin");
    robot_state_message_ = read_fixture("ur5e-ursim-5.8-first-robot-state.bin");
  }
  accept_realtime();
  accept_script();
  accept_rtde();
  next_tick_ = std::chrono::steady_clock::now();
  tick();
  thread_ = std::thread([this] { io_.run(); });
}

FakeController::~FakeController() {
  asio::post(io_, [this] {
    stopping_ = true;  // a tick already queued must not arm the timer again
    asio::error_code ignored;
    realtime_acceptor_.close(ignored);
    script_acceptor_.close(ignored);
    rtde_acceptor_.close(ignored);
    timer_.cancel();
    for (auto& c : rtde_clients_) c->socket.close(ignored);
    rtde_clients_.clear();
    for (auto& c : realtime_clients_) c->socket.close(ignored);
    for (auto& c : script_clients_) c->socket.close(ignored);
    realtime_clients_.clear();
    script_clients_.clear();
  });
  thread_.join();
}

ur::RealtimeState FakeController::state_for(std::uint64_t n, ur::RealtimeLayout layout, ur::SafetyMode safety) {
  ur::RealtimeState s;
  s.layout = layout;
  const double k = static_cast<double>(n);
  s.time_s = 0.008 * k;
  for (std::size_t j = 0; j < 6; ++j) {
    const double jj = static_cast<double>(j);
    s.q_actual[j] = -1.5 + 0.25 * jj + 1e-4 * k;
    s.q_target[j] = s.q_actual[j] + 1e-5;
    s.qd_actual[j] = 0.01 * (jj + 1.0);
    s.tcp_pose_actual[j] = 0.1 * (jj + 1.0) + 1e-6 * k;
    s.tcp_speed_actual[j] = -0.001 * (jj + 1.0);
    s.tcp_force[j] = 0.5 * (jj + 1.0) + 1e-3 * k;
    s.joint_modes[j] = ur::JointMode::running;
  }
  s.robot_mode = ur::RobotMode::running;
  s.safety_mode = safety;
  s.program_state = ur::ProgramState::running;
  s.speed_scaling = 1.0;
  s.controller_timer = k;  // the packet number, for checks
  return s;
}

void FakeController::accept_realtime() {
  auto client = std::make_shared<Client>(io_);
  realtime_acceptor_.async_accept(client->socket, [this, client](const asio::error_code& error) {
    if (error) return;  // closed
    asio::error_code ignored;
    client->socket.set_option(tcp::no_delay(true), ignored);
    realtime_clients_.push_back(client);
    live_realtime_.store(realtime_clients_.size());
    realtime_accepted_.fetch_add(1);
    accept_realtime();
  });
}

void FakeController::accept_script() {
  auto client = std::make_shared<Client>(io_);
  script_acceptor_.async_accept(client->socket, [this, client](const asio::error_code& error) {
    if (error) return;
    script_clients_.push_back(client);
    script_accepted_.fetch_add(1);
    asio::error_code ignored;
    if (!version_message_.empty()) asio::write(client->socket, asio::buffer(version_message_), ignored);
    if (!robot_state_message_.empty()) asio::write(client->socket, asio::buffer(robot_state_message_), ignored);
    read_script(client);
    accept_script();
  });
}

void FakeController::read_script(const std::shared_ptr<Client>& client) {
  client->socket.async_read_some(asio::buffer(client->buffer),
                                 [this, client](const asio::error_code& error, std::size_t n) {
                                   if (error) {
                                     script_clients_.remove(client);
                                     return;
                                   }
                                   {
                                     const std::lock_guard<std::mutex> lock(scripts_mutex_);
                                     scripts_.append(client->buffer.data(), n);
                                   }
                                   read_script(client);
                                 });
}

void FakeController::tick() {
  if (stopping_) return;
  next_tick_ += std::chrono::nanoseconds(static_cast<std::int64_t>(options_.period_s * 1e9));
  const bool rtde_streaming =
      std::any_of(rtde_clients_.begin(), rtde_clients_.end(), [](const auto& c) { return c->streaming; });
  if (!paused_.load() && rtde_streaming) {
    send_rtde_data(state_for(++counter_, options_.layout, static_cast<ur::SafetyMode>(safety_mode_.load())));
    packets_sent_.fetch_add(1);
  }
  if (!paused_.load() && !realtime_clients_.empty()) {
    // Sometimes two packets at once (joined within one read), when cutting the stream.
    const int packets = options_.split_stream && rng_() % 4 == 0 ? 2 : 1;
    std::vector<std::uint8_t> stream;
    for (int i = 0; i < packets; ++i) {
      const auto safety = static_cast<ur::SafetyMode>(safety_mode_.load());
      const ur::RealtimeState state = state_for(++counter_, options_.layout, safety);
      std::array<std::uint8_t, ur::kMaxRealtimePacketLength> packet{};
      const auto written = ur::encode_realtime(state, options_.layout, packet);
      if (!written.ok()) throw std::logic_error("fake controller: realtime encoding failed");
      stream.insert(stream.end(), packet.begin(), packet.begin() + static_cast<std::ptrdiff_t>(*written));
    }
    send_stream(stream);
    packets_sent_.fetch_add(static_cast<std::uint64_t>(packets));
  }
  timer_.expires_at(next_tick_);
  timer_.async_wait([this](const asio::error_code& error) {
    if (!error) tick();
  });
}

void FakeController::send_stream(const std::vector<std::uint8_t>& bytes) {
  for (auto it = realtime_clients_.begin(); it != realtime_clients_.end();) {
    tcp::socket& socket = (*it)->socket;
    asio::error_code error;
    if (options_.split_stream) {
      // Cut at up to three random points; a short pause between pieces makes each its own read.
      std::size_t at = 0;
      while (at < bytes.size() && !error) {
        const std::size_t piece = std::min<std::size_t>(bytes.size() - at, 1 + rng_() % (bytes.size() / 2));
        asio::write(socket, asio::buffer(bytes.data() + at, piece), error);
        at += piece;
        if (at < bytes.size()) std::this_thread::sleep_for(std::chrono::microseconds(300));
      }
    } else {
      asio::write(socket, asio::buffer(bytes), error);
    }
    if (error) {
      it = realtime_clients_.erase(it);
    } else {
      ++it;
    }
  }
  live_realtime_.store(realtime_clients_.size());
}

void FakeController::drop_connections() {
  asio::post(io_, [this] {
    asio::error_code ignored;
    for (auto& c : realtime_clients_) c->socket.close(ignored);
    for (auto& c : script_clients_) c->socket.close(ignored);
    for (auto& c : rtde_clients_) c->socket.close(ignored);
    realtime_clients_.clear();
    script_clients_.clear();
    rtde_clients_.clear();
    live_realtime_.store(0);
  });
}

void FakeController::accept_rtde() {
  auto client = std::make_shared<RtdeClient>(io_);
  rtde_acceptor_.async_accept(client->socket, [this, client](const asio::error_code& error) {
    if (error) return;
    asio::error_code ignored;
    client->socket.set_option(tcp::no_delay(true), ignored);
    rtde_clients_.push_back(client);
    rtde_accepted_.fetch_add(1);
    read_rtde(client);
    accept_rtde();
  });
}

void FakeController::read_rtde(const std::shared_ptr<RtdeClient>& client) {
  const ur::MutableBytes area = client->framer.write_area();
  client->socket.async_read_some(asio::buffer(area.data(), area.size()),
                                 [this, client](const asio::error_code& error, std::size_t n) {
                                   if (error) {
                                     rtde_clients_.remove(client);
                                     return;
                                   }
                                   client->framer.commit(n);
                                   for (;;) {
                                     const ur::FramerOutput out = client->framer.next();
                                     if (out.event == ur::FramerEvent::need_more) break;
                                     if (out.event == ur::FramerEvent::error || !answer_rtde(*client, out.packet)) {
                                       asio::error_code ignored;
                                       client->socket.close(ignored);
                                       rtde_clients_.remove(client);
                                       return;
                                     }
                                   }
                                   read_rtde(client);
                                 });
}

// One reply per request, as a controller gives; false for a request that makes no sense.
bool FakeController::answer_rtde(RtdeClient& client, ur::Bytes packet) {
  const auto header = ur::decode_rtde_header(packet);
  if (!header.ok()) return false;
  std::array<std::uint8_t, 2048> reply{};
  ur::Result<std::size_t> encoded{ur::WireError{"no reply", 0}};
  switch (header->type) {
    case ur::RtdeMessageType::request_protocol_version: {
      const auto version = ur::decode_request_protocol_version(packet);
      if (!version.ok()) return false;
      const bool accepted = *version >= 1 && *version <= options_.rtde_max_protocol;
      if (accepted) client.protocol = *version;
      encoded = ur::encode_accepted_reply(ur::RtdeMessageType::request_protocol_version, accepted, reply);
      break;
    }
    case ur::RtdeMessageType::get_urcontrol_version:
      encoded = ur::encode_urcontrol_version_reply({5, 9, 0, 1234}, reply);
      break;
    case ur::RtdeMessageType::setup_outputs: {
      const auto request = ur::decode_setup_outputs(packet, client.protocol);
      if (!request.ok()) return false;
      {
        const std::lock_guard<std::mutex> lock(scripts_mutex_);
        rtde_outputs_ = std::string(request->names);
      }
      client.names.clear();
      ur::for_each_csv_item(request->names,
                            [&](std::size_t, std::string_view name) { client.names.emplace_back(name); });
      std::array<char, 1500> types{};
      const auto answer = ur::answer_setup(request->names, false, 1, types);
      if (!answer) return false;
      if (answer->all_found) client.recipe = answer->recipe;
      encoded =
          ur::encode_setup_reply(ur::RtdeMessageType::setup_outputs,
                                 {1, std::string_view(types.data(), answer->text_length)}, client.protocol, reply);
      break;
    }
    case ur::RtdeMessageType::start:
      client.streaming = client.recipe.count > 0;
      encoded = ur::encode_accepted_reply(ur::RtdeMessageType::start, client.streaming, reply);
      break;
    case ur::RtdeMessageType::pause:
      client.streaming = false;
      encoded = ur::encode_accepted_reply(ur::RtdeMessageType::pause, true, reply);
      break;
    default:
      return true;  // inputs and data packages from the client are not needed here
  }
  if (!encoded.ok()) return false;
  asio::error_code error;
  asio::write(client.socket, asio::buffer(reply.data(), *encoded), error);
  return !error;
}

void FakeController::send_rtde_data(const ur::RealtimeState& state) {
  for (auto& client : rtde_clients_) {
    if (!client->streaming) continue;
    ur::RtdeDataPackage data;
    data.recipe_id = client->recipe.id;
    data.count = client->names.size();
    for (std::size_t i = 0; i < client->names.size(); ++i) {
      const std::string& name = client->names[i];
      ur::RtdeValue& v = data.values[i];
      auto six = [&v](const std::array<double, 6>& from) { v.real = from; };
      if (name == "timestamp")
        v.real[0] = state.time_s;
      else if (name == "actual_q")
        six(state.q_actual);
      else if (name == "actual_qd")
        six(state.qd_actual);
      else if (name == "actual_TCP_pose")
        six(state.tcp_pose_actual);
      else if (name == "actual_TCP_speed")
        six(state.tcp_speed_actual);
      else if (name == "actual_TCP_force")
        six(state.tcp_force);
      else if (name == "robot_mode")
        v.integer[0] = static_cast<std::uint64_t>(static_cast<std::int64_t>(state.robot_mode));
      else if (name == "safety_mode")
        v.integer[0] = static_cast<std::uint64_t>(static_cast<std::int64_t>(state.safety_mode));
      else if (name == "runtime_state")
        v.integer[0] = state.program_state == ur::ProgramState::running ? 2 : 1;
      else if (name == "speed_scaling")
        v.real[0] = state.speed_scaling;
    }
    std::array<std::uint8_t, 4096> bytes{};
    const auto encoded = ur::encode_data_package(client->recipe, data, client->protocol, bytes);
    if (!encoded.ok()) throw std::logic_error("fake controller: RTDE data package encoding failed");
    asio::error_code ignored;
    asio::write(client->socket, asio::buffer(bytes.data(), *encoded), ignored);
  }
}

std::string FakeController::rtde_requested_outputs() const {
  const std::lock_guard<std::mutex> lock(scripts_mutex_);
  return rtde_outputs_;
}

std::string FakeController::received_scripts() const {
  const std::lock_guard<std::mutex> lock(scripts_mutex_);
  return scripts_;
}

bool FakeController::wait_for_script_bytes(std::size_t n, std::chrono::milliseconds timeout) const {
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    {
      const std::lock_guard<std::mutex> lock(scripts_mutex_);
      if (scripts_.size() >= n) return true;
    }
    if (std::chrono::steady_clock::now() > give_up) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

}  // namespace urteleop::testing
