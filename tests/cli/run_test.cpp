// `urteleop run` and `urteleop demo` with the real binary: usage errors, configuration errors
// naming file:line and key, and short real-time runs against the embedded simulator.

#include "cli_runner.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace {

using urteleop::testing::run_cli;

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = std::string("/tmp/urteleop-cli-") + std::to_string(::getpid()) + "-" + name;
  std::ofstream(path) << text;
  return path;
}

// `run --config FILE ARGS` on a temporary file holding `yaml`; the file's path is in `path`.
struct ConfigRun {
  std::string path;
  urteleop::testing::CliResult result;
};
ConfigRun run_with_config(const std::string& name, const std::string& yaml, const std::string& args = "") {
  ConfigRun run{write_temp(name, yaml), {}};
  run.result = run_cli("run --config " + run.path + (args.empty() ? "" : " " + args));
  std::remove(run.path.c_str());
  return run;
}

TEST(RunCli, NeedsARobot) {
  const auto r = run_cli("run --duration 1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--robot HOST, --sim, or --config"), std::string::npos) << r.err;
}

TEST(RunCli, RobotAndSimExcludeEachOther) { EXPECT_EQ(run_cli("run --robot 127.0.0.1 --sim").status, 2); }

TEST(RunCli, BadControllerAndRateAreUsageErrors) {
  EXPECT_EQ(run_cli("run --sim --controller pid").status, 2);
  EXPECT_EQ(run_cli("run --sim --rate 0").status, 2);
  EXPECT_EQ(run_cli("run --sim --rate abc").status, 2);
}

TEST(RunCli, BadDeviceSpecIsAUsageError) {
  const auto r = run_cli("run --sim --device scripted:line,speed=warp --duration 1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("speed"), std::string::npos) << r.err;
}

TEST(RunCli, UnknownConfigKeyNamesFileLineAndKey) {
  const auto [path, r] = run_with_config("bad-key.yaml", "robot:\n  sim: true\nmapping:\n  scale: 2\n  sclae: 3\n");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(path + ":5: mapping.sclae: unknown key"), std::string::npos) << r.err;
}

TEST(RunCli, BadConfigValueNamesFileLineAndKey) {
  const auto [path, r] = run_with_config("bad-value.yaml", "control:\n  rate_hz: -5\n");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(path + ":2: control.rate_hz: must be between 1 and 1000 Hz, got -5"), std::string::npos)
      << r.err;
}

// robot.sim and robot.initial_q are the app's own keys (the simulator wiring), read from the same
// file as teleop's: checked with file:line and key like every other.
TEST(RunCli, InitialJointsOutsideTheModelsLimitsAreRefused) {
  const auto [path, r] =
      run_with_config("bad-q.yaml", "robot:\n  sim: true\n  initial_q: [0, -1.57, 0, -1.57, 0, 7]\n");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(path + ":3: robot.initial_q[5]: joint 6 at 7 rad is outside the ur10's limits "
                              "[-6.28319, 6.28319]"),
            std::string::npos)
      << r.err;
}

TEST(RunCli, ABadSimFlagNamesFileLineAndKey) {
  const auto [path, r] = run_with_config("bad-sim.yaml", "robot:\n  sim: maybe\n");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(path + ":2: robot.sim: "), std::string::npos) << r.err;
}

TEST(RunCli, SimFromTheFileStartsTheSimulatorAtTheFilesJoints) {
  // Checked against the model the file names, wherever the key is: UR3's wrist 3 turns without end.
  const auto [path, r] =
      run_with_config("sim-q.yaml", "robot:\n  sim: true\n  initial_q: [0, -1.57, 0, -1.57, 0, 100]\n  model: ur3\n",
                      "--duration 0.2 --json --device scripted:line,clutch=always");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["robot"].get<std::string>().rfind("simulator (ur3, ", 0), 0U) << j["robot"];
}

