#include "urteleop/experiments/report.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdarg>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>

namespace urteleop::experiments {

namespace {

namespace fs = std::filesystem;

std::string series_name(sim::ControllerSeries series) { return std::string(ur::profile_of(series).name); }

std::string model_name(kinematics::ModelId id) {
  std::string name(kinematics::model(id).name);
  for (char& c : name) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return name;
}

std::string controller_name(teleop::ControllerKind kind) { return std::string(teleop::to_string(kind)); }

const TeleopRun& comparison_run(const PaperResults& r, const std::string& motion, teleop::ControllerKind kind) {
  for (const TeleopRun& run : r.comparison) {
    if (run.motion == motion && run.controller == kind) return run;
  }
  throw std::logic_error("report: no comparison run for " + motion + ", " + controller_name(kind));
}

// ---- CSV --------------------------------------------------------------------------------------

std::string fig3_csv(const PaperResults& r) {
  std::ostringstream s;
  s << "time_s,ideal_q_rad,ideal_qd_radps";
  for (const JointStreamRun& run : r.fig3) s << ',' << run.command << "_q_rad," << run.command << "_qd_radps";
  s << '\n';
  const std::size_t n = r.fig3.empty() ? 0 : r.fig3.front().samples.size();
  for (std::size_t i = 0; i < n; ++i) {
    const JointStreamSample& ideal = r.fig3.front().samples[i];
    s << report_format("%.4f,%.6f,%.6f", ideal.time_s, ideal.ideal_q_rad, ideal.ideal_qd_radps);
    for (const JointStreamRun& run : r.fig3) {
      const JointStreamSample& x = run.samples.at(i);
      s << report_format(",%.6f,%.6f", x.actual_q_rad, x.actual_qd_radps);
    }
    s << '\n';
  }
  return s.str();
}

std::string table2_csv(const PaperResults& r) {
  std::ostringstream s;
  s << "motion,paper_expected_m,paper_actual_m,paper_error_m,expected_m,actual_m,error_m,final_error_mm\n";
  for (std::size_t i = 0; i < r.table2.size(); ++i) {
    const PaperTable2Row& p = paper_table2().at(i);
    const TrackingMetrics& m = r.table2[i].metrics;
    s << r.table2[i].motion
      << report_format(",%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.3f\n", p.expected_m, p.actual_m, p.error_m,
                       m.expected_displacement_m, m.actual_displacement_m, m.displacement_error_m, m.final_error_mm);
  }
  return s.str();
}

std::string fig5_csv(const PaperResults& r) {
  std::ostringstream s;
  s << "time_s,vx_mps,vy_mps,vz_mps,wx_radps,wy_radps,wz_radps\n";
  for (const auto& row : r.fig5.tcp_speed) {
    s << report_format("%.4f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", row[0], row[1], row[2], row[3], row[4], row[5], row[6]);
  }
  return s.str();
}

std::string comparison_csv(const PaperResults& r) {
  std::ostringstream s;
  s << "motion,controller,rate_hz,final_error_mm,final_error_mrad,rms_error_mm,max_error_mm,rms_error_mrad,"
       "max_error_mrad,peak_acceleration_mps2,peak_jerk_mps3,stops,protective_stops,corrections\n";
  for (const TeleopRun& run : r.comparison) {
    const TrackingMetrics& m = run.metrics;
    s << run.motion << ',' << controller_name(run.controller)
      << report_format(",%g,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.2f,%d,%llu,%llu\n", run.rate_hz, m.final_error_mm,
                       m.final_error_mrad, m.rms_error_mm, m.max_error_mm, m.rms_error_mrad, m.max_error_mrad,
                       m.peak_acceleration_mps2, m.peak_jerk_mps3, m.stops,
                       static_cast<unsigned long long>(m.protective_stops),
                       static_cast<unsigned long long>(m.corrections));
  }
  return s.str();
}

// Final error by motion (rows) and controller (columns), for the clustered bar chart.
std::string final_error_csv(const PaperResults& r) {
  std::ostringstream s;
  s << "motion";
  for (teleop::ControllerKind c : r.compared_controllers) s << ',' << controller_name(c);
  s << '\n';
  for (const MotionSpec& motion : compared_motions()) {
    s << motion.name;
    for (teleop::ControllerKind c : r.compared_controllers) {
      s << report_format(",%.5f", comparison_run(r, motion.name, c).metrics.final_error_mm);
    }
    s << '\n';
  }
  return s.str();
}

// ---- gnuplot -----------------------------------------------------------------------------------

std::string fig3_gp(const PaperResults& r) {
  std::string gp = gnuplot_header("fig3.png", 1000, 560);
  gp +=
      report_format("set title \"Fig. 3: joint %d following a sine (%.2f rad, %.2f Hz), streamed at %g Hz — %s %s\"\n",
                    r.sine.joint + 1, r.sine.amplitude_rad, r.sine.frequency_hz, r.sine.stream_rate_hz,
                    model_name(r.options.model).c_str(), series_name(r.options.series).c_str());
  gp += "set xlabel 'time (s)'\nset ylabel 'joint velocity (rad/s)'\nset key top right box opaque\n";
  gp += "plot 'fig3.csv' skip 1 using 1:3 with lines lw 2 dt 2 lc rgb 'black' title 'ideal'";
  int column = 5;
  const char* colours[] = {"#d62728", "#1f77b4"};
  for (std::size_t i = 0; i < r.fig3.size(); ++i, column += 2) {
    gp += report_format(", '' skip 1 using 1:%d with lines lw 1.5 lc rgb '%s' title '%s'", column, colours[i % 2],
                        r.fig3[i].command.c_str());
  }
  return gp + "\n";
}

std::string table2_gp(const PaperResults& r) {
  std::string gp = gnuplot_header("table2.png", 900, 500);
  gp += report_format("set title \"Table 2: speedl-only drift at %g Hz — the paper's UR10 and the simulated %s %s\"\n",
                      r.options.paper_rate_hz, model_name(r.options.model).c_str(),
                      series_name(r.options.series).c_str());
  gp +=
      "set ylabel 'displacement error (mm)'\nset style data histograms\nset style histogram clustered gap 1\n"
      "set style fill solid 0.8 border -1\nset boxwidth 0.9\nset key top left box opaque\nset yrange [0:*]\n"
      "plot 'table2.csv' skip 1 using ($4*1000):xtic(1) lc rgb '#7f7f7f' title 'paper (real UR10)', "
      "'' skip 1 using ($7*1000) lc rgb '#1f77b4' title 'simulated'\n";
  return gp;
}

std::string fig5_gp(const PaperResults& r) {
  std::string gp = gnuplot_header("fig5.png", 1000, 720);
  gp += report_format(
      "set multiplot layout 2,1 title \"Fig. 5: TCP speed under the paper's loop (speedl at %g Hz, movel "
      "every %d cycles), random motion — %s %s\"\n",
      r.fig5.rate_hz, teleop::PaperControllerConfig{}.correction_every_cycles, model_name(r.options.model).c_str(),
      series_name(r.options.series).c_str());
  gp += "set xlabel 'time (s)'\nset key top right box opaque\n";
  gp +=
      "set ylabel 'linear speed (m/s)'\n"
      "plot 'fig5.csv' skip 1 using 1:2 with lines title 'x', '' skip 1 using 1:3 with lines title 'y', "
      "'' skip 1 using 1:4 with lines title 'z'\n";
  gp +=
      "set ylabel 'angular speed (rad/s)'\n"
      "plot 'fig5.csv' skip 1 using 1:5 with lines title 'rx', '' skip 1 using 1:6 with lines title 'ry', "
      "'' skip 1 using 1:7 with lines title 'rz'\n";
  return gp + "unset multiplot\n";
}

std::string comparison_gp(const PaperResults& r) {
  std::string gp = gnuplot_header("comparison.png", 1000, 540);
  gp += report_format("set title \"Final tracking error by controller (%g Hz, simulated %s %s; log scale)\"\n",
                      r.controller_rate_hz, model_name(r.options.model).c_str(), series_name(r.options.series).c_str());
  gp +=
      "set ylabel 'final position error (mm)'\nset logscale y\nset style data histograms\n"
      "set style histogram clustered gap 1\nset style fill solid 0.8 border -1\nset boxwidth 0.9\n"
      "set key outside right top box\n";
  gp += "plot 'final_error.csv' skip 1 using 2:xtic(1) title '" + controller_name(r.compared_controllers.at(0)) + "'";
  for (std::size_t i = 1; i < r.compared_controllers.size(); ++i) {
    gp += report_format(", '' skip 1 using %zu title '%s'", i + 2, controller_name(r.compared_controllers[i]).c_str());
  }
  return gp + "\n";
}

// ---- Markdown ----------------------------------------------------------------------------------

// One comparison column: its heading and how to read it off a run (smaller is better).
struct Column {
  const char* heading;
  int decimals;
  std::function<double(const TrackingMetrics&)> value;
};

const std::vector<Column>& comparison_columns() {
  static const std::vector<Column> kColumns{
      {"final (mm)", 3, [](const TrackingMetrics& m) { return m.final_error_mm; }},
      {"final (mrad)", 2, [](const TrackingMetrics& m) { return m.final_error_mrad; }},
      {"RMS (mm)", 3, [](const TrackingMetrics& m) { return m.rms_error_mm; }},
      {"max (mm)", 2, [](const TrackingMetrics& m) { return m.max_error_mm; }},
      {"RMS (mrad)", 2, [](const TrackingMetrics& m) { return m.rms_error_mrad; }},
      {"max (mrad)", 1, [](const TrackingMetrics& m) { return m.max_error_mrad; }},
      {"peak acc. (m/s²)", 2, [](const TrackingMetrics& m) { return m.peak_acceleration_mps2; }},
      {"peak jerk (m/s³)", 0, [](const TrackingMetrics& m) { return m.peak_jerk_mps3; }},
      {"stops", 0, [](const TrackingMetrics& m) { return static_cast<double>(m.stops); }},
      {"prot. stops", 0, [](const TrackingMetrics& m) { return static_cast<double>(m.protective_stops); }},
  };
  return kColumns;
}

std::string comparison_table(const PaperResults& r) {
  std::string md = "| motion | controller |";
  std::string rule = "|---|---|";
  for (const Column& c : comparison_columns()) {
    md += std::string(" ") + c.heading + " |";
    rule += "---:|";
  }
  md += "\n" + rule + "\n";
  for (const MotionSpec& motion : compared_motions()) {
    // The best value of each column within this motion, compared as printed.
    std::vector<std::string> best;
    for (const Column& c : comparison_columns()) {
      double lowest = 0;
      bool first = true;
      for (teleop::ControllerKind k : r.compared_controllers) {
        const double v = c.value(comparison_run(r, motion.name, k).metrics);
        if (first || v < lowest) lowest = v;
        first = false;
      }
      best.push_back(report_format("%.*f", c.decimals, lowest));
    }
    for (teleop::ControllerKind k : r.compared_controllers) {
      const TrackingMetrics& m = comparison_run(r, motion.name, k).metrics;
      md += "| " + motion.name + " | " + controller_name(k) + " |";
      for (std::size_t i = 0; i < comparison_columns().size(); ++i) {
        const Column& c = comparison_columns()[i];
        const std::string text = report_format("%.*f", c.decimals, c.value(m));
        md += text == best[i] ? " **" + text + "** |" : " " + text + " |";
      }
      md += "\n";
    }
  }
  return md;
}

constexpr int kGnuplotMissing = 127;

// Runs `gnuplot SCRIPT` inside `dir` (the scripts name their CSVs relative to it), its messages
// into LOG there. No shell, so no quoting of the directory name. Returns the exit status.
int run_gnuplot(const fs::path& dir, const std::string& script, const std::string& log) {
  const pid_t child = ::fork();
  if (child < 0) return -1;
  if (child == 0) {
    if (::chdir(dir.c_str()) != 0) ::_exit(126);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, STDOUT_FILENO);
      ::dup2(fd, STDERR_FILENO);
      ::close(fd);
    }
    ::execlp("gnuplot", "gnuplot", script.c_str(), static_cast<char*>(nullptr));
    ::_exit(kGnuplotMissing);
  }
  int status = 0;
  while (::waitpid(child, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

std::string report_format(const char* pattern, ...) {
  char buffer[512];
  va_list args;
  va_start(args, pattern);
  const int n = std::vsnprintf(buffer, sizeof buffer, pattern, args);
  va_end(args);
  return std::string(buffer, static_cast<std::size_t>(std::clamp(n, 0, static_cast<int>(sizeof buffer) - 1)));
}

void write_report_file(const fs::path& path, const std::string& text, ReportOutput& out) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  file << text;
  file.close();
  if (!file) throw std::runtime_error("cannot write " + path.string());
  out.files.push_back(path);
}

std::string gnuplot_header(const std::string& png, int width, int height) {
  return report_format(
      "set terminal pngcairo size %d,%d font 'sans,10'\nset output '%s'\nset datafile separator ','\n"
      "set grid\n",
      width, height, png.c_str());
}

void draw_plots(const fs::path& dir, const std::vector<std::string>& names, ReportOutput& out) {
  std::error_code ec;
  for (const std::string& name : names) {
    const std::string gp = name + ".gp";
    const int status = run_gnuplot(dir, gp, gp + ".log");
    if (status == kGnuplotMissing) {
      out.warnings.push_back("gnuplot is not installed: plots not drawn (the .gp scripts are in " + dir.string() +
                             "; scripts/setup installs gnuplot)");
      return;
    }
    if (status != 0) {
      out.warnings.push_back("gnuplot failed on " + gp + " (see " + (dir / (gp + ".log")).string() + ")");
      continue;
    }
    fs::remove(dir / (gp + ".log"), ec);
    out.files.push_back(dir / (name + ".png"));
  }
}

PaperVerdict feedback_verdict(const PaperResults& r) {
  PaperVerdict verdict;
  const auto final_error = [&](const std::string& motion, teleop::ControllerKind kind) {
    return comparison_run(r, motion, kind).metrics.final_error_mm;
  };
  for (std::size_t i = 0; i < paper_motions().size(); ++i) {
    const std::string& motion = paper_motions()[i].name;
    const double feedback = final_error(motion, teleop::ControllerKind::feedback);
    const double paper = paper_table2()[i].error_m * 1e3;
    if (!(feedback < paper)) {
      verdict.below_paper_table2 = false;
      verdict.paper_exceptions.push_back(motion + report_format(" (%.3f mm against %.3f mm)", feedback, paper));
    }
  }
  for (const MotionSpec& motion : compared_motions()) {
    const double feedback = final_error(motion.name, teleop::ControllerKind::feedback);
    const double speedl = final_error(motion.name, teleop::ControllerKind::paper_speedl_only);
    if (!(feedback < speedl)) {
      verdict.below_simulated_speedl_only = false;
      verdict.simulated_exceptions.push_back(motion.name +
                                             report_format(" (%.3f mm against %.3f mm)", feedback, speedl));
    }
  }
  return verdict;
}

std::string report_markdown(const PaperResults& r, const ReportOptions& options) {
  const PaperOptions& o = r.options;
  std::string md = "# The paper's experiments, reproduced in simulation\n\n";
  md += "Made by `" + options.command_line + "`; every figure below comes from that run. ";
  md += report_format("Simulated arm: %s on a %s controller (%g Hz cycle), seed %llu. ", model_name(o.model).c_str(),
                      series_name(o.series).c_str(), r.controller_rate_hz, static_cast<unsigned long long>(o.seed));
  md += report_format(
      "Operator: a scripted hand at 1 kHz with %.0f %% rate jitter, %.3f mm / %.2f mrad RMS tremor "
      "at %g-%g Hz, positions quantised to %.3f mm, %.3f mm / %.2f mrad white sample noise. ",
      o.hand_jitter * 100, o.hand_tremor_m * 1e3, o.hand_tremor_rot_rad * 1e3, 8.0, 12.0, o.hand_quantum_m * 1e3,
      o.hand_noise_m * 1e3, o.hand_rot_noise_rad * 1e3);
  md += report_format(
      "Simulated controller: servoj as a P-law with lookahead damping; a new script runs from the "
      "cycle after its arrival plus %.0f ms, no motion carried over (docs/SIMULATOR.md). ",
      sim::script_switch_preset(o.series).takeover_s * 1e3);
  md += o.filter_cutoff_hz > 0
            ? report_format("Device-pose filter: 2nd-order Butterworth at %g Hz. ", o.filter_cutoff_hz)
            : std::string("Device-pose filter: off (the default). ");
  md += "How each result is obtained, and what it does and does not say about a real arm: docs/EXPERIMENTS.md.\n\n";

  // Fig. 3
  md += "## Fig. 3: position commands jerk, velocity commands do not\n\n";
  md += report_format(
      "Joint %d (1 = base, 6 = wrist 3) follows q = q0 + %.2f·(1 − cos 2π·%.2f·t) rad for %g s; each %g Hz tick sends "
      "the next "
      "target with movej (URScript defaults a, v) or the ideal velocity with speedj (a = %g rad/s², "
      "t = %g s). Joint velocity is the controller's actual joint speed, every controller cycle.\n\n",
      r.sine.joint + 1, r.sine.amplitude_rad, r.sine.frequency_hz, r.sine.duration_s, r.sine.stream_rate_hz,
      r.sine.speedj_acceleration_radps2, r.sine.speedj_time_s);
  md +=
      "| streamed with | scripts | velocity RMS deviation (rad/s) | max deviation (rad/s) | stops | at rest "
      "while the ideal moves | final position error (rad) |\n|---|---:|---:|---:|---:|---:|---:|\n";
  for (const JointStreamRun& run : r.fig3) {
    md += report_format("| %s | %llu | %.4f | %.4f | %d | %.0f %% | %.4f |\n", run.command.c_str(),
                        static_cast<unsigned long long>(run.scripts_sent), run.velocity_rms_deviation_radps,
                        run.velocity_max_deviation_radps, run.stops, run.rest_fraction * 100,
                        run.final_position_error_rad);
  }
  md += report_format(
      "\nA stop: the joint below 0.02 rad/s for %g s or longer while the ideal moves faster than 0.1 rad/s; "
      "\"at rest\" counts every cycle of that kind.\n",
      kMinStopDurationS);
  md += "\nA script of each kind, as sent:\n\n```\n";
  for (const JointStreamRun& run : r.fig3) md += run.script_example;
  md += "```\n\n![Fig. 3](fig3.png)\n\nData: `fig3.csv`; plot: `fig3.gp`.\n\n";

  // Table 2
  md += report_format(
      "## Table 2: speedl-only drift\n\nThe paper's streamed speedl without correction "
      "(`paper-speedl-only`, %g Hz, speedl a = %g m/s², t = %g s) on its five motions. Expected: the "
      "target's displacement from the first to the last cycle (%g s after the motion ends); actual: the "
      "TCP's; error: their difference, direction ignored, as in the paper. The last column is the 3-D "
      "distance between target and TCP at the end.\n\n",
      o.paper_rate_hz, teleop::PaperControllerConfig{}.paper_speedl_acceleration_mps2,
      teleop::PaperControllerConfig{}.paper_speedl_time_s, o.settle_s);
  md +=
      "| motion | paper expected (m) | paper actual (m) | paper error (m) | expected (m) | actual (m) | error (m) "
      "| final error (mm) |\n|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (std::size_t i = 0; i < r.table2.size(); ++i) {
    const PaperTable2Row& p = paper_table2().at(i);
    const TrackingMetrics& m = r.table2[i].metrics;
    md += report_format("| %s | %.5f | %.5f | %.5f | %.5f | %.5f | %.5f | %.3f |\n", r.table2[i].motion.c_str(),
                        p.expected_m, p.actual_m, p.error_m, m.expected_displacement_m, m.actual_displacement_m,
                        m.displacement_error_m, m.final_error_mm);
  }
  md += "\n![Table 2](table2.png)\n\nData: `table2.csv`; plot: `table2.gp`.\n\n";

  // Fig. 5
  const TrackingMetrics& f5 = r.fig5.metrics;
  md += report_format(
      "## Fig. 5: the paper's closed loop on random motion\n\nspeedl at %g Hz with a movel to the expected "
      "pose every %d cycles (`paper`). %llu corrections; final error %.3f mm; peak TCP acceleration "
      "%.2f m/s², peak jerk %.0f m/s³; stops of the TCP while the target moved: %d.\n\n"
      "![Fig. 5](fig5.png)\n\nData: `fig5.csv`; plot: `fig5.gp`.\n\n",
      r.fig5.rate_hz, teleop::PaperControllerConfig{}.correction_every_cycles,
      static_cast<unsigned long long>(f5.corrections), f5.final_error_mm, f5.peak_acceleration_mps2, f5.peak_jerk_mps3,
      f5.stops);

  // Comparison
  md += report_format(
      "## Controllers compared\n\nEvery controller at %g Hz (the controller's cycle) on the same six "
      "motions and the same hand. Errors are |target − TCP| over the engaged cycles (position in mm, "
      "orientation in mrad); acceleration and jerk are the TCP's, from the reported TCP speed; a stop is "
      "the TCP below %g m/s for %g s or longer while the target moves faster than %g m/s (its mean speed "
      "over %g s). Best of each motion in bold "
      "(smaller is better).\n\n",
      r.controller_rate_hz, kRestSpeedMps, kMinStopDurationS, kMovingSpeedMps, kTargetSpeedWindowS);
  md += comparison_table(r);
  md +=
      "\n![Final error by controller](comparison.png)\n\nData: `comparison.csv`, `final_error.csv`; plot: "
      "`comparison.gp`.\n\n";
  const PaperVerdict verdict = feedback_verdict(r);
  const auto listed = [](const std::vector<std::string>& items) {
    std::string text;
    for (std::size_t i = 0; i < items.size(); ++i) text += (i ? ", " : "") + items[i];
    return text;
  };
  md += verdict.below_paper_table2
            ? "**The feedback controller's final error is below the paper's speedl-only error (Table 2) on every "
              "one of the paper's motions.**"
            : "**The feedback controller's final error is not below the paper's speedl-only error on:** " +
                  listed(verdict.paper_exceptions) + ".";
  md += verdict.below_simulated_speedl_only
            ? " It is also below the simulated speedl-only run's on every compared motion.\n"
            : " Against the simulated speedl-only run it is not below on: " + listed(verdict.simulated_exceptions) +
                  ".\n";
  return md;
}

ReportOutput write_paper_report(const PaperResults& r, const fs::path& dir, const ReportOptions& options) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  ReportOutput out;
  write_report_file(dir / "report.md", report_markdown(r, options), out);
  write_report_file(dir / "fig3.csv", fig3_csv(r), out);
  write_report_file(dir / "table2.csv", table2_csv(r), out);
  write_report_file(dir / "fig5.csv", fig5_csv(r), out);
  write_report_file(dir / "comparison.csv", comparison_csv(r), out);
  write_report_file(dir / "final_error.csv", final_error_csv(r), out);
  const std::pair<const char*, std::string> plots[] = {
      {"fig3", fig3_gp(r)}, {"table2", table2_gp(r)}, {"fig5", fig5_gp(r)}, {"comparison", comparison_gp(r)}};
  for (const auto& [name, script] : plots) write_report_file(dir / (std::string(name) + ".gp"), script, out);
  if (!options.plots) return out;
  std::vector<std::string> names;
  for (const auto& plot : plots) names.emplace_back(plot.first);
  draw_plots(dir, names, out);
  return out;
}

}  // namespace urteleop::experiments
