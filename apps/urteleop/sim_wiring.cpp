#include "sim_wiring.hpp"

#include "urteleop/config/config_error.hpp"
#include "urteleop/config/yaml_reader.hpp"
#include "urteleop/sim/server/server_config.hpp"

#include <filesystem>

#include <cstdio>

namespace urteleop::app {

namespace {

std::string short_number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", v);
  return buffer;
}

}  // namespace

SimWiring read_sim_wiring(const std::string& yaml_text, const std::string& source, kinematics::ModelId model_id,
                          SimWiring base) {
  const YAML::Node root = config::YamlReader::load_text(yaml_text, source);
  const config::YamlReader r(source);
  try {
    // The shape of the file (robot a mapping, each key once) is teleop's reader's to check.
    if (!root.IsMap() || !root["robot"] || !root["robot"].IsMap()) return base;
    const YAML::Node n = root["robot"];
    if (n["sim"]) base.use_sim = r.boolean(n["sim"], "robot.sim");
    if (n["initial_q"]) {
      base.initial_q = r.numbers<6>(n["initial_q"], "robot.initial_q");
      // Against the model the file names (whatever the key order), or the default.
      const kinematics::RobotModel& model = kinematics::model(model_id);
      for (std::size_t i = 0; i < 6; ++i) {
        const double q = (*base.initial_q)[i];
        if (q < model.q_min_rad[i] || q > model.q_max_rad[i]) {
          r.fail(n["initial_q"][i], "robot.initial_q[" + std::to_string(i) + "]",
                 "joint " + std::to_string(i + 1) + " at " + short_number(q) + " rad is outside the " +
                     std::string(model.name) + "'s limits [" + short_number(model.q_min_rad[i]) + ", " +
                     short_number(model.q_max_rad[i]) + "]");
        }
      }
    }
    if (n["sim_contact"]) {
      std::filesystem::path file(r.text(n["sim_contact"], "robot.sim_contact"));
      if (file.is_relative()) file = std::filesystem::path(source).parent_path() / file;
      try {
        base.contact = sim::load_server_config(file).controller.contact;
      } catch (const std::exception& e) {
        r.fail(n["sim_contact"], "robot.sim_contact", e.what());
      }
    }
  } catch (const YAML::Exception& e) {
    const std::string line = e.mark.line >= 0 ? ":" + std::to_string(e.mark.line + 1) : "";
    throw config::ConfigError(source + line + ": " + e.msg);
  }
  return base;
}

}  // namespace urteleop::app
