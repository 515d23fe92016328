// The OpenHaptics backend's own source against the test-only HD API stand-in (hd_standin/).

#include "device/openhaptics/touch_device.hpp"
#include "hd_standin/standin_control.hpp"

#include "urteleop/device/force_feedback.hpp"

#include "urteleop/math/lie.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>

namespace urteleop::device {
namespace {

std::shared_ptr<const ScriptedOperator> shared_operator(const std::string& text) {
  const DeviceSpec spec = parse_device_spec("scripted:" + text);
  ParamReader params(spec.text, spec.params);
  auto op = std::make_shared<ScriptedOperator>(spec.argument, params);
  params.finish();
  return op;
}

std::string start_error(TouchDevice& device) {
  try {
    device.start();
  } catch (const TouchError& e) {
    return e.what();
  }
  return "no error";
}

void wait_for_sample(const InputDevice& device) {
  DeviceSample s;
  while (device.read(s) == ReadStatus::no_sample) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

class Touch : public ::testing::Test {
 protected:
  void SetUp() override { hd_standin::reset(); }
  void TearDown() override { hd_standin::reset(); }
};

// Two seconds at the stand-in's 1 kHz: pose, buttons and force make the round trip.
TEST_F(Touch, RunsAgainstTheStandInAndRoundTripsPoseButtonsAndForce) {
  const auto op =
      shared_operator("figure8,amplitude=0.05,frequency=0.5,duration=4,clutch=0.4-0.9+1.3-1.6,button2=1-1.2");
  hd_standin::drive_with(op);
  TouchOptions options;
  options.force_ramp_s = 0.5;
  TouchDevice device(options);
  EXPECT_TRUE(device.caps().force_output);
  device.set_force(math::Vec3(1.0, 0.0, 0.0));  // standing command before start: ramped in
  device.start();
  EXPECT_EQ(device.caps().max_force_N, hd_standin::max_force_N());
  EXPECT_NEAR(device.caps().workspace_max_m.x(), 0.080, 1e-15);

  std::vector<DeviceSample> samples;
  samples.reserve(8000);
  const auto begin = std::chrono::steady_clock::now();
  bool raised = false;
  std::uint64_t last = 0;
  while (std::chrono::steady_clock::now() - begin < std::chrono::milliseconds(2200)) {
    if (!raised && std::chrono::steady_clock::now() - begin > std::chrono::milliseconds(1200)) {
      device.set_force(math::Vec3(0.0, 0.0, -8.0));  // beyond the device's limit
      raised = true;
    }
    DeviceSample s;
    if (device.read(s) == ReadStatus::fresh && s.sequence != last) {
      samples.push_back(s);
      last = s.sequence;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(250));
  }
  EXPECT_TRUE(device.servo_alive());
  EXPECT_EQ(device.fault(), "");
  const math::Vec3 written = device.written_force_N();
  device.stop();

  const std::vector<hd_standin::FrameRecord> frames = hd_standin::frames();
  const std::vector<hd_standin::ForceRecord> forces = hd_standin::forces();
  const double span_s = frames.back().t_s - frames.front().t_s;
  EXPECT_GE(span_s, 2.0);
  const double rate_hz = static_cast<double>(frames.size() - 1) / span_s;
  EXPECT_GT(rate_hz, 800.0);  // ≈ 1 kHz; generous, the machine is shared
  EXPECT_LT(rate_hz, 1200.0);
  ASSERT_GT(samples.size(), 500U);

  // Pose and buttons: every sample the backend delivered is a frame the stand-in served.
  bool saw[4] = {false, false, false, false};
  for (const DeviceSample& s : samples) {
    // The stand-in's synthetic joint 1 carries the frame's scheduler time.
    const auto match = std::find_if(frames.begin(), frames.end(),
                                    [&](const hd_standin::FrameRecord& f) { return f.t_s == s.joints_rad[0]; });
    ASSERT_NE(match, frames.end()) << "sample at " << s.time_s << " matches no served frame";
    EXPECT_EQ(static_cast<double>(match->tick), s.joints_rad[1]);
    const TrajectoryPoint ideal = op->profile().at(match->t_s);
    EXPECT_LT((ideal.pose.position_m - s.pose.position_m).norm(), 1e-12);
    EXPECT_LT(math::rotation_distance(ideal.pose.rotation, s.pose.rotation), 1e-9);
    EXPECT_EQ(s.buttons, op->buttons_at(match->t_s));
    EXPECT_NEAR(s.joints_rad[3], math::rotation_vector(ideal.pose.rotation).x(), 1e-12);
    saw[s.buttons & 3U] = true;
  }
  EXPECT_TRUE(saw[0] && saw[1] && saw[2]);
  // The differentiated twist follows the ideal one (filtered: generous).
  const DeviceSample& mid = samples[samples.size() / 2];
  EXPECT_LT((mid.twist.linear_mps - op->profile().at(mid.time_s).twist.linear_mps).norm(), 0.05);

  // Force: what the backend wrote is what the stand-in saw; ramped in, then saturated.
  ASSERT_GT(forces.size(), 1500U);
  for (const auto& f : forces) {
    EXPECT_LE(math::Vec3(f.force_N[0], f.force_N[1], f.force_N[2]).norm(), hd_standin::max_force_N() + 1e-12);
  }
  EXPECT_EQ(forces.front().force_N[0], 0.0);  // the ramp starts from zero at the first tick
  double previous = 0.0;
  for (const auto& f : forces) {
    if (f.t_s > 0.5) break;
    EXPECT_GE(f.force_N[0], previous - 1e-12);  // rising monotonically
    previous = f.force_N[0];
  }
  const auto at_one_second = std::find_if(forces.begin(), forces.end(), [](const auto& f) { return f.t_s > 0.9; });
  ASSERT_NE(at_one_second, forces.end());
  EXPECT_NEAR(at_one_second->force_N[0], 1.0, 1e-12);  // fully ramped
  const auto& final_force = forces.back().force_N;
  EXPECT_NEAR(final_force[2], -hd_standin::max_force_N(), 1e-12);  // saturated at the limit
  EXPECT_NEAR(final_force[0], 0.0, 1e-15);
  EXPECT_NEAR(written.z(), -hd_standin::max_force_N(), 1e-12);

  // The canonical order, and a clean shutdown.
  const std::vector<std::string> calls = hd_standin::calls();
  const std::vector<std::string> expected{"hdInitDevice",
                                          "hdEnable(HD_FORCE_OUTPUT)",
                                          "hdScheduleAsynchronous(max priority)",
                                          "hdStartScheduler",
                                          "hdCheckCalibration",
                                          "hdStopScheduler",
                                          "hdUnschedule",
                                          "hdDisableDevice"};
  EXPECT_EQ(calls, expected);
  EXPECT_FALSE(hd_standin::device_initialised());
  EXPECT_FALSE(hd_standin::scheduler_running());
  EXPECT_EQ(hd_standin::scheduled_callbacks(), 0U);
}

TEST_F(Touch, InitFailureCarriesTheSdkErrorText) {
  hd_standin::fail_next_init(HD_COMM_ERROR);
  TouchDevice device({});
  const std::string message = start_error(device);
  EXPECT_NE(message.find("hdInitDevice"), std::string::npos) << message;
  EXPECT_NE(message.find(hdGetErrorString(HD_COMM_ERROR)), std::string::npos) << message;
  EXPECT_FALSE(hd_standin::scheduler_running());
}

TEST_F(Touch, DeviceNotFound) {
  TouchOptions options;
  options.device_name = "Right Touch";
  TouchDevice device(options);
  const std::string message = start_error(device);
  EXPECT_NE(message.find("Right Touch"), std::string::npos) << message;
  EXPECT_NE(message.find(hdGetErrorString(HD_DEVICE_FAULT)), std::string::npos) << message;
}

TEST_F(Touch, CalibrationNeededStopsCleanly) {
  hd_standin::set_calibration(HD_CALIBRATION_NEEDS_MANUAL_INPUT, HD_CALIBRATION_INKWELL);
  TouchDevice device({});
  const std::string message = start_error(device);
  EXPECT_NE(message.find("calibration needed"), std::string::npos) << message;
  EXPECT_FALSE(hd_standin::device_initialised());
  EXPECT_FALSE(hd_standin::scheduler_running());
  EXPECT_EQ(hd_standin::scheduled_callbacks(), 0U);
}

TEST_F(Touch, CalibrationUpdateIsAutomatic) {
  hd_standin::set_calibration(HD_CALIBRATION_NEEDS_UPDATE, HD_CALIBRATION_ENCODER_RESET);
  hd_standin::drive_with(shared_operator("line"));
  TouchDevice device({});
  device.start();
  const std::vector<std::string> calls = hd_standin::calls();
  EXPECT_NE(std::find(calls.begin(), calls.end(), "hdUpdateCalibration"), calls.end());
  device.stop();
}

TEST_F(Touch, ServoErrorEndsTheLoopWithTheSdkText) {
  hd_standin::drive_with(shared_operator("line"));
  TouchDevice device({});
  device.start();
  wait_for_sample(device);
  hd_standin::inject_servo_error(HD_COMM_ERROR);
  while (device.servo_alive()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_NE(device.fault().find(hdGetErrorString(HD_COMM_ERROR)), std::string::npos) << device.fault();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  DeviceSample s;
  EXPECT_EQ(device.read(s), ReadStatus::stale);
  device.stop();
}

TEST_F(Touch, DeadSchedulerIsDetected) {
  hd_standin::drive_with(shared_operator("line"));
  TouchDevice device({});
  device.start();
  wait_for_sample(device);
  EXPECT_TRUE(device.servo_alive());
  hd_standin::kill_scheduler();
  EXPECT_FALSE(device.servo_alive());
  EXPECT_NE(device.fault().find("scheduler stopped"), std::string::npos) << device.fault();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  DeviceSample s;
  EXPECT_EQ(device.read(s), ReadStatus::stale);
  device.stop();
}

TEST_F(Touch, NonFiniteForceIsRefused) {
  TouchDevice device({});
  EXPECT_FALSE(device.set_force(math::Vec3(0.0, NAN, 0.0)));
  EXPECT_EQ(device.commanded_force_N(), math::Vec3::Zero());
  EXPECT_TRUE(device.set_force(math::Vec3(10.0, 0.0, 0.0)));
  EXPECT_NEAR(device.commanded_force_N().x(), device.caps().max_force_N, 1e-15);
}

/// Publishes a cue every 8 ms (as a 125 Hz control cycle does) until told to stop.
class TouchCuePublisher {
 public:
  TouchCuePublisher(ForceLoop& loop, double wall_x_m) : loop_(loop), wall_x_m_(wall_x_m) {
    thread_ = std::thread([this] { run(); });
  }
  ~TouchCuePublisher() { stop(); }
  void set_fault(bool fault) { fault_.store(fault); }
  void stop() {
    running_.store(false);
    if (thread_.joinable()) thread_.join();
  }

 private:
  void run() {
    while (running_.load()) {
      ForceCue cue;
      cue.engaged = true;
      cue.fault = fault_.load();
      cue.produced_ns = steady_now_ns();
      cue.workspace_max_m = {wall_x_m_, 1.0, 1.0};
      cue.workspace_min_m = {-1.0, -1.0, -1.0};
      loop_.publish_cue(cue);
      std::this_thread::sleep_for(std::chrono::milliseconds(8));
    }
  }
  ForceLoop& loop_;
  double wall_x_m_;
  std::atomic<bool> running_{true};
  std::atomic<bool> fault_{false};
  std::thread thread_;
};

/// The frames' forces from scheduler time `from_s` on.
std::vector<hd_standin::ForceRecord> touch_forces_after(double from_s) {
  std::vector<hd_standin::ForceRecord> out;
  for (const auto& f : hd_standin::forces())
    if (f.t_s >= from_s) out.push_back(f);
  return out;
}

// The operator moves along +x through a virtual wall at x = 20 mm. Every servo tick writes the
// loop's force to HD_CURRENT_FORCE: zero inside, pushing back along -x (device frame, N) beyond
// the wall, never above the peak nor above the continuous force once the peak budget is spent;
// zero within a tick or two of a fault and once the cues stop (stale).
TEST_F(Touch, TheForceLoopRunsOnTheServoTickWithinTheLimitsAndZeroOnFault) {
  const auto op = shared_operator("line,duration=2,clutch=always");  // 0.27 m along +x in 2 s
  hd_standin::drive_with(op);
  TouchOptions options;
  options.force_ramp_s = 0.0;
  TouchDevice device(options);
  ForceFeedbackConfig config;
  config.stale_after_s = 0.05;
  ForceLoop loop(config);
  ASSERT_TRUE(device.set_force_loop(&loop));
  TouchCuePublisher cues(loop, 0.02);
  device.start();
  // Until the hand is 40 mm beyond the wall (about 1.2 s), then a fault, then silence.
  const auto begin = std::chrono::steady_clock::now();
  const auto since = [&] { return std::chrono::steady_clock::now() - begin; };
  while (since() < std::chrono::milliseconds(1200)) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  const double fault_at_s = hd_standin::frames().back().t_s;
  cues.set_fault(true);
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  cues.set_fault(false);
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  const double silence_at_s = hd_standin::frames().back().t_s;
  cues.stop();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  device.stop();

  const std::vector<hd_standin::ForceRecord> all = touch_forces_after(0.0);
  ASSERT_GT(all.size(), 400U);  // about 1.7 s of ticks; generous for a loaded machine or a sanitizer
  const ForceFeedbackConfig& c = loop.config();
  const double ramp_s = (c.peak_force_n - c.continuous_force_n) / c.rate_limit_nps;
  std::size_t pushing = 0;
  double above_continuous_s = 0.0;
  double previous_t = 0.0;
  for (const auto& f : all) {
    const math::Vec3 force(f.force_N[0], f.force_N[1], f.force_N[2]);
    const double x = op->profile().at(f.t_s).pose.position_m.x();
    ASSERT_LE(force.norm(), c.peak_force_n + 1e-12) << "t " << f.t_s;
    EXPECT_EQ(force.y(), 0.0);
    EXPECT_EQ(force.z(), 0.0);
    if (f.t_s < fault_at_s) {
      if (x < 0.0195) {
        EXPECT_EQ(force.x(), 0.0) << "inside the box at t " << f.t_s;
      }
      EXPECT_LE(force.x(), 0.0) << "never pulls out of the box";
      if (force.x() < -0.1) ++pushing;
      above_continuous_s =
          force.norm() > c.continuous_force_n + 1e-12 ? above_continuous_s + (f.t_s - previous_t) : 0.0;
      EXPECT_LE(above_continuous_s, c.peak_time_s + ramp_s + 0.01);
    }
    previous_t = f.t_s;
  }
  EXPECT_GT(pushing, 200U) << "the wall was felt";
  // Zero at once on a fault: from the first tick after the cue carried it (published every
  // 8 ms; 50 ms allowed on a loaded machine), until it was cleared.
  for (const auto& f : touch_forces_after(fault_at_s + 0.05)) {
    if (f.t_s > fault_at_s + 0.14) break;
    EXPECT_EQ(f.force_N[0], 0.0) << "t " << f.t_s;
  }
  // Back after the fault (the hand is still beyond the wall), then zero once the cues go stale.
  const auto after_fault = touch_forces_after(fault_at_s + 0.2);
  ASSERT_FALSE(after_fault.empty());
  EXPECT_LT(after_fault.front().force_N[0], -0.1);
  for (const auto& f : touch_forces_after(silence_at_s + c.stale_after_s + 0.05)) EXPECT_EQ(f.force_N[0], 0.0);
  EXPECT_GT(loop.report().ticks, 400U);
}

TEST_F(Touch, ADeviceWithoutForceOutputRefusesAForceLoop) {
  ForceLoop loop(ForceFeedbackConfig{});
  const std::unique_ptr<InputDevice> device = make_device(parse_device_spec("scripted:line"));
  EXPECT_FALSE(device->caps().force_output);
  EXPECT_FALSE(device->set_force_loop(&loop));
}

}  // namespace
}  // namespace urteleop::device
