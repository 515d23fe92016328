#include "device/openhaptics/touch_device.hpp"

#include "urteleop/device/profiles.hpp"
#include "urteleop/math/filters.hpp"
#include "urteleop/math/lie.hpp"

#include <HD/hd.h>
#include <HDU/hduError.h>

#include <array>
#include <atomic>
#include <cstdio>

namespace urteleop::device {

namespace {

std::string hex(unsigned int code) {
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "0x%04X", code);
  return buffer;
}

/// "what failed: SDK text (HD error 0x...., internal N)".
std::string describe(const std::string& what, const HDErrorInfo& error) {
  const HDstring text = hdGetErrorString(error.errorCode);
  return "touch: " + what + " failed: " + (text != nullptr ? text : "unknown error") + " (HD error " +
         hex(error.errorCode) + ", internal " + std::to_string(error.internalErrorCode) + ")";
}

constexpr double kMillimetre = 1e-3;

}  // namespace

struct TouchDevice::Impl {
  explicit Impl(TouchDevice& owning_device, TouchOptions touch_options)
      : owner(owning_device), options(std::move(touch_options)) {}

  TouchDevice& owner;
  TouchOptions options;
  HHD device{HD_INVALID_HANDLE};
  HDSchedulerHandle servo_handle{0};
  bool scheduled{false};
  bool scheduler_started{false};

  // Servo-thread state (touched only by the servo callback once scheduled).
  std::int64_t start_ns{0};
  std::int64_t previous_ns{0};
  std::int64_t first_tick_ns{0};
  math::Pose previous_pose;
  bool primed{false};
  math::LowPass<3> linear_filter{30.0};
  math::LowPass<3> angular_filter{30.0};

  // Handed from the servo thread to any reader.
  std::atomic<HDerror> servo_error{HD_SUCCESS};
  std::atomic<int> servo_internal_error{0};
  runtime::LatestBox<std::array<double, 3>> written_force;

  /// Throws TouchError when the last HD call failed.
  void check(const std::string& what) const {
    const HDErrorInfo error = hdGetError();
    if (HD_DEVICE_ERROR(error)) throw TouchError(describe(what, error), error.errorCode);
  }

  HDCallbackCode tick() noexcept {
    hdBeginFrame(device);
    std::array<HDdouble, 3> position_mm{};
    std::array<HDdouble, 16> transform{};
    std::array<HDdouble, 3> velocity_mmps{};
    std::array<HDdouble, 3> joints{};
    std::array<HDdouble, 3> gimbal{};
    HDint buttons = 0;
    hdGetDoublev(HD_CURRENT_POSITION, position_mm.data());
    hdGetDoublev(HD_CURRENT_TRANSFORM, transform.data());
    hdGetDoublev(HD_CURRENT_VELOCITY, velocity_mmps.data());
    hdGetDoublev(HD_CURRENT_JOINT_ANGLES, joints.data());
    hdGetDoublev(HD_CURRENT_GIMBAL_ANGLES, gimbal.data());
    hdGetIntegerv(HD_CURRENT_BUTTONS, &buttons);

    const std::int64_t now_ns = steady_now_ns();
    const double since_start_s = static_cast<double>(now_ns - start_ns) * 1e-9;
    if (!primed) first_tick_ns = now_ns;

    // The sample first, so that a force loop computes this tick's force from this tick's pose.
    DeviceSample sample;
    sample.time_s = since_start_s;
    math::HdTransform m{};
    for (std::size_t i = 0; i < m.size(); ++i) m[i] = transform[i];
    sample.pose = math::pose_from_hd_transform(m);
    const double dt_s = primed ? static_cast<double>(now_ns - previous_ns) * 1e-9 : 0.0;
    if (primed && dt_s > 0.0) {
      // Measured dt: the servo loop's real rate jitters.
      const math::Twist raw = math::twist_between(previous_pose, sample.pose, dt_s);
      math::Vec3 linear = raw.linear_mps;
      if (options.sdk_velocity) {
        linear = math::Vec3(velocity_mmps[0], velocity_mmps[1], velocity_mmps[2]) * kMillimetre;
      }
      sample.twist.linear_mps = linear_filter.step(linear, dt_s);
      sample.twist.angular_radps = angular_filter.step(raw.angular_radps, dt_s);
    }
    if ((buttons & HD_DEVICE_BUTTON_1) != 0) sample.buttons |= kButton1;
    if ((buttons & HD_DEVICE_BUTTON_2) != 0) sample.buttons |= kButton2;
    sample.joints_rad = {joints[0], joints[1], joints[2], gimbal[0], gimbal[1], gimbal[2]};
    sample.valid = true;

    // Ramp the force in from the first servo tick, so that enabling output under a standing
    // command does not kick.
    const double output_s = static_cast<double>(now_ns - first_tick_ns) * 1e-9;
    const double ramp = options.force_ramp_s > 0.0 ? min_jerk(output_s / options.force_ramp_s) : 1.0;
    const math::Vec3 force = owner.servo_force(sample, now_ns, dt_s) * ramp;
    const std::array<HDdouble, 3> force_out{force.x(), force.y(), force.z()};
    hdSetDoublev(HD_CURRENT_FORCE, force_out.data());
    hdEndFrame(device);

    const HDErrorInfo error = hdGetError();
    if (HD_DEVICE_ERROR(error)) {
      servo_internal_error.store(error.internalErrorCode);
      servo_error.store(error.errorCode);
      return HD_CALLBACK_DONE;  // the loop is dead: readers see the sample go stale
    }
    written_force.publish(force_out);
    primed = true;
    previous_pose = sample.pose;
    previous_ns = now_ns;
    owner.publish(sample);
    return HD_CALLBACK_CONTINUE;
  }

