// urteleop run: teleoperate a real or simulated robot from a real or scripted device.

#include "command.hpp"
#include "session_options.hpp"

#include <cstdio>
#include <memory>

namespace urteleop::app {
namespace {

Runner setup_run(CLI::App& top) {
  auto options = std::make_shared<SessionOptions>();
  CLI::App* run = top.add_subcommand("run", "teleoperate a real or simulated robot (Ctrl-C stops the arm and exits)");
  add_session_options(*run, *options, true);
  return [options]() {
    const SessionSetup setup = resolve_session(*options, {});
    if (!setup.sim.use_sim && !options->robot && options->config_file.empty()) {
      throw UsageError("say which robot: --robot HOST, --sim, or --config FILE");
    }
    const SessionOutput output{!options->json, options->json, "run", resolve_view(options->view)};
    const SessionReport report = run_session(setup, output, install_stop_signals());
    if (options->json) {
      std::printf("%s\n", summary_json(report).dump(2).c_str());
    } else {
      std::printf("%s", summary_text(report).c_str());
    }
    return session_exit_status(report);
  };
}

const CommandRegistration kRunRegistration{60, &setup_run};

}  // namespace
}  // namespace urteleop::app