TEST(RunCli, ADeviceWithoutForceOutputSaysSoOnceAndForceFeedbackOffSaysNothing) {
  const auto count = [](const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
  };
  const std::string line = "force feedback: scripted:line,clutch=always has no force output; running without it";
  auto r = run_cli("run --sim --device scripted:line,clutch=always --duration 0.3");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(count(r.err, line), 1U) << r.err;
  const auto [path, off] = run_with_config("ffb-off.yaml", "force_feedback:\n  enabled: false\n",
                                           "--sim --duration 0.3 --device scripted:line,clutch=always");
  ASSERT_EQ(off.status, 0) << off.err;
  EXPECT_EQ(count(off.err, "force feedback:"), 0U) << off.err;
}

TEST(RunCli, ShippedConfigsParse) {
  // A config that parses but names an unreachable robot fails to connect (exit 1), not usage.
  for (const char* file : {"demo.yaml", "ur10-touch.yaml", "ur5e-spacemouse.yaml"}) {
    const std::string path = std::string(URTELEOP_SOURCE_DIR) + "/config/" + file;
    const std::string log = "/tmp/urteleop-cli-shipped-" + std::to_string(::getpid()) + ".csv";
    const auto r =
        run_cli("run --config " + path + " --duration 0.01 --json --device scripted:line --sim --log " + log);
    std::remove(log.c_str());
    EXPECT_NE(r.status, 2) << file << ": " << r.err;
  }
}

TEST(RunCli, SimRunWritesJsonSummaryAndCsvLog) {
  const std::string log = "/tmp/urteleop-cli-run-" + std::to_string(::getpid()) + ".csv";
  const auto r = run_cli(
      "run --sim --device scripted:line,duration=1,clutch=always --controller feedback --duration 1.5 --json --log " +
      log);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* key :
       {"cycles", "missed_deadlines", "final_error_mm", "rms_error_mm", "max_error_mm", "final_error_rad"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_TRUE(j["period_jitter_us"].contains("p50"));
  EXPECT_TRUE(j["period_jitter_us"].contains("p99"));
  EXPECT_TRUE(j["period_jitter_us"].contains("max"));
  EXPECT_GT(j["cycles"].get<int>(), 50);
  std::ifstream in(log);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("cycle,time_s,period_s,cycle_time_s,device_x_m", 0), 0U) << header;
  int rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  EXPECT_EQ(rows, j["cycles"].get<int>());
  std::remove(log.c_str());
}