  static HDCallbackCode HDCALLBACK servo_callback(void* data) { return static_cast<Impl*>(data)->tick(); }

  struct CalibrationQuery {
    HDenum status{HD_CALIBRATION_OK};
  };
  static HDCallbackCode HDCALLBACK calibration_callback(void* data) {
    static_cast<CalibrationQuery*>(data)->status = hdCheckCalibration();
    return HD_CALLBACK_DONE;
  }

  /// Shutdown in the canonical order; safe after a partial start.
  void shutdown() noexcept {
    if (scheduler_started) hdStopScheduler();
    if (scheduled) hdUnschedule(servo_handle);
    if (device != HD_INVALID_HANDLE) hdDisableDevice(device);
    while (HD_DEVICE_ERROR(hdGetError())) {}  // shutdown errors have nowhere to go: drain them
    scheduler_started = false;
    scheduled = false;
    device = HD_INVALID_HANDLE;
  }
};

TouchDevice::TouchDevice(TouchOptions options) : impl_(std::make_unique<Impl>(*this, std::move(options))) {
  caps_.name = "touch" + (impl_->options.device_name.empty() ? "" : ":" + impl_->options.device_name);
  caps_.kind = DeviceKind::absolute;
  caps_.force_output = true;
  caps_.button_count = 2;
  caps_.nominal_rate_hz = 1000.0;
  // Touch figures until the device reports its own in start().
  caps_.max_force_N = 3.3;
  caps_.max_continuous_force_N = 0.88;
  caps_.workspace_min_m = math::Vec3(-0.080, -0.060, -0.035);
  caps_.workspace_max_m = math::Vec3(0.080, 0.060, 0.035);
}

TouchDevice::~TouchDevice() { stop(); }

