// UR's client libraries, end to end in their style: persistent programs of our own, written the
// way the UR Client Library's external-control program and ur_rtde's control program are built
// (../shared/docs/DRIVER_PROGRAMS.md; structure only, none of their text), sent over the primary
// port of a SimServer and fed over real loopback sockets: a reverse socket with 8 binary integers
// per cycle, a script-command socket with 26, and RTDE input registers. The arm is observed
// through RTDE outputs, the program's messages on the primary port. CB3 and e-Series.

#include "rtde_test_client.hpp"
#include "server_test_client.hpp"
#include "socket_test_server.hpp"

#include "urteleop/ur/primary.hpp"
#include "urteleop/ur/rtde.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <regex>
#include <string>
#include <thread>
#include <vector>

namespace urteleop::sim {
namespace {

using testing::big_endian;
using testing::Connection;
using testing::loopback_config;
using testing::Peer;
using testing::recipe_of;
using testing::RtdeTestClient;
using testing::SocketTestServer;
using testing::wait_until;

constexpr double kPi = 3.14159265358979323846;

// ---- the clients --------------------------------------------------------------------------------

/// The primary connection a driver keeps open: it sends the program and controller commands, and
/// a reader thread collects every robot message's text (runtime exceptions apart).
class PrimaryLink {
 public:
  explicit PrimaryLink(std::uint16_t port) : c_{port} {
    reader_ = std::thread{[this] {
      while (!quit_) {
        auto packet = c_.read_packet(4, 100);
        if (!packet) continue;
        if ((*packet)[4] != static_cast<std::uint8_t>(ur::PrimaryPacketType::robot_message)) continue;
        const auto message = ur::decode_robot_message(*packet);
        if (!message.ok()) continue;
        std::lock_guard lock{mutex_};
        (message->type == ur::RobotMessageType::runtime_exception ? errors_ : texts_)
            .emplace_back(message->title.empty() ? std::string(message->text)
                                                 : std::string(message->title) + " " + std::string(message->text));
      }
    }};
  }
  ~PrimaryLink() {
    quit_ = true;
    reader_.join();
  }
  bool ok() const { return c_.ok(); }
  bool send(std::string_view bytes) { return c_.send(bytes); }
  std::vector<std::string> errors() {
    std::lock_guard lock{mutex_};
    return errors_;
  }
  /// The first message that contains `text` ("" when none has).
  std::string message_with(std::string_view text) {
    std::lock_guard lock{mutex_};
    for (const auto& t : texts_) {
      if (t.find(text) != std::string::npos) return t;
    }
    return {};
  }
  bool said(std::string_view text) {
    std::lock_guard lock{mutex_};
    for (const auto& t : texts_) {
      if (t.find(text) != std::string::npos) return true;
    }
    for (const auto& t : errors_) {
      if (t.find(text) != std::string::npos) return true;
    }
    return false;
  }

