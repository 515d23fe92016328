#include "view_wiring.hpp"

#include "args.hpp"
#include "command.hpp"

#include <charconv>
#include <cstdio>

namespace urteleop::app {

void add_view_options(CLI::App& app, ViewCliOptions& o, bool always) {
  if (always) {
    app.add_option("--view-port", o.port, "port of the view's web server on --view-host (default 0: any free port)");
  } else {
    app.add_option("--view", o.port,
                   "also serve a live 3D view in the browser on this port (no value or 0: any free port; the URL "
                   "is printed on stderr)")
        ->expected(0, 1);
  }
  app.add_option("--view-host", o.host,
                 "address the view listens on (default 127.0.0.1; anything else exposes it to that network)");
}

std::optional<view::ServerConfig> resolve_view(const ViewCliOptions& o, bool always) {
  if (!o.port && !always) {
    if (!o.host.empty()) throw UsageError("--view-host needs --view");
    return std::nullopt;
  }
  view::ServerConfig c;
  if (o.port && !o.port->empty()) {
    unsigned value = 0;
    const char* first = o.port->data();
    const char* last = first + o.port->size();
    const auto [end, ec] = std::from_chars(first, last, value);
    if (ec != std::errc() || end != last || value > 65535) {
      throw UsageError((always ? "--view-port: '" : "--view: '") + *o.port + "' is not a port (0..65535)");
    }
    c.port = static_cast<std::uint16_t>(value);
  }
  if (!o.host.empty()) c.host = o.host;
  c.web_root = view::find_web_root();
  c.three_root = view::find_three_root();
  return c;
}

std::unique_ptr<view::ViewServer> start_snapshot_view(const view::ServerConfig& config, view::HelloInfo hello,
                                                      const runtime::LatestBox<teleop::StatusSnapshot>& box,
                                                      view::FrameExtras extras) {
  view::FrameSource source;
  const std::string hello_text = view::hello_json(hello);
  source.hello = [hello_text] { return hello_text; };
  auto last = std::make_shared<std::uint64_t>(0);
  source.frame = [&box, last, extras](std::string& out) {
    teleop::StatusSnapshot s;
    const std::uint64_t n = box.read(s);
    if (n == 0 || n == *last) return false;
    *last = n;
    view::frame_json(s, extras, out);
    return true;
  };
  auto server = std::make_unique<view::ViewServer>(config, std::move(source));
  server->start();
  return server;
}

std::vector<view::ContactShape> contact_shapes(const sim::ContactEnvironment& environment) {
  std::vector<view::ContactShape> shapes;
  for (std::size_t i = 0; i < environment.plane_count; ++i) {
    const sim::ContactPlane& p = environment.planes[i];
    const math::Vec3 point = p.offset_m * p.normal;  // the plane's point nearest the base
    view::ContactShape s;
    s.kind = view::ContactShape::Kind::plane;
    s.point_m = {point.x(), point.y(), point.z()};
    s.normal = {p.normal.x(), p.normal.y(), p.normal.z()};
    shapes.push_back(s);
  }
  for (std::size_t i = 0; i < environment.box_count; ++i) {
    const sim::ContactBox& b = environment.boxes[i];
    view::ContactShape s;
    s.kind = view::ContactShape::Kind::box;
    s.point_m = {b.center_m.x(), b.center_m.y(), b.center_m.z()};
    s.size_m = {2.0 * b.half_size_m.x(), 2.0 * b.half_size_m.y(), 2.0 * b.half_size_m.z()};
    shapes.push_back(s);
  }
  return shapes;
}

view::HelloInfo live_hello(const teleop::SessionConfig& config, const kinematics::Kinematics& kinematics,
                           std::string source, const sim::ContactEnvironment& contact) {
  view::HelloInfo h;
  h.mode = view::ViewMode::live;
  h.kinematics = &kinematics;
  h.workspace = config.teleop.mapping.workspace;
  h.limits = config.teleop.mapping.limits;
  h.period_s = config.teleop.period_s;
  if (config.teleop.target_filter.enabled) h.jerk_limit_mps3 = config.teleop.target_filter.linear.jerk;
  h.source = std::move(source);
  h.contacts = contact_shapes(contact);
  return h;
}

void announce_view(const char* command, const view::ViewServer& server) {
  std::fprintf(stderr, "%s: view at %s\n", command, server.url().c_str());
  std::fflush(stderr);
}

}  // namespace urteleop::app