void TouchDevice::start() {
  Impl& s = *impl_;
  if (s.device != HD_INVALID_HANDLE) return;
  const std::string& name = s.options.device_name;
  try {
    const HHD device = hdInitDevice(name.empty() ? HD_DEFAULT_DEVICE : name.c_str());
    s.check("hdInitDevice(" + (name.empty() ? std::string("default device") : name) + ")");
    s.device = device;

    HDdouble max_force = 0.0;
    HDdouble continuous_force = 0.0;
    std::array<HDdouble, 6> workspace_mm{};
    hdGetDoublev(HD_NOMINAL_MAX_FORCE, &max_force);
    s.check("hdGetDoublev(HD_NOMINAL_MAX_FORCE)");
    hdGetDoublev(HD_NOMINAL_MAX_CONTINUOUS_FORCE, &continuous_force);
    s.check("hdGetDoublev(HD_NOMINAL_MAX_CONTINUOUS_FORCE)");
    hdGetDoublev(HD_USABLE_WORKSPACE_DIMENSIONS, workspace_mm.data());
    s.check("hdGetDoublev(HD_USABLE_WORKSPACE_DIMENSIONS)");
    caps_.max_force_N = max_force;
    caps_.max_continuous_force_N = continuous_force;
    caps_.workspace_min_m = math::Vec3(workspace_mm[0], workspace_mm[1], workspace_mm[2]) * kMillimetre;
    caps_.workspace_max_m = math::Vec3(workspace_mm[3], workspace_mm[4], workspace_mm[5]) * kMillimetre;
    if (const HDstring model = hdGetString(HD_DEVICE_MODEL_TYPE); model != nullptr) {
      caps_.name = "touch:" + std::string(model);
    }
    s.check("hdGetString(HD_DEVICE_MODEL_TYPE)");

    hdEnable(HD_FORCE_OUTPUT);
    s.check("hdEnable(HD_FORCE_OUTPUT)");

    s.linear_filter = math::LowPass<3>(s.options.velocity_cutoff_hz);
    s.angular_filter = math::LowPass<3>(s.options.velocity_cutoff_hz);
    s.primed = false;
    s.servo_error.store(HD_SUCCESS);
    s.start_ns = steady_now_ns();
    s.previous_ns = s.start_ns;
    s.servo_handle = hdScheduleAsynchronous(&Impl::servo_callback, &s, HD_MAX_SCHEDULER_PRIORITY);
    s.check("hdScheduleAsynchronous(servo loop)");
    s.scheduled = true;

    hdStartScheduler();
    s.check("hdStartScheduler");
    s.scheduler_started = true;

    Impl::CalibrationQuery query;
    hdScheduleSynchronous(&Impl::calibration_callback, &query, HD_MIN_SCHEDULER_PRIORITY);
    s.check("hdCheckCalibration");
    if (query.status == HD_CALIBRATION_NEEDS_UPDATE && s.options.auto_calibrate) {
      HDint styles = 0;
      hdGetIntegerv(HD_CALIBRATION_STYLE, &styles);
      s.check("hdGetIntegerv(HD_CALIBRATION_STYLE)");
      const auto supported = static_cast<HDenum>(styles);
      const HDenum style = (supported & HD_CALIBRATION_AUTO) != 0      ? HD_CALIBRATION_AUTO
                           : (supported & HD_CALIBRATION_INKWELL) != 0 ? HD_CALIBRATION_INKWELL
                                                                       : HD_CALIBRATION_ENCODER_RESET;
      hdUpdateCalibration(style);
      s.check("hdUpdateCalibration");
      hdScheduleSynchronous(&Impl::calibration_callback, &query, HD_MIN_SCHEDULER_PRIORITY);
      s.check("hdCheckCalibration");
    }
    if (query.status == HD_CALIBRATION_NEEDS_MANUAL_INPUT) {
      throw TouchError(
          "touch: calibration needed: put the stylus in its inkwell (or move it "
          "through its range) and start again",
          0);
    }
    if (query.status == HD_CALIBRATION_NEEDS_UPDATE) {
      throw TouchError(
          "touch: calibration needed: the device asks for a calibration update "
          "(auto_calibrate is off)",
          0);
    }
  } catch (...) {
    s.shutdown();
    throw;
  }
}

void TouchDevice::stop() { impl_->shutdown(); }

bool TouchDevice::servo_alive() const {
  const Impl& s = *impl_;
  if (!s.scheduled || !s.scheduler_started) return false;
  return hdWaitForCompletion(s.servo_handle, HD_WAIT_CHECK_STATUS) != HD_FALSE;
}

std::string TouchDevice::fault() const {
  const Impl& s = *impl_;
  const HDerror code = s.servo_error.load();
  if (code != HD_SUCCESS) {
    return describe("servo loop", HDErrorInfo{code, s.servo_internal_error.load(), s.device});
  }
  if (s.scheduled && s.scheduler_started && !servo_alive()) {
    return "touch: the servo loop is no longer scheduled (scheduler stopped)";
  }
  return {};
}

math::Vec3 TouchDevice::written_force_N() const {
  std::array<double, 3> force{};
  if (impl_->written_force.read(force) == 0) return math::Vec3::Zero();
  return {force[0], force[1], force[2]};
}

}  // namespace urteleop::device