 private:
  Connection c_;
  std::atomic<bool> quit_{false};
  std::mutex mutex_;
  std::vector<std::string> texts_;
  std::vector<std::string> errors_;
  std::thread reader_;
};

std::string program_with_port(std::string script, std::uint16_t port) {
  return std::regex_replace(script, std::regex("PORT"), std::to_string(port));
}

double cycle_hz(ControllerSeries series) { return series == ControllerSeries::e_series ? 500.0 : 125.0; }

constexpr std::uint32_t kRuntimePlaying = 2;  // RTDE runtime_state
// The test thread streams set-points in real time beside the simulator: under a sanitizer (5-15x
// slower) or a loaded ctest -j2 it misses cycles now and then, so quality bounds hold only in a
// plain build, and are taken over many cycles (RMS), never from one late cycle (max). The
// functional checks (it moved, it acknowledged, it stopped) hold everywhere.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kTimingBoundsHold = false;
#else
constexpr bool kTimingBoundsHold = true;
#endif

constexpr std::string_view kStateRecipe = "timestamp,actual_q,actual_qd,target_q,runtime_state,output_int_register_0";

class DriverPrograms : public ::testing::TestWithParam<ControllerSeries> {};

std::string series_name(const ::testing::TestParamInfo<ControllerSeries>& info) {
  return info.param == ControllerSeries::e_series ? "e_series" : "cb3";
}

// ---- 1. the Client Library's way: a reverse socket, a script-command socket, servoj threads -------

// Set-points arrive as 8 big-endian ints: keep-alive count, six joints scaled by MULT, a mode
// (1 servo, 0 stop). The motion thread extrapolates q + qd * steptime for up to 3 stale cycles,
// then stops the arm; a keep-alive that runs out ends the program.
constexpr std::string_view kExternalControl = R"(def external_control():
  global MULT = # the fixed-point scale of the set-points
    1000000
  global steptime = get_steptime()
  global cmd_q = get_joint_positions()
  global fresh = False
  global mode = 1
  global keepalive = 2500  # timed-out reads allowed before the first set-point
  global alive = True
  global servo_cycles = 0
  global extrapolated = 0
  textmsg("external_control: step ", steptime)
  if not socket_open("127.0.0.1", PORT, "reverse_socket") or
     not socket_open("127.0.0.1", PORT, "script_command_socket"):
    textmsg("external_control: no client")
    halt
  end
  thread read_setpoints():
    p = [0, 0, 0, 0, 0, 0]
    while alive:
      r = socket_read_binary_integer(8, "reverse_socket", steptime)
      if r[0] == 8:
        i = 0
        while i < 6:
          p[i] = r[i + 2] / MULT
          i = i + 1
        end
        enter_critical
        keepalive = r[1] cmd_q = p
        mode = r[8]
        fresh = True
        exit_critical
      else:
        keepalive = keepalive - 1
        if keepalive <= 0 or r[0] < 0:
          alive = False
        end
      end
    end
  end
  thread servo():
    local last = get_joint_positions()
    local qd = [0, 0, 0, 0, 0, 0]
    local stale = 0
    while alive:
      enter_critical
      local q = cmd_q
      local new = fresh
      fresh = False
      exit_critical
      if mode != 1:
        stopj(4.0)
        sync()
      elif new:
        qd = (q - last) / steptime
        last = q
        stale = 0
        servoj(q, t = steptime, lookahead_time = 0.03, gain = 2000)
        servo_cycles = servo_cycles + 1
      elif stale < 3:
        stale = stale + 1
        last = last + qd * steptime
        servoj(last, t = steptime, lookahead_time = 0.03, gain = 2000)
        extrapolated = extrapolated + 1
      else:
        qd = [0, 0, 0, 0, 0, 0]
        stopj(4.0)
        sync()
      end
    end
    stopj(4.0)
  end
  thread script_commands():
    while True:
      c = socket_read_binary_integer(26, "script_command_socket", 0)
      if c[0] == 26 and c[1] == 1:
        write_output_integer_register(0, c[2] + c[26])
      end
    end
  end
  reader = run read_setpoints()
  mover = run servo()
  commands = run script_commands()
  while alive:
    sync()
  end
  join mover
  kill reader
  kill commands
  socket_close("reverse_socket")
  socket_close("script_command_socket")
  textmsg(str_cat("external_control: done, servo cycles ", servo_cycles), str_cat(", extrapolated ", extrapolated))
end
)";

std::string setpoint(std::int32_t keepalive, const std::array<double, 6>& q, std::int32_t mode) {
  std::string out = big_endian({keepalive});
  for (const double v : q) out += big_endian({static_cast<std::int32_t>(std::lround(v * 1e6))});
  return out + big_endian({mode});
}

TEST_P(DriverPrograms, ClientLibraryStyleReverseSocketServoTracksAStreamAndStopsWhenItEnds) {
  const ControllerSeries series = GetParam();
  const double hz = cycle_hz(series);
  ServerConfig config = loopback_config(series);
  config.controller.initial_robot_mode = RobotMode::power_off;
  SimServer server{config};
  server.start();
  SocketTestServer client;  // the driver's reverse and script-command servers, port 0
  ASSERT_TRUE(client.ok());
  RtdeTestClient rtde{server.port(ServerPort::rtde)};
  const ur::RtdeRecipe state = recipe_of(rtde.setup_outputs(kStateRecipe, hz));
  ASSERT_NE(state.id, 0);
  rtde.start();
  PrimaryLink primary{server.port(ServerPort::primary)};
  ASSERT_TRUE(primary.ok());

  // Bring-up over the primary port, then the program.
  ASSERT_TRUE(primary.send("power on\n"));
  ASSERT_TRUE(primary.send("brake release\n"));
  ASSERT_TRUE(wait_until([&] { return server.latest_state().robot_mode == RobotMode::running; }));
  ASSERT_TRUE(primary.send(program_with_port(std::string(kExternalControl), client.port())));
  Peer reverse = client.accept_peer();
  Peer commands = client.accept_peer();
  ASSERT_TRUE(reverse.ok());
  ASSERT_TRUE(commands.ok());

  // The driver loop: every RTDE package (one per controller cycle) answers with the set-point for
  // that package's time, a 0.5 Hz sine of 0.3 rad on joints 0 and 2.
  const std::int32_t keepalive = static_cast<std::int32_t>(hz);  // 1 s without set-points
  // Packages the server queued before the program started may still be on their way (its I/O
  // thread sends them after the cycle, later on a loaded machine): start at the first one that
  // shows the program playing.
  auto first = rtde.newest_data(state);
  for (int i = 0; i < 1000 && first && first->values[4].as_uint32() != kRuntimePlaying; ++i) {
    first = rtde.newest_data(state);
  }
  ASSERT_TRUE(first);
  ASSERT_EQ(first->values[4].as_uint32(), kRuntimePlaying) << "the program never showed as playing";
  const double t0 = first->values[0].as_double();
  std::array<double, 6> q0{};
  for (std::size_t j = 0; j < 6; ++j) q0[j] = first->values[1].as_double(j);
  auto command_at = [&](double t) {
    std::array<double, 6> q = q0;
    q[0] += 0.3 * std::sin(2.0 * kPi * 0.5 * t);
    q[2] -= 0.3 * std::sin(2.0 * kPi * 0.5 * t);
    return q;
  };
  const double duration = 2.0;  // two periods: the stream stops at the sine's peak speed
  double worst = 0.0, sum_sq = 0.0, range_lo = 1e9, range_hi = -1e9;
  int samples = 0;
  bool script_command_sent = false;
  std::int32_t command_ack = 0;
  for (;;) {
    auto data = rtde.newest_data(state);
    ASSERT_TRUE(data);
    const double t = data->values[0].as_double() - t0;
    command_ack = data->values[5].as_int32();
    if (t > duration) break;
    ASSERT_EQ(data->values[4].as_uint32(), kRuntimePlaying) << "program ended at t = " << t;
    ASSERT_TRUE(reverse.send(setpoint(keepalive, command_at(t), 1)));
    if (!script_command_sent && t > 1.0) {  // one script command of 26 ints: 1, 40, ..., 2
      std::string c = big_endian({1, 40});
      for (int i = 0; i < 23; ++i) c += big_endian({0});
      ASSERT_TRUE(commands.send(c + big_endian({2})));
      script_command_sent = true;
    }
    const double actual = data->values[1].as_double(0);
    range_lo = std::min(range_lo, actual);
    range_hi = std::max(range_hi, actual);
    if (t > 0.5) {  // past the start-up transient; the lag of servoj and loopback is in the figure
      const double e =
          std::max(std::abs(actual - command_at(t)[0]), std::abs(data->values[1].as_double(2) - command_at(t)[2]));
      worst = std::max(worst, e);
      sum_sq += e * e;
      ++samples;
    }
  }
  ASSERT_GT(samples, 100);
  const double rms = std::sqrt(sum_sq / samples);
  std::printf("[ figures  ] %s servoj tracking of a 0.3 rad 0.5 Hz sine over %d cycles: max %.4f rad, RMS %.4f rad\n",
              series_name({GetParam(), 0}).c_str(), samples, worst, rms);
  EXPECT_GT(range_hi - range_lo, 0.5);  // it followed the sine, not held still
  // 0.94 rad/s peak; about 35 ms of servoj lag plus loopback is 0.04 rad: generous bounds.
  if (kTimingBoundsHold) {
    EXPECT_LT(rms, 0.08);  // held still would be 0.21
  }
  EXPECT_EQ(command_ack, 42);  // the script-command thread read all 26 integers

  // The stream stops mid-motion: within 3 cycles of extrapolation stopj brings the arm to rest
  // while the program still runs (the keep-alive lasts 1 s), then the keep-alive ends it.
  bool at_rest_while_running = false;
  for (int i = 0; i < static_cast<int>(3 * hz); ++i) {
    auto data = rtde.newest_data(state);
    ASSERT_TRUE(data);
    double speed = 0.0;
    for (std::size_t j = 0; j < 6; ++j) speed = std::max(speed, std::abs(data->values[2].as_double(j)));
    if (data->values[4].as_uint32() == kRuntimePlaying && speed < 1e-4) at_rest_while_running = true;
    if (data->values[4].as_uint32() != kRuntimePlaying) break;
  }
  EXPECT_TRUE(at_rest_while_running);
  EXPECT_TRUE(wait_until([&] { return !server.latest_state().program_running; }));
  EXPECT_TRUE(reverse.wait_closed());
  EXPECT_TRUE(wait_until([&] { return primary.said("external_control: done, servo cycles"); }));
  std::printf("[ figures  ] %s %s\n", series_name({GetParam(), 0}).c_str(),
              primary.message_with("external_control: done").c_str());
  EXPECT_TRUE(primary.errors().empty()) << primary.errors().front();
}

// ---- 2. ur_rtde's way: commands and set-points in RTDE input registers ------------------------------

// input_int_register_0 is the command (1 moveJ, 2 speedL, 3 servoJ, 4 stop script, 0 idle),
// input_int_register_1 its sequence number, input_double_register_0..5 its six values. The
// program acknowledges a finished command by writing the sequence number to
// output_int_register_0, and stops when the client stops writing the command for 0.2 s (5 Hz).
constexpr std::string_view kRtdeControl = R"(def rtde_control():
  global steptime = get_steptime()
  global done = False
  rtde_set_watchdog("input_int_register_0", 5, "stop")
  textmsg("rtde_control: ready")
  def values():
    return [read_input_float_register(0), read_input_float_register(1), read_input_float_register(2),
            read_input_float_register(3), read_input_float_register(4), read_input_float_register(5)]
  end
  thread control():
    while not done:
      cmd = read_input_integer_register(0)
      seq = read_input_integer_register(1)
      if cmd == 1:
        if read_output_integer_register(0) != seq:
          movej(values(), a = 1.4, v = 1.05)
          write_output_integer_register(0, seq)
        else:
          sync()
        end
      elif cmd == 2:
        speedl(values(), 0.5, t = steptime)
        write_output_integer_register(0, seq)
      elif cmd == 3:
        servoj(values(), t = steptime, lookahead_time = 0.1, gain = 300)
        write_output_integer_register(0, seq)
      elif cmd == 4:
        stopj(2.0)
        done = True
      else:
        stopj(2.0)
        sync()
      end
    end
  end
  control_thread = run control()
  join control_thread
  textmsg("rtde_control: stopped by the client")
end
)";

