#pragma once
// A protocol-2 RTDE client over loopback as a driver uses one (output recipes, input recipes,
// start, data both ways), for the server tests that run programs against RTDE registers.

#include "server_test_client.hpp"

#include "urteleop/ur/rtde.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace urteleop::sim::testing {

/// The recipe a setup reply describes (empty, and the test failed, when its types do not parse).
inline ur::RtdeRecipe recipe_of(const ur::RtdeSetupReply& reply) {
  auto recipe = ur::recipe_from_types(reply.recipe_id, reply.types);
  EXPECT_TRUE(recipe.ok()) << reply.types;
  return recipe.ok() ? *recipe : ur::RtdeRecipe{};
}

class RtdeTestClient {
 public:
  explicit RtdeTestClient(std::uint16_t port) : c_{port} {
    std::array<std::uint8_t, 16> b{};
    send(b, ur::encode_request_protocol_version(2, b));
    reply();
  }

  /// The setup reply; its `types` view stays valid until the next setup.
  ur::RtdeSetupReply setup_outputs(std::string_view names, double hz = 500.0) {
    std::array<std::uint8_t, 8192> b{};
    send(b, ur::encode_setup_outputs({hz, names}, 2, b));
    return decode_setup(ur::RtdeMessageType::setup_outputs);
  }
  ur::RtdeSetupReply setup_inputs(std::string_view names) {
    std::array<std::uint8_t, 8192> b{};
    send(b, ur::encode_setup_inputs(names, b));
    return decode_setup(ur::RtdeMessageType::setup_inputs);
  }
  void start() {
    std::array<std::uint8_t, 16> b{};
    send(b, ur::encode_empty_request(ur::RtdeMessageType::start, b));
    reply();
  }
  /// False when the package does not encode or the send fails.
  bool send_data(const ur::RtdeRecipe& recipe, const ur::RtdeDataPackage& values) {
    std::array<std::uint8_t, 1024> b{};
    return send(b, ur::encode_data_package(recipe, values, 2, b));
  }
  /// The next output package in arrival order, decoded by `recipe`.
  std::optional<ur::RtdeDataPackage> next_data(const ur::RtdeRecipe& recipe) {
    for (int i = 0; i < 100; ++i) {
      auto p = c_.read_packet(2);
      if (!p) return std::nullopt;
      if ((*p)[2] == 'U') return decoded(*p, recipe);
    }
    return std::nullopt;
  }
  /// The newest output package: what has queued up is skipped, as a driver that fell behind on a
  /// loaded machine answers the latest state, not a backlog.
  std::optional<ur::RtdeDataPackage> newest_data(const ur::RtdeRecipe& recipe) {
    std::optional<std::vector<std::uint8_t>> newest;
    while (auto p = c_.read_packet(2, 0)) {
      if ((*p)[2] == 'U') newest = std::move(p);
    }
    if (newest) return decoded(*newest, recipe);
    return next_data(recipe);
  }

 private:
  static std::optional<ur::RtdeDataPackage> decoded(const std::vector<std::uint8_t>& packet,
                                                    const ur::RtdeRecipe& recipe) {
    ur::RtdeDataPackage data{};
    if (!ur::decode_data_package(packet, recipe, 2, data).ok()) return std::nullopt;
    return data;
  }
  template <std::size_t N>
  bool send(const std::array<std::uint8_t, N>& b, const ur::Result<std::size_t>& n) {
    EXPECT_TRUE(n.ok());
    return n.ok() && c_.send(std::string_view{reinterpret_cast<const char*>(b.data()), *n});
  }
  std::vector<std::uint8_t> reply() {
    for (int i = 0; i < 10000; ++i) {
      auto p = c_.read_packet(2);
      if (!p) return {};
      if ((*p)[2] != 'U' && (*p)[2] != 'M') return *p;
    }
    return {};
  }
  ur::RtdeSetupReply decode_setup(ur::RtdeMessageType type) {
    last_ = reply();
    const auto decoded = ur::decode_setup_reply(last_, type, 2);
    EXPECT_TRUE(decoded.ok());
    if (!decoded.ok()) return {};
    types_ = std::string(decoded->types);
    return {decoded->recipe_id, types_};
  }

  Connection c_;
  std::vector<std::uint8_t> last_{};
  std::string types_{};
};

}  // namespace urteleop::sim::testing
