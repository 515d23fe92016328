// Uses the installed library: the UR10's TCP pose at a typical configuration, and one script run
// by the simulated controller (the installed simulator headers and its three libraries).
#include <urteleop/kinematics/kinematics.hpp>
#include <urteleop/math/pose.hpp>
#include <urteleop/sim/server/sim_controller.hpp>

#include <cstdio>

int main() {
  using namespace urteleop;
  const kinematics::Kinematics ur10{kinematics::model(kinematics::ModelId::ur10)};
  const math::UrPoseVector pose = math::to_ur_pose(ur10.forward({0.0, -1.57, 1.57, -1.57, -1.57, 0.0}));
  std::printf("consumer: UR10 TCP at [%.4f, %.4f, %.4f] m\n", pose[0], pose[1], pose[2]);

  sim::SimController controller;
  if (!controller.submit_script("speedl([0.05, 0, 0, 0, 0, 0], 0.5, 0.1)\n")) return 1;
  for (int k = 0; k < 50; ++k) controller.step();
  std::printf("consumer: simulated TCP x after 0.4 s: %.4f m\n", controller.state().tcp_pose_actual[0]);
  return 0;
}
