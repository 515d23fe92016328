// URScript interpreter speed: the one-line speedl a teleoperation client streams (compile, then
// the first step that starts the motion on the real controller model), a whole program's
// compile, and the VM's instruction rate.

#include "urteleop/sim/model/controller_model.hpp"
#include "urteleop/sim/urscript/urscript.hpp"

#include <benchmark/benchmark.h>

namespace {

using namespace urteleop;

sim::ControllerModel running_model() {
  sim::ControllerModel model{};
  model.power_on();
  model.release_brakes();
  return model;
}

void BM_UrscriptParseAndStartSpeedl(benchmark::State& state) {
  sim::ControllerModel model = running_model();
  for (auto _ : state) {
    sim::CompileResult compiled = sim::compile_script("speedl([0.1,0,0,0,0,0],0.5,0.016)\n");
    benchmark::DoNotOptimize(compiled.program->step(model));
  }
}
BENCHMARK(BM_UrscriptParseAndStartSpeedl);

constexpr const char* kProgram =
    "def prog():\n"
    "  global k = 0\n"
    "  home = [0.1, -1.2, 1.3, -1.6, -1.5, 0.2]\n"
    "  def wave(i, amplitude=0.05):\n"
    "    return amplitude * sin(i * 0.1)\n"
    "  end\n"
    "  movej(home, a=1.4, v=1.05)\n"
    "  start = get_actual_tcp_pose()\n"
    "  while k < 400:\n"
    "    target = pose_add(start, p[wave(k), wave(k, amplitude=0.02), 0, 0, 0, 0])\n"
    "    if k % 100 == 0:\n"
    "      textmsg(\"k=\", k)\n"
    "    elif k > 390:\n"
    "      speedl([0, 0, 0, 0, 0, 0], 0.5, 0.008)\n"
    "    else:\n"
    "      servoj(get_inverse_kin(target), t=0.008, lookahead_time=0.1, gain=300)\n"
    "    end\n"
    "    k = k + 1\n"
    "  end\n"
    "  stopl(0.5)\n"
    "end\n";

void BM_UrscriptCompileProgram(benchmark::State& state) {
  for (auto _ : state) {
    sim::CompileResult compiled = sim::compile_script(kProgram);
    benchmark::DoNotOptimize(compiled.ok());
  }
}
BENCHMARK(BM_UrscriptCompileProgram);

/// One step running a counting loop of 10 000 iterations (about 80 000 instructions).
void BM_UrscriptLoopStep(benchmark::State& state) {
  sim::ScriptLimits limits{};
  limits.instructions_per_step = 1'000'000;
  sim::ControllerModel model = running_model();
  std::uint64_t instructions = 0;
  for (auto _ : state) {
    state.PauseTiming();
    sim::CompileResult compiled =
        sim::compile_script("i = 0\nx = 0.0\nwhile i < 10000:\n  x = x + i * 0.5\n  i = i + 1\nend\n", limits);
    state.ResumeTiming();
    benchmark::DoNotOptimize(compiled.program->step(model));
    instructions += compiled.program->instructions();
  }
  state.counters["instructions/s"] =
      benchmark::Counter(static_cast<double>(instructions), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_UrscriptLoopStep);

}  // namespace
