// run_realtime publishes every cycle's StatusSnapshot into the box a live view reads
// (RealtimeSessionConfig::status_out), read here on another thread while the session runs, on
// the simulator over loopback: joints and TCP from one robot state, the raw and the filtered
// target, the speed, the contact wrench of a table the tool rests on.

#include "urteleop/device/spec.hpp"
#include "urteleop/kinematics/kinematics.hpp"
#include "urteleop/math/pose.hpp"
#include "urteleop/sim/server/server.hpp"
#include "urteleop/teleop/realtime_session.hpp"
#include "urteleop/ur/robot_client.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

namespace urteleop::teleop {
namespace {

TEST(RealtimeSnapshot, TheViewsBoxGetsJointsTcpAndTargetFromTheControlThread) {
  sim::ServerConfig server_config;
  server_config.ports = sim::ServerPorts::ephemeral();
  server_config.unlock_delay_s = 0.0;
  // A table 1 mm into the tool's sphere at the start: a small wrench, well below any stop.
  const kinematics::Kinematics kin(kinematics::model(kinematics::ModelId::ur10));
  const double tcp_z = kin.forward(server_config.controller.initial_q_rad).position_m.z();
  server_config.controller.contact.planes[0] =
      sim::ContactPlane{math::Vec3(0.0, 0.0, 1.0), tcp_z - server_config.controller.contact.tcp_radius_m + 0.001, {}};
  server_config.controller.contact.plane_count = 1;
  sim::SimServer server(server_config);
  server.start();
  ur::RobotClientConfig client_config;
  client_config.host = "127.0.0.1";
  client_config.script_port = server.port(sim::ServerPort::secondary);
  client_config.realtime_port = server.port(sim::ServerPort::realtime);
  client_config.rtde_port = server.port(sim::ServerPort::rtde);
  client_config.controller_period_s = server.cycle_period_s();
  client_config.stale_reconnect_s = 0.0;
  ur::RobotClient client(client_config);
  client.start();
  ASSERT_TRUE(client.wait_for_state(std::chrono::seconds(10)));
  auto device = device::make_device("scripted:random,seed=3");
  device->start();

  RealtimeSessionConfig config;
  config.teleop.period_s = 0.008;
  config.teleop.mapping.clutch_buttons = 0;
  config.duration_s = 1.5;
  runtime::LatestBox<StatusSnapshot> box;
  config.status_out = &box;

  std::atomic<bool> done{false};
  std::uint64_t checked = 0;
  double worst_fk_gap_m = 0.0;
  bool target_seen = false;
  bool filtered_differs = false;
  double max_contact_fz_n = 0.0;
  double min_contact_fz_n = 0.0;
  bool feedback_claimed = false;
  double worst_speed_gap = 0.0;
  std::thread reader([&] {
    StatusSnapshot s;
    while (!done.load()) {
      if (box.read(s) != 0 && s.robot_sequence != 0) {
        // Joints and TCP come from one robot state: the TCP is the joints' forward kinematics.
        const std::array<double, 6> fk = math::to_ur_pose(kin.forward(s.q_rad));
        worst_fk_gap_m =
            std::max(worst_fk_gap_m, std::hypot(fk[0] - s.tcp_pose[0], fk[1] - s.tcp_pose[1], fk[2] - s.tcp_pose[2]));
        target_seen = target_seen || s.target_pose != std::array<double, 6>{};
        filtered_differs = filtered_differs || s.filtered_target_pose != s.target_pose;
        max_contact_fz_n = std::max(max_contact_fz_n, s.contact_wrench[2]);
        min_contact_fz_n = std::min(min_contact_fz_n, s.contact_wrench[2]);
        feedback_claimed = feedback_claimed || s.has_feedback_force;
        worst_speed_gap = std::max(
            worst_speed_gap, std::abs(s.tcp_speed_mps - std::hypot(s.tcp_twist[0], s.tcp_twist[1], s.tcp_twist[2])));
        ++checked;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  const std::atomic<bool> stop{false};
  const RealtimeSessionResult result = run_realtime(*device, client, kin, config, stop);
  done.store(true);
  reader.join();
  device->stop();
  client.stop();
  server.stop();

  EXPECT_GT(result.summary.cycles, 50U);
  EXPECT_EQ(box.published(), result.summary.cycles);  // one snapshot every cycle
  EXPECT_GT(checked, 20U);
  EXPECT_LT(worst_fk_gap_m, 1e-6);
  EXPECT_TRUE(target_seen);
  EXPECT_TRUE(filtered_differs);  // the jerk-limited filter lags the moving raw target
  // The robot's reported wrench: the table pushes up, never pulls.
  EXPECT_GT(max_contact_fz_n, 1.0);
  EXPECT_GE(min_contact_fz_n, 0.0);
  EXPECT_FALSE(feedback_claimed);  // no force loop: no device force
  // The speed is the snapshot's own robot state's (recomputed only when a new state came).
  EXPECT_LT(worst_speed_gap, 1e-9);
}

}  // namespace
}  // namespace urteleop::teleop
