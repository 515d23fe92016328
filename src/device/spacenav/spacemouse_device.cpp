// SpaceMouse backend through libspnav / spacenavd. The event-to-sample logic lives in
// src/device/spacemouse.cpp (tested without the daemon); this file only moves events from the
// daemon's socket into it, on the device's own thread.

#include "device/backends.hpp"
#include "urteleop/device/spacemouse.hpp"
#include "urteleop/runtime/realtime.hpp"

#include <spnav.h>

#include <poll.h>

#include <atomic>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

namespace urteleop::device {

namespace {

constexpr const char* kNoDaemon =
    "cannot connect to spacenavd (spnav_open failed): is the daemon running and the "
    "SpaceMouse plugged in?";

class SpaceMouseDevice final : public InputDevice {
 public:
  explicit SpaceMouseDevice(const SpaceMouseConfig& config) : config_(config) { caps_ = spacemouse_caps(config); }
  ~SpaceMouseDevice() override { stop(); }

  void start() override {
    if (running_.load()) return;
    if (spnav_open() == -1) throw std::runtime_error(std::string("spacemouse: ") + kNoDaemon);
    running_.store(true);
    thread_ = std::thread([this] {
      runtime::enter_io_thread(runtime::IoThread::device);
      run();
    });
  }

  void stop() override {
    running_.store(false);
    if (thread_.joinable()) {
      thread_.join();
      spnav_close();
    }
  }

  std::string fault() const override {
    std::lock_guard<std::mutex> lock(fault_mutex_);
    return fault_;
  }

 private:
  void run() noexcept {
    const std::int64_t start_ns = steady_now_ns();
    const auto now_s = [start_ns] { return static_cast<double>(steady_now_ns() - start_ns) * 1e-9; };
    const int period_ms = std::max(1, static_cast<int>(1000.0 / config_.rate_hz));
    SpaceMouseState state;
    pollfd fd{spnav_fd(), POLLIN, 0};
    while (running_.load(std::memory_order_relaxed)) {
      fd.revents = 0;
      const int ready = ::poll(&fd, 1, period_ms);
      if (ready > 0 && (fd.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0) {
        set_fault("spacenavd closed the connection");
        return;  // no more samples: read() turns stale
      }
      spnav_event raw{};
      while (spnav_poll_event(&raw) != 0) {
        SpaceMouseEvent event;
        event.time_s = now_s();
        if (raw.type == SPNAV_EVENT_MOTION) {
          event.type = SpaceMouseEvent::Type::motion;
          event.axes = {raw.motion.x, raw.motion.y, raw.motion.z, raw.motion.rx, raw.motion.ry, raw.motion.rz};
        } else if (raw.type == SPNAV_EVENT_BUTTON) {
          event.type = SpaceMouseEvent::Type::button;
          event.button = raw.button.bnum;
          event.press = raw.button.press != 0;
        } else {
          continue;
        }
        apply_event(state, event);
      }
      publish(spacemouse_sample(config_, state, now_s()));
    }
  }

  void set_fault(std::string text) {
    std::lock_guard<std::mutex> lock(fault_mutex_);
    fault_ = std::move(text);
  }

  SpaceMouseConfig config_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  mutable std::mutex fault_mutex_;
  std::string fault_;
};

}  // namespace

bool spacemouse_backend_built() { return true; }

std::unique_ptr<InputDevice> make_spacemouse_device(const DeviceSpec& spec) {
  ParamReader params(spec.text, spec.params);
  const SpaceMouseConfig config = parse_spacemouse_config(params);
  params.finish();
  return std::make_unique<SpaceMouseDevice>(config);
}

DeviceProbe probe_spacemouse() {
  DeviceProbe probe{"spacemouse", true, false, {}};
  if (spnav_open() == -1) {
    probe.detail = kNoDaemon;
    return probe;
  }
  char name[256] = {};
  probe.found = true;
  probe.detail = spnav_dev_name(name, sizeof name) > 0 ? std::string(name) : "spacenavd reachable";
  spnav_close();
  return probe;
}

}  // namespace urteleop::device
