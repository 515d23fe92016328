#include "urteleop/sim/server/in_process_link.hpp"

#include "sim/server/state_packets.hpp"
#include "urteleop/runtime/clock.hpp"
#include "urteleop/ur/script.hpp"

#include <span>
#include <stdexcept>

namespace urteleop::sim {

InProcessLink::InProcessLink(SimController& controller, ur::RealtimeLayout layout)
    : controller_(&controller), layout_(layout) {
  if (ur::realtime_packet_length(layout) > packet_.size()) {
    throw std::invalid_argument("InProcessLink: realtime layout longer than its buffer");
  }
}

bool InProcessLink::latest(ur::RobotState& out) const noexcept {
  if (state_.sequence != 0) out = state_;
  return connected_ && !frozen_ && state_.sequence != 0;
}

ur::SendResult InProcessLink::send(const ur::Command& command) noexcept {
  ur::SendResult result;
  if (!connected_) {
    result.status = ur::SendStatus::not_connected;
    return result;
  }
  ur::ScriptBuffer buffer;
  if (const auto error = ur::format_script(command, buffer)) {
    result.status = ur::SendStatus::invalid_command;
    result.script_error = *error;
    return result;
  }
  try {
    controller_->submit_script(buffer.view());
  } catch (...) {
    result.status = ur::SendStatus::io_error;
    return result;
  }
  ++scripts_sent_;
  result.status = ur::SendStatus::sent;
  return result;
}

void InProcessLink::step() {
  controller_->step();
  if (frozen_ || !connected_) return;
  const ur::RealtimeState packet_state = detail::realtime_state_of(controller_->state());
  const auto written = ur::encode_realtime(packet_state, layout_, packet_);
  ur::RealtimeState decoded;
  if (!written || !ur::decode_realtime(std::span<const std::uint8_t>(packet_.data(), *written), decoded)) {
    throw std::logic_error("InProcessLink: the simulator's realtime packet does not decode");
  }
  const std::uint64_t sequence = state_.sequence + 1;
  ur::fill_from_realtime(decoded, state_);
  state_.receive_time_ns = runtime::s_to_ns(controller_->state().time_s);
  state_.sequence = sequence;
}

}  // namespace urteleop::sim
