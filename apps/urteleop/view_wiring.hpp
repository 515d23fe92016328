#pragma once
// The live view as `run`, `demo` and `view` start it: the --view [PORT] and --view-host
// options, and a ViewServer fed from the session's status snapshots (docs/VIEW.md).

#include "urteleop/runtime/latest_box.hpp"
#include "urteleop/sim/model/contact.hpp"
#include "urteleop/teleop/realtime_session.hpp"
#include "urteleop/teleop/session_config.hpp"
#include "urteleop/view/frames.hpp"
#include "urteleop/view/server.hpp"

#include <CLI/CLI.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace urteleop::app {

struct ViewCliOptions {
  std::optional<std::string> port;  // --view [PORT]: given without a value means 0
  std::string host{};               // --view-host
};

/// Adds --view [PORT] and --view-host HOST; `required`: the port option is --view-port and the
/// view always runs (the `view` command).
void add_view_options(CLI::App& app, ViewCliOptions& options, bool always);

/// The server's configuration when the view was asked for (or `always`); throws UsageError for
/// a bad port or a --view-host without --view.
std::optional<view::ServerConfig> resolve_view(const ViewCliOptions& options, bool always = false);

/// A view server that reads `box` (published by the control thread) on its own thread.
std::unique_ptr<view::ViewServer> start_snapshot_view(const view::ServerConfig& config, view::HelloInfo hello,
                                                      const runtime::LatestBox<teleop::StatusSnapshot>& box,
                                                      view::FrameExtras extras = {});

/// The view's shapes of a simulator's contact environment (base frame).
std::vector<view::ContactShape> contact_shapes(const sim::ContactEnvironment& environment);

/// The hello of a teleoperation session (limits, workspace and the target filter's jerk limit
/// from its configuration; `contact`: the embedded simulator's surfaces, none for a real robot).
view::HelloInfo live_hello(const teleop::SessionConfig& config, const kinematics::Kinematics& kinematics,
                           std::string source, const sim::ContactEnvironment& contact = {});

/// Says where the view is on stderr (always, also in JSON mode: a script needs the address).
void announce_view(const char* command, const view::ViewServer& server);

}  // namespace urteleop::app
