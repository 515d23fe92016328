// Primary decoders on arbitrary bytes; a ROBOT_STATE that decodes re-encodes byte for byte with
// its own generation (one per packet: sub-package layouts follow the robot mode data length;
// unknown sub-packages and longer tails are kept opaque); a ROBOT_MESSAGE re-encodes byte for
// byte.

#include "urteleop/ur/primary.hpp"

#include <array>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>

using namespace urteleop::ur;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Bytes input{data, size};
  static auto state = std::make_unique<RobotStatePacket>();
  static std::array<std::uint8_t, 70000> out{};
  if (decode_robot_state(input, *state).ok()) {
    // Compared as bytes, not with ==: a NaN field is never equal to itself.
    const auto n = encode_robot_state(*state, state->version, out);
    if (!n.ok() || *n != size || std::memcmp(out.data(), data, size) != 0) std::abort();
  }
  RobotMessage message;
  if (decode_robot_message(input, message).ok()) {
    const auto n = encode_robot_message(message, out);
    if (!n.ok() || *n != size || std::memcmp(out.data(), data, size) != 0) std::abort();
  }
  return 0;
}