constexpr std::string_view kRtdeStateRecipe =
    "timestamp,actual_q,actual_qd,target_q,runtime_state,output_int_register_0,actual_TCP_pose";

struct RtdeDriver {
  explicit RtdeDriver(SimServer& server, double hz) : rtde{server.port(ServerPort::rtde)} {
    state = recipe_of(rtde.setup_outputs(kRtdeStateRecipe, hz));
    watchdog_only = recipe_of(rtde.setup_inputs("input_int_register_0"));
    command = recipe_of(rtde.setup_inputs(
        "input_int_register_0,input_int_register_1,input_double_register_0,input_double_register_1,"
        "input_double_register_2,input_double_register_3,input_double_register_4,input_double_register_5"));
  }
  /// Sends one command package.
  bool send(std::int32_t cmd, std::int32_t seq, const std::array<double, 6>& v) {
    ur::RtdeDataPackage values{};
    values.recipe_id = command.id;
    values.count = 8;
    values.values[0].integer[0] = static_cast<std::uint64_t>(static_cast<std::int64_t>(cmd));
    values.values[1].integer[0] = static_cast<std::uint64_t>(static_cast<std::int64_t>(seq));
    for (std::size_t j = 0; j < 6; ++j) values.values[2 + j].real[0] = v[j];
    return rtde.send_data(command, values);
  }
  RtdeTestClient rtde;
  ur::RtdeRecipe state{};
  ur::RtdeRecipe watchdog_only{};
  ur::RtdeRecipe command{};
};

