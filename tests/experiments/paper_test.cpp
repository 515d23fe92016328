// The paper experiments and their report: what each experiment shows, that the report says
// exactly what was measured, and that a run is deterministic.

#include "urteleop/experiments/paper.hpp"
#include "urteleop/experiments/report.hpp"

#include <gtest/gtest.h>

#include <unistd.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace urteleop::experiments {
namespace {

namespace fs = std::filesystem;

// One full run shared by the tests (deterministic, about a second and a half).
const PaperResults& results() {
  static const PaperResults kResults = run_paper_experiments(PaperOptions{});
  return kResults;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::size_t line_count(const std::string& text) {
  std::size_t n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

struct TempDir {
  fs::path path;
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "urteleop-report-XXXXXX").string();
    path = ::mkdtemp(pattern.data());
  }
  ~TempDir() { fs::remove_all(path); }
};

TEST(Fig3, MovejStreamingStopsAndFluctuatesSpeedjFollows) {
  const PaperResults& r = results();
  ASSERT_EQ(r.fig3.size(), 2U);
  const JointStreamRun& movej = r.fig3[0];
  const JointStreamRun& speedj = r.fig3[1];
  EXPECT_EQ(movej.command, "movej");
  EXPECT_EQ(speedj.command, "speedj");
  // 100 Hz for 8 s: one script per tick, and a sample per controller cycle.
  EXPECT_EQ(movej.scripts_sent, 801U);
  EXPECT_EQ(movej.samples.size(), speedj.samples.size());
  EXPECT_GT(movej.stops, 0);
  EXPECT_EQ(speedj.stops, 0);
  EXPECT_GT(movej.rest_fraction, 0.5);
  EXPECT_EQ(speedj.rest_fraction, 0.0);
  EXPECT_GT(movej.velocity_rms_deviation_radps, 10 * speedj.velocity_rms_deviation_radps);
  EXPECT_LT(speedj.final_position_error_rad, 0.01);
  EXPECT_NE(movej.script_example.find("movej(["), std::string::npos);
  EXPECT_NE(speedj.script_example.find("speedj(["), std::string::npos);
}

TEST(Fig3, RefusesUnknownCommandsAndBadSpecs) {
  EXPECT_THROW(run_joint_stream("movel", {}, {}), std::invalid_argument);
  JointSineSpec bad;
  bad.joint = 6;
  EXPECT_THROW(run_joint_stream("speedj", bad, {}), std::invalid_argument);
}

TEST(Table2, ExpectedDisplacementsAreThePapersAndSpeedlOnlyDrifts) {
  const PaperResults& r = results();
  ASSERT_EQ(r.table2.size(), 5U);
  for (std::size_t i = 0; i < 5; ++i) {
    SCOPED_TRACE(r.table2[i].motion);
    EXPECT_EQ(r.table2[i].controller, teleop::ControllerKind::paper_speedl_only);
    EXPECT_DOUBLE_EQ(r.table2[i].rate_hz, 100.0);
    // The scripted motions reproduce the paper's expected displacement within 0.1 mm; the target
    // adds the hand's tremor (0.05 mm RMS per axis) at both ends.
    EXPECT_NEAR(r.table2[i].metrics.expected_displacement_m, paper_table2()[i].expected_m, 2e-4);
    EXPECT_GT(r.table2[i].metrics.displacement_error_m, 1e-5);  // every motion drifts measurably
  }
  // Fast drifts more than slow, as in the paper, and by millimetres (the speedl ramp).
  EXPECT_GT(r.table2[2].metrics.displacement_error_m, r.table2[1].metrics.displacement_error_m);
  EXPECT_GT(r.table2[4].metrics.displacement_error_m, r.table2[3].metrics.displacement_error_m);
  EXPECT_GT(r.table2[2].metrics.displacement_error_m, 0.005);
  EXPECT_GT(r.table2[4].metrics.displacement_error_m, 0.005);
}

TEST(Fig5, ThePapersLoopCorrectsAndTheSpeedIsRecorded) {
  const PaperResults& r = results();
  EXPECT_EQ(r.fig5.controller, teleop::ControllerKind::paper);
  EXPECT_GE(r.fig5.metrics.corrections, 1U);
  ASSERT_GT(r.fig5.tcp_speed.size(), 100U);
  double peak = 0;
  for (const auto& row : r.fig5.tcp_speed) peak = std::max(peak, std::hypot(row[1], row[2], row[3]));
  EXPECT_GT(peak, 0.01);
}

TEST(Comparison, EveryControllerOnEveryMotionAndFeedbackBeatsSpeedlOnly) {
  const PaperResults& r = results();
  EXPECT_EQ(r.comparison.size(), compared_motions().size() * r.compared_controllers.size());
  EXPECT_DOUBLE_EQ(r.controller_rate_hz, 125.0);
  for (const TeleopRun& run : r.comparison) {
    SCOPED_TRACE(run.motion + ", " + std::string(teleop::to_string(run.controller)));
    EXPECT_EQ(run.metrics.protective_stops, 0U);
    EXPECT_TRUE(std::isfinite(run.metrics.peak_jerk_mps3));
    EXPECT_LE(run.metrics.rms_error_mm, run.metrics.max_error_mm);
  }
  // The acceptance: the feedback controller ends closer than the paper's speedl-only
  // error on every motion.
  const PaperVerdict verdict = feedback_verdict(r);
  EXPECT_TRUE(verdict.below_paper_table2);
  EXPECT_TRUE(verdict.paper_exceptions.empty());
  EXPECT_TRUE(verdict.below_simulated_speedl_only);
  for (std::size_t i = 0; i < paper_motions().size(); ++i) {
    for (const TeleopRun& run : r.comparison) {
      if (run.motion == paper_motions()[i].name && run.controller == teleop::ControllerKind::feedback) {
        EXPECT_LT(run.metrics.final_error_mm, paper_table2()[i].error_m * 1e3) << run.motion;
      }
    }
  }
}

TEST(Comparison, ARunIsDeterministic) {
  const ReportOptions options{"test", false};
  const PaperResults again = run_paper_experiments(PaperOptions{});
  EXPECT_EQ(report_markdown(again, options), report_markdown(results(), options));
}

TEST(Report, WritesTheReportTheDataAndAPlotScriptPerPlot) {
  const TempDir dir;
  const ReportOutput out = write_paper_report(results(), dir.path, {"urteleop experiment paper --out x", false});
  ASSERT_FALSE(out.files.empty());
  EXPECT_EQ(out.files.front(), dir.path / "report.md");
  for (const char* name : {"report.md", "fig3.csv", "table2.csv", "fig5.csv", "comparison.csv", "final_error.csv",
                           "fig3.gp", "table2.gp", "fig5.gp", "comparison.gp"}) {
    EXPECT_TRUE(fs::exists(dir.path / name)) << name;
  }
  const PaperResults& r = results();
  EXPECT_EQ(line_count(read_text(dir.path / "fig3.csv")), 1 + r.fig3.front().samples.size());
  EXPECT_EQ(line_count(read_text(dir.path / "table2.csv")), 1 + r.table2.size());
  EXPECT_EQ(line_count(read_text(dir.path / "fig5.csv")), 1 + r.fig5.tcp_speed.size());
  EXPECT_EQ(line_count(read_text(dir.path / "comparison.csv")), 1 + r.comparison.size());
  // Every plot has a title, axis labels with units, and a legend entry per series.
  for (const char* name : {"fig3.gp", "table2.gp", "fig5.gp", "comparison.gp"}) {
    const std::string gp = read_text(dir.path / name);
    SCOPED_TRACE(name);
    EXPECT_NE(gp.find("title \""), std::string::npos);
    EXPECT_NE(gp.find("set ylabel '"), std::string::npos);
    EXPECT_NE(gp.find(" title '"), std::string::npos);
    EXPECT_NE(gp.find("set output '"), std::string::npos);
  }
  EXPECT_NE(read_text(dir.path / "fig3.gp").find("(rad/s)"), std::string::npos);
  EXPECT_NE(read_text(dir.path / "fig5.gp").find("(m/s)"), std::string::npos);
}

TEST(Report, QuotesTheMeasuredFiguresAndMarksTheBest) {
  const PaperResults& r = results();
  const std::string md = report_markdown(r, {"urteleop experiment paper --out x", false});
  EXPECT_NE(md.find("`urteleop experiment paper --out x`"), std::string::npos);
  char figure[64];
  std::snprintf(figure, sizeof figure, "%.5f", r.table2[2].metrics.displacement_error_m);
  EXPECT_NE(md.find(figure), std::string::npos) << figure;
  std::snprintf(figure, sizeof figure, "| %.4f |", r.fig3[1].velocity_rms_deviation_radps);
  EXPECT_NE(md.find(figure), std::string::npos) << figure;
  std::snprintf(figure, sizeof figure, "%.5f", paper_table2()[4].error_m);
  EXPECT_NE(md.find(figure), std::string::npos);
  // The random motion's best final error is in bold, and feedback's smooth-motion one (its best).
  const TeleopRun* best = nullptr;
  for (const TeleopRun& run : r.comparison) {
    if (run.motion == "random" && (best == nullptr || run.metrics.final_error_mm < best->metrics.final_error_mm))
      best = &run;
    if (run.motion == "smooth" && run.controller == teleop::ControllerKind::feedback) {
      std::snprintf(figure, sizeof figure, "| smooth | feedback | **%.3f** |", run.metrics.final_error_mm);
      EXPECT_NE(md.find(figure), std::string::npos) << figure;
    }
  }
  ASSERT_NE(best, nullptr);
  std::snprintf(figure, sizeof figure, "| random | %s | **%.3f** |",
                std::string(teleop::to_string(best->controller)).c_str(), best->metrics.final_error_mm);
  EXPECT_NE(md.find(figure), std::string::npos) << figure;
  EXPECT_NE(md.find("below the paper's speedl-only error (Table 2) on every"), std::string::npos);
}

TEST(Report, DrawsPngPlotsWhenGnuplotIsInstalled) {
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) GTEST_SKIP() << "gnuplot not installed";
  const TempDir dir;
  const ReportOutput out = write_paper_report(results(), dir.path, {"test", true});
  EXPECT_TRUE(out.warnings.empty()) << out.warnings.front();
  for (const char* name : {"fig3.png", "table2.png", "fig5.png", "comparison.png"}) {
    const std::string png = read_text(dir.path / name);
    ASSERT_GT(png.size(), 1000U) << name;
    EXPECT_EQ(png.substr(1, 3), "PNG") << name;
  }
}

TEST(Report, AnUnwritableDirectoryIsAnErrorNamingIt) {
  const TempDir dir;
  const fs::path file = dir.path / "a-file";
  std::ofstream(file) << "x";
  try {
    write_paper_report(results(), file / "sub", {"test", false});
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("a-file"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace urteleop::experiments