TEST(RunCli, SummaryHasSampleToSendLatency) {
  // Always engaged, so every cycle after the first state sends a command from a fresh sample.
  const auto r = run_cli("run --sim --device scripted:random,duration=3,clutch=always --duration 1.5 --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("sample_to_send_latency_us")) << r.out;
  ASSERT_GT(j["commands_sent"].get<int>(), 0);
  const double run_us = j["duration_s"].get<double>() * 1e6;
  for (const char* key : {"p50", "p99", "max"}) {
    ASSERT_TRUE(j["sample_to_send_latency_us"].contains(key)) << key;
    const double v = j["sample_to_send_latency_us"][key].get<double>();
    EXPECT_TRUE(std::isfinite(v)) << key;
    EXPECT_GT(v, 0.0) << key;
    EXPECT_LT(v, run_us) << key;
  }
  const nlohmann::json& l = j["sample_to_send_latency_us"];
  EXPECT_LE(l["p50"].get<double>(), l["p99"].get<double>());
  EXPECT_LE(l["p99"].get<double>(), l["max"].get<double>());
}

TEST(RunCli, TextSummaryShowsSampleToSendLatency) {
  const auto r = run_cli("run --sim --device scripted:random,duration=2,clutch=always --duration 0.5");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("sample-to-send p50/p99"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("sample-to-send max"), std::string::npos) << r.out;
}

TEST(RunCli, AnOperatorWhoNeverEngagedIsToldAndTheRunExitsOne) {
  // The scripted operator holds no button unless told: the clutch (button 1) never closes.
  const auto text = run_cli("run --sim --device scripted:line --duration 0.5");
  EXPECT_EQ(text.status, 1) << text.err;
  EXPECT_NE(text.out.find("the operator never engaged"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("never engaged"), std::string::npos) << text.out;
  const auto json = run_cli("run --sim --device scripted:line --duration 0.5 --json");
  EXPECT_EQ(json.status, 1) << json.err;
  const nlohmann::json j = nlohmann::json::parse(json.out);
  EXPECT_TRUE(j["never_engaged"].get<bool>());
  EXPECT_EQ(j["engaged_cycles"].get<int>(), 0);
  EXPECT_GT(j["cycles"].get<int>(), 0);
  // Engaged: the run says so and exits 0; gaps are reported either way.
  const auto ok = run_cli("run --sim --device scripted:line,clutch=always --duration 0.5 --json");
  ASSERT_EQ(ok.status, 0) << ok.err;
  const nlohmann::json k = nlohmann::json::parse(ok.out);
  EXPECT_FALSE(k["never_engaged"].get<bool>());
  EXPECT_GT(k["engaged_cycles"].get<int>(), 0);
  EXPECT_FALSE(k.contains("stopped_early")) << ok.out;
  for (const char* key : {"device_gaps", "robot_gaps"}) {
    ASSERT_TRUE(k.contains(key)) << key;
    EXPECT_GE(k[key]["count"].get<int>(), 0);
    EXPECT_GE(k[key]["longest_s"].get<double>(), 0.0);
  }
  EXPECT_GE(k["peak_jerk_mps3"].get<double>(), 0.0);
}

TEST(RunCli, RealtimeReportsWhatEachThreadWasGrantedAndNeverFails) {
  const auto r = run_cli("run --sim --device scripted:line,clutch=always --duration 0.3 --json --realtime");
  ASSERT_EQ(r.status, 0) << r.err;  // granted or refused, the run goes on
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("realtime")) << r.out;
  for (const char* key : {"control", "device", "robot_io", "memory"}) {
    ASSERT_TRUE(j["realtime"].contains(key)) << key;
    const std::string v = j["realtime"][key].get<std::string>();
    EXPECT_TRUE(v.rfind("SCHED_FIFO", 0) == 0 || v == "locked" || v.find("refused") != std::string::npos)
        << key << ": " << v;
  }
  const auto plain = run_cli("run --sim --device scripted:line,clutch=always --duration 0.3 --json");
  ASSERT_EQ(plain.status, 0) << plain.err;
  EXPECT_FALSE(nlohmann::json::parse(plain.out).contains("realtime"));
}

TEST(DemoCli, ShortDemoPrintsASummary) {
  const auto r = run_cli("demo --duration 1");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("tracking error final"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("feedback"), std::string::npos);
}

TEST(DemoCli, AsksForRealtimeSchedulingUnlessToldNot) {
  const auto asked = run_cli("demo --duration 0.5 --json");
  ASSERT_EQ(asked.status, 0) << asked.err;
  const nlohmann::json j = nlohmann::json::parse(asked.out);
  ASSERT_TRUE(j.contains("realtime")) << asked.out;
  for (const char* key : {"control", "device", "robot_io", "memory"}) EXPECT_TRUE(j["realtime"].contains(key)) << key;
  const auto plain = run_cli("demo --duration 0.5 --json --no-realtime");
  ASSERT_EQ(plain.status, 0) << plain.err;
  const nlohmann::json k = nlohmann::json::parse(plain.out);
  EXPECT_FALSE(k.contains("realtime")) << plain.out;
  EXPECT_EQ(k["scheduling"], "SCHED_OTHER");
  EXPECT_EQ(run_cli("demo --duration 0.5 --realtime --no-realtime").status, 2);
}

TEST(DemoCli, CompareRunsBothControllers) {
  const auto r = run_cli("demo --duration 1 --compare --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["runs"].size(), 2U);
  EXPECT_EQ(j["runs"][0]["controller"], "paper");
  EXPECT_EQ(j["runs"][1]["controller"], "feedback");
  // The same time for both, each saying whether it stayed engaged.
  EXPECT_NEAR(j["runs"][0]["duration_s"].get<double>(), j["runs"][1]["duration_s"].get<double>(), 0.1);
  for (const nlohmann::json& run : j["runs"]) EXPECT_GT(run["engaged_cycles"].get<int>(), 0);
}

TEST(DemoCli, CompareMarksARunWhoseOperatorNeverEngaged) {
  // The demo holds its clutch unless a file says otherwise.
  const std::string path = write_temp("demo-clutch.yaml", "mapping:\n  clutch: button1\n");
  const auto r = run_cli("demo --duration 0.5 --compare --device scripted:line --config " + path);
  std::remove(path.c_str());
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.out.find("ran to the end"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("the operator never engaged (paper)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("the operator never engaged (feedback)"), std::string::npos) << r.out;
}

TEST(DemoCli, TheProgramTransportIsTheDefaultAndItsEchoFiguresAreInTheJson) {
  const auto text = run_cli("demo --duration 1");
  ASSERT_EQ(text.status, 0) << text.err;
  EXPECT_NE(text.err.find("over the program transport"), std::string::npos) << text.err;
  const auto r = run_cli("demo --duration 2 --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["transport"], "program");
  EXPECT_GT(j["robot_cycles"].get<std::uint64_t>(), 100U);  // 2 s of a 125 Hz controller
  EXPECT_TRUE(j["robot_cycles_without_setpoint"].is_number());
  // The same cycles by cause: they add up.
  const nlohmann::json& causes = j["without_setpoint_causes"];
  ASSERT_TRUE(causes.is_object());
  EXPECT_EQ(causes["state_late"].get<std::uint64_t>() + causes["answer_not_taken"].get<std::uint64_t>() +
                causes["answer_late"].get<std::uint64_t>(),
            j["robot_cycles_without_setpoint"].get<std::uint64_t>());
  EXPECT_TRUE(j["program_cycles"].is_number());
  for (const char* key : {"setpoint_age_us", "device_to_robot_latency_us"}) {
    // An object {p50, p99, max} once a set-point was echoed; null when the run never streamed.
    if (j[key].is_null()) continue;
    EXPECT_TRUE(j[key].contains("p50") && j[key].contains("p99") && j[key].contains("max")) << key;
  }
  // Where device to robot goes: each part null or {p50, p99, max}.
  const nlohmann::json& parts = j["device_to_robot_breakdown_us"];
  ASSERT_TRUE(parts.is_object());
  for (const char* part :
       {"state_to_cycle", "sample_wait", "sample_age", "read_to_send", "sample_age_at_state", "state_lateness"}) {
    ASSERT_TRUE(parts.contains(part)) << part;
    if (parts[part].is_null()) continue;
    EXPECT_TRUE(parts[part].contains("p50") && parts[part].contains("p99")) << part;
  }
}

TEST(DemoCli, TheScriptTransportHasNoEchoAndThePapersControllerCannotUseTheProgram) {
  const auto scripts = run_cli("demo --duration 1 --transport scripts --json");
  ASSERT_EQ(scripts.status, 0) << scripts.err;
  const nlohmann::json j = nlohmann::json::parse(scripts.out);
  EXPECT_EQ(j["transport"], "scripts");
  EXPECT_TRUE(j["setpoint_age_us"].is_null());
  EXPECT_TRUE(j["device_to_robot_breakdown_us"].is_null());
  EXPECT_TRUE(j["robot_cycles_without_setpoint"].is_null());
  EXPECT_TRUE(j["without_setpoint_causes"].is_null());
  const auto paper = run_cli("demo --duration 1 --controller paper --transport program");
  EXPECT_EQ(paper.status, 2);
  EXPECT_NE(paper.err.find("--transport: robot.transport: program does not stream the paper controller"),
            std::string::npos)
      << paper.err;
  EXPECT_EQ(run_cli("demo --duration 1 --transport sockets").status, 2);
}

}  // namespace