std::array<double, 6> joints(const ur::RtdeDataPackage& data, std::size_t field = 1) {
  std::array<double, 6> q{};
  for (std::size_t j = 0; j < 6; ++j) q[j] = data.values[field].as_double(j);
  return q;
}

double max_difference(const std::array<double, 6>& a, const std::array<double, 6>& b) {
  double d = 0.0;
  for (std::size_t j = 0; j < 6; ++j) d = std::max(d, std::abs(a[j] - b[j]));
  return d;
}

TEST_P(DriverPrograms, UrRtdeStyleRegistersDriveMoveJSpeedLServoJAndStopScript) {
  const ControllerSeries series = GetParam();
  const double hz = cycle_hz(series);
  SimServer server{loopback_config(series)};
  server.start();
  RtdeDriver driver{server, hz};
  ASSERT_NE(driver.state.id, 0);
  EXPECT_EQ(driver.watchdog_only.id, 1);  // input recipes count from 1, apart from the output one
  EXPECT_EQ(driver.command.id, 2);
  driver.rtde.start();
  PrimaryLink primary{server.port(ServerPort::primary)};
  ASSERT_TRUE(primary.ok());
  auto first = driver.rtde.newest_data(driver.state);
  ASSERT_TRUE(first);
  const std::array<double, 6> home = joints(*first);
  ASSERT_TRUE(driver.send(0, 0, home));
  Connection realtime{server.port(ServerPort::realtime)};  // where ur_rtde sends its program
  ASSERT_TRUE(realtime.send(kRtdeControl));

  // Every phase runs as ur_rtde's loop does: one input package per output package (per cycle).
  std::optional<ur::RtdeDataPackage> data;
  auto cycle = [&](std::int32_t cmd, std::int32_t seq, const std::array<double, 6>& v) {
    data = driver.rtde.newest_data(driver.state);
    return data && driver.send(cmd, seq, v);
  };
  for (int i = 0; i < static_cast<int>(5 * hz) && !primary.said("rtde_control: ready"); ++i) {
    ASSERT_TRUE(cycle(0, 0, home));
  }
  ASSERT_TRUE(primary.said("rtde_control: ready"));

  // moveJ: acknowledged when the move has arrived.
  std::array<double, 6> goal = home;
  goal[0] += 0.3;
  goal[1] -= 0.2;
  goal[2] += 0.2;
  goal[4] += 0.1;
  int move_cycles = 0;
  do {
    ASSERT_TRUE(cycle(1, 1, goal));
    ASSERT_LT(++move_cycles, static_cast<int>(10 * hz)) << "moveJ never acknowledged";
  } while (data->values[5].as_int32() != 1);
  EXPECT_LT(max_difference(joints(*data), goal), 1e-3);
  std::printf("[ figures  ] %s moveJ acknowledged after %d driver cycles, %.5f rad from the goal\n",
              series_name({GetParam(), 0}).c_str(), move_cycles, max_difference(joints(*data), goal));

  // speedL: 5 cm/s along base x for 1 s of controller time, then idle (stopj).
  const double x0 = data->values[6].as_double(0), y0 = data->values[6].as_double(1), z0 = data->values[6].as_double(2);
  const double t_speed = data->values[0].as_double();
  while (data->values[0].as_double() - t_speed < 1.0) {
    ASSERT_TRUE(cycle(2, 2, {0.05, 0.0, 0.0, 0.0, 0.0, 0.0}));
  }
  for (int i = 0; i < static_cast<int>(0.5 * hz); ++i) ASSERT_TRUE(cycle(0, 2, home));
  const double dx = data->values[6].as_double(0) - x0;
  std::printf("[ figures  ] %s speedL 0.05 m/s for 1 s: dx %.4f m, dy %.5f m, dz %.5f m\n",
              series_name({GetParam(), 0}).c_str(), dx, data->values[6].as_double(1) - y0,
              data->values[6].as_double(2) - z0);
  if (kTimingBoundsHold) {
    EXPECT_GT(dx, 0.035);  // 5 cm/s for 1 s, less the ramps at 0.5 m/s², plus what the loop lags
    EXPECT_LT(dx, 0.065);
  } else {
    EXPECT_GT(dx, 0.01);  // it moved along x
  }
  EXPECT_LT(std::abs(data->values[6].as_double(1) - y0), 2e-3);
  EXPECT_LT(std::abs(data->values[6].as_double(2) - z0), 2e-3);

  // servoJ at the controller rate: a 1 s ramp of 0.2 rad on joint 5, then the end held 0.5 s.
  const std::array<double, 6> from = joints(*data);
  const double t_servo = data->values[0].as_double();
  double worst = 0.0;
  int servo_cycles = 0;
  for (;;) {
    const double t = (data ? data->values[0].as_double() : t_servo) - t_servo;
    if (t > 1.5) break;
    std::array<double, 6> q = from;
    q[5] += 0.2 * std::min(t, 1.0);
    ASSERT_TRUE(cycle(3, 3, q));
    if (t > 0.2 && t <= 1.0) worst = std::max(worst, std::abs(data->values[1].as_double(5) - q[5]));
    ++servo_cycles;
  }
  std::printf("[ figures  ] %s ur_rtde-style servoJ: %d cycles, ramp tracking max %.4f rad, end error %.5f rad\n",
              series_name({GetParam(), 0}).c_str(), servo_cycles, worst,
              std::abs(data->values[1].as_double(5) - from[5] - 0.2));
  if (kTimingBoundsHold) {
    EXPECT_GT(servo_cycles, static_cast<int>(1.2 * hz));
    EXPECT_LT(worst, 0.1);  // 0.2 rad/s with the gain-300, lookahead-0.1 lag is 0.02; a stuck joint 0.2
  }
  EXPECT_LT(std::abs(data->values[1].as_double(5) - from[5] - 0.2), 2e-3);
  EXPECT_EQ(data->values[5].as_int32(), 3);

  // stopScript: the program ends by itself.
  for (int i = 0; i < static_cast<int>(2 * hz) && data->values[4].as_uint32() == kRuntimePlaying; ++i) {
    ASSERT_TRUE(cycle(4, 4, home));
  }
  EXPECT_NE(data->values[4].as_uint32(), kRuntimePlaying);
  EXPECT_TRUE(wait_until([&] { return primary.said("rtde_control: stopped by the client"); }));

  // stopScript the other way: the program again (on 30002), ended by the dashboard's stop. The
  // dashboard is connected first, so that the stop follows the last register write at once (a
  // sanitized test thread that paused here let the program's watchdog end it before the stop).
  Connection dashboard{server.port(ServerPort::dashboard)};
  ASSERT_TRUE(dashboard.read_line());  // the greeting
  Connection secondary{server.port(ServerPort::secondary)};
  ASSERT_TRUE(secondary.send(kRtdeControl));
  bool playing = false;
  for (int i = 0; i < static_cast<int>(5 * hz) && !playing; ++i) {
    ASSERT_TRUE(cycle(0, 5, home));
    playing = data->values[4].as_uint32() == kRuntimePlaying;
  }
  ASSERT_TRUE(playing);
  ASSERT_TRUE(dashboard.send("stop\n"));
  const auto answer = dashboard.read_line();
  ASSERT_TRUE(answer);
  EXPECT_EQ(*answer, "Stopped");
  for (int i = 0; i < static_cast<int>(2 * hz) && playing; ++i) {
    ASSERT_TRUE(cycle(0, 5, home));
    playing = data->values[4].as_uint32() == kRuntimePlaying;
  }
  EXPECT_FALSE(playing);
  EXPECT_TRUE(primary.errors().empty()) << primary.errors().front();
}

