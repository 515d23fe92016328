#pragma once
// The app's embedded simulator: whether `run`/`demo` start one and where its arm begins. Not
// part of teleop (a library session drives whatever robot it is given); the app reads these
// from the same YAML file, under `robot:` (docs/CONFIG.md).

#include "urteleop/kinematics/model.hpp"
#include "urteleop/math/types.hpp"
#include "urteleop/sim/model/contact.hpp"
#include "urteleop/teleop/session_config.hpp"

#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace urteleop::app {

struct SimWiring {
  bool use_sim{false};                           // robot.sim: start the embedded simulator and connect to it
  std::optional<math::JointVector> initial_q{};  // robot.initial_q: the simulated arm's first joints
  sim::ContactEnvironment contact{};             // robot.sim_contact: the `contact:` of that simulator YAML
};

/// The keys under `robot:` that read_sim_wiring reads (teleop's reader accepts and skips them).
inline constexpr std::array<std::string_view, 3> kSimWiringKeys{"sim", "initial_q", "sim_contact"};

/// `base` with robot.sim, robot.initial_q and robot.sim_contact of the YAML text applied;
/// initial_q is checked against `model`'s joint limits; sim_contact names a simulator YAML
/// (relative to `source`'s directory) whose `contact:` the embedded simulator takes. Throws config::ConfigError naming source:line and key.
SimWiring read_sim_wiring(const std::string& yaml_text, const std::string& source, kinematics::ModelId model,
                          SimWiring base);

/// What `run` and `demo` start: the teleoperation session and the simulator wiring beside it.
struct SessionSetup {
  teleop::SessionConfig session{};
  SimWiring sim{};
};

}  // namespace urteleop::app
