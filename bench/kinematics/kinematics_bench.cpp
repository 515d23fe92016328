// FK, IK (every solution), nearest-seed IK and the Jacobian, with heap allocations counted.
// Run: bench_kinematics --benchmark_repetitions=5 (quote the medians).

#include "kinematics/allocation_counter.hpp"

#include "urteleop/kinematics/kinematics.hpp"
#include "urteleop/math/pose.hpp"

#include <benchmark/benchmark.h>

#include <memory>
#include <random>
#include <vector>

namespace {

using namespace urteleop;
using kinematics::JointVector;
using kinematics::Kinematics;

/// A fixed, seeded set of generic configurations and their poses, cycled through so that the
/// branch predictor does not see one case only. Built before timing starts.
struct Workload {
  std::vector<JointVector> q;
  std::vector<math::Pose> pose;

  explicit Workload(const Kinematics& kin) {
    std::mt19937_64 engine(2024);
    std::uniform_real_distribution<double> angle(-math::kPi, math::kPi);
    for (int i = 0; i < 256; ++i) {
      JointVector v{};
      for (double& x : v) x = angle(engine);
      q.push_back(v);
      pose.push_back(kin.forward(v));
    }
  }
};

const Kinematics& ur10() {
  static const Kinematics kUr10(kinematics::model(kinematics::ModelId::ur10),
                                math::from_ur_pose({0.0, 0.0, 0.1, 0.0, 0.0, 0.0}));
  return kUr10;
}

void BM_ForwardKinematics(benchmark::State& state) {
  const Workload work(ur10());
  bench::run_cycled(state, [&](std::size_t k) { benchmark::DoNotOptimize(ur10().forward(work.q[k])); });
}
BENCHMARK(BM_ForwardKinematics);

void BM_InverseKinematicsAllSolutions(benchmark::State& state) {
  const Workload work(ur10());
  std::size_t solutions = 0;
  bench::run_cycled(state, [&](std::size_t k) {
    const kinematics::IkSolutions all = ur10().inverse(work.pose[k]);
    solutions += all.size();
    benchmark::DoNotOptimize(all);
  });
  state.counters["solutions_per_pose"] =
      benchmark::Counter(static_cast<double>(solutions), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_InverseKinematicsAllSolutions);

void BM_InverseKinematicsNearestSeed(benchmark::State& state) {
  const Workload work(ur10());
  bench::run_cycled(state, [&](std::size_t k) {
    benchmark::DoNotOptimize(ur10().inverse_nearest(work.pose[k], work.q[(k + 1) & 255u]));
  });
}
BENCHMARK(BM_InverseKinematicsNearestSeed);

void BM_Jacobian(benchmark::State& state) {
  const Workload work(ur10());
  bench::run_cycled(state, [&](std::size_t k) { benchmark::DoNotOptimize(ur10().jacobian(work.q[k])); });
}
BENCHMARK(BM_Jacobian);

void BM_ConditionNumber(benchmark::State& state) {
  const Workload work(ur10());
  bench::run_cycled(state, [&](std::size_t k) { benchmark::DoNotOptimize(ur10().condition_number(work.q[k])); });
}
BENCHMARK(BM_ConditionNumber);

// Shows that the counter counts: exactly one allocation per iteration.
void BM_AllocationCounterCheck(benchmark::State& state) {
  bench::run_cycled(state, [](std::size_t k) { benchmark::DoNotOptimize(std::make_unique<std::size_t>(k)); });
}
BENCHMARK(BM_AllocationCounterCheck);

}  // namespace

BENCHMARK_MAIN();