TEST_P(DriverPrograms, UrRtdeStyleWatchdogStopsTheProgramWhenTheClientStopsWriting) {
  const ControllerSeries series = GetParam();
  const double hz = cycle_hz(series);
  SimServer server{loopback_config(series)};
  server.start();
  RtdeDriver driver{server, hz};
  driver.rtde.start();
  PrimaryLink primary{server.port(ServerPort::primary)};
  auto first = driver.rtde.newest_data(driver.state);
  ASSERT_TRUE(first);
  const std::array<double, 6> home = joints(*first);
  ASSERT_TRUE(driver.send(0, 0, home));
  ASSERT_TRUE(primary.send(kRtdeControl));
  std::optional<ur::RtdeDataPackage> data;
  for (int i = 0; i < static_cast<int>(5 * hz) && !primary.said("rtde_control: ready"); ++i) {
    data = driver.rtde.newest_data(driver.state);
    ASSERT_TRUE(data);
    ASSERT_TRUE(driver.send(0, 0, home));
  }
  ASSERT_TRUE(primary.said("rtde_control: ready"));
  // A speedL stream keeps it running for 0.5 s ...
  for (int i = 0; i < static_cast<int>(0.5 * hz); ++i) {
    data = driver.rtde.newest_data(driver.state);
    ASSERT_TRUE(data);
    ASSERT_EQ(data->values[4].as_uint32(), kRuntimePlaying) << "stopped while fed, cycle " << i;
    ASSERT_TRUE(driver.send(2, 1, {0.02, 0.0, 0.0, 0.0, 0.0, 0.0}));
  }
  // ... then the client goes on reading but writes nothing: at 5 Hz the program stops within
  // 0.2 s of controller time (plus the loopback's slack), and the arm comes to rest.
  const double t_silent = data->values[0].as_double();
  do {
    data = driver.rtde.newest_data(driver.state);
    ASSERT_TRUE(data);
    ASSERT_LT(data->values[0].as_double() - t_silent, 2.0) << "the watchdog never stopped the program";
  } while (data->values[4].as_uint32() == kRuntimePlaying);
  const double stopped_after = data->values[0].as_double() - t_silent;
  std::printf("[ figures  ] %s watchdog at 5 Hz stopped the program %.3f s after the last input\n",
              series_name({GetParam(), 0}).c_str(), stopped_after);
  EXPECT_GE(stopped_after, 0.19);
  EXPECT_TRUE(wait_until([&] { return primary.said("RTDE watchdog: input_int_register_0 not updated at 5 Hz"); }));
  bool at_rest = false;
  for (int i = 0; i < static_cast<int>(2 * hz) && !at_rest; ++i) {
    data = driver.rtde.newest_data(driver.state);
    ASSERT_TRUE(data);
    at_rest = max_difference(joints(*data, 2), {}) < 1e-4;
  }
  EXPECT_TRUE(at_rest);
}

INSTANTIATE_TEST_SUITE_P(BothSeries, DriverPrograms,
                         ::testing::Values(ControllerSeries::cb3, ControllerSeries::e_series), series_name);

}  // namespace
}  // namespace urteleop::sim
