// Fuzz target: arbitrary bytes as a URScript program, compiled and, when it compiles, run for a
// bounded number of controller cycles against a host whose motions return after two cycles.
// Any crash, sanitizer report or runaway (a step that does not come back) is a finding, and so
// are more threads running than the limit or threads outliving their program.

#include "urteleop/sim/urscript/urscript.hpp"
#include "urteleop/kinematics/kinematics.hpp"
#include "urteleop/math/pose.hpp"

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace {

using namespace urteleop;

class FuzzHost final : public sim::ScriptHost {
 public:
  FuzzHost() : kinematics_(kinematics::model(kinematics::ModelId::ur10)) {}

  void advance() { ++age_; }

  void start_movej(const sim::MovejCommand& c) override { started(c.q_rad); }
  void start_movel(const sim::MovelCommand& c) override { started(c.pose); }
  void start_speedj(const sim::SpeedjCommand& c) override { started(c.qd_radps); }
  void start_speedl(const sim::SpeedlCommand& c) override { started(c.xd); }
  void start_servoj(const sim::ServojCommand& c) override { started(c.q_rad); }
  void start_stopj(const sim::StopjCommand&) override { age_ = 0; }
  void start_stopl(const sim::StoplCommand&) override { age_ = 0; }
  void start_movep(const sim::MovepCommand& c) override { started(c.pose); }
  void start_movec(const sim::MovecCommand& c) override {
    started(c.via);
    started(c.to);
  }
  void start_servoc(const sim::ServocCommand& c) override { started(c.pose); }
  bool motion_returned() const override { return age_ >= 2; }
  void program_ended(sim::ProgramEnd, const sim::ScriptError* error) override {
    if (error != nullptr) sink_ += error->message().size();
  }
  sim::JointVector actual_joint_positions() const override { return q_; }
  sim::JointVector target_joint_positions() const override { return q_; }
  sim::JointVector actual_joint_speeds() const override { return {}; }
  sim::UrPoseVector actual_tcp_pose() const override { return math::to_ur_pose(kinematics_.forward(q_)); }
  sim::UrPoseVector target_tcp_pose() const override { return actual_tcp_pose(); }
  std::array<double, 6> actual_tcp_speed() const override { return {}; }
  std::array<double, 6> tcp_force() const override { return {}; }
  const kinematics::Kinematics& kinematics() const override { return kinematics_; }
  double cycle_period_s() const override { return 0.008; }
  void text_message(std::string_view text) override { sink_ += text.size(); }
  sim::JointVector target_joint_speeds() const override { return {}; }
  std::array<double, 6> target_tcp_speed() const override { return {}; }
  bool actual_joint_positions_back(std::uint32_t steps, sim::JointVector& q) const override {
    q = q_;
    return steps < 4;
  }
  std::uint32_t joint_history_length() const override { return 4; }
  sim::UrPoseVector target_waypoint() const override { return actual_tcp_pose(); }
  sim::JointVector joint_torques() const override { return {}; }
  sim::Payload target_payload() const override { return payload_; }
  sim::ArmMode arm_mode() const override { return mode_; }
  void set_tcp_offset(const math::Pose& tcp_offset) override {
    started(math::to_ur_pose(tcp_offset));
    kinematics_.set_tcp_offset(tcp_offset);
  }
  void set_target_payload(const sim::Payload& payload) override { payload_ = payload; }
  void set_arm_mode(sim::ArmMode mode) override { mode_ = mode; }
  void request_protective_stop() override { age_ = 0; }
  sim::RtdeRegisters& rtde_registers() override { return registers_; }
  bool set_rtde_watchdog(std::string_view name, double, sim::RtdeWatchdogAction) override { return !name.empty(); }

 private:
  // Every value the interpreter hands over must already be finite.
  void started(const std::array<double, 6>& values) {
    for (const double v : values) {
      if (!(v == v) || v - v != 0.0) __builtin_trap();
    }
    age_ = 0;
  }

  kinematics::Kinematics kinematics_;
  sim::JointVector q_{0.1, -1.2, 1.3, -1.6, -1.5, 0.2};
  int age_{0};
  sim::Payload payload_{};
  sim::ArmMode mode_{sim::ArmMode::position};
  std::size_t sink_{0};
  sim::RtdeRegisters registers_{};
};

constexpr int kCycles = 300;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sim::ScriptLimits limits{};
  limits.instructions_per_step = 20'000;
  limits.max_threads = 4;  // small, so that inputs reach the limit
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  sim::CompileResult compiled = sim::compile_script(text, limits);
  if (!compiled.ok()) {
    if (compiled.error.message().empty()) __builtin_trap();  // every error says what
    return 0;
  }
  FuzzHost host;
  sim::Program& program = *compiled.program;
  for (int cycle = 0; cycle < kCycles; ++cycle) {
    const sim::StepStatus status = program.step(host);
    if (program.running_threads() > limits.max_threads) __builtin_trap();
    if (status != sim::StepStatus::blocked) {
      if (program.running_threads() != 0) __builtin_trap();  // threads end with the program
      break;
    }
    host.advance();
  }
  return 0;
}
