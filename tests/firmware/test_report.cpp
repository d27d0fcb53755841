// `dualarm report` and `dualarm paper`: a report is made from a short recorded log (every file the
// page references exists and is non-empty); a log with a missing required column or a truncated
// last row is reported clearly, not crashed on. Skipped (visibly) when gnuplot is not installed.
#include <dualarm/firmware/cli.hpp>
#include <dualarm/firmware/grasp_sim.hpp>
#include <dualarm/firmware/report.hpp>
#include <dualarm/firmware/telemetry.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace dualarm::firmware {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("dualarm_test_report_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A short synthetic grasp log from the real csv_header()/write_csv_row(): 1.2 s at 500 Hz, a
// grasp from 0.2 s with squeeze and object poses, and a slip latched at 1.0 s.
void write_log(const fs::path& path, std::size_t rows = 600, bool operator_cmd = false) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fprintf(f, "%s\n", csv_header().c_str());
  for (std::size_t i = 0; i < rows; ++i) {
    TelemetryRow r;
    r.cycle = i;
    r.t_s = static_cast<double>(i) * 0.002;
    for (std::size_t j = 0; j < r.q_meas.size(); ++j) {
      r.q_meas[j] = 0.1 * static_cast<double>(j) + 0.05 * std::sin(r.t_s);
      r.q_cmd[j] = r.q_meas[j] + 0.001;
    }
    r.error[3] = 0.01 * std::exp(-r.t_s);
    r.pos_err_m = {0.01 * std::exp(-r.t_s), 0.012 * std::exp(-r.t_s)};
    r.rot_err_rad = {0.02, 0.01};
    r.period_us = 2000.0;
    r.compute_us = std::nan("");
    const bool grasp = r.t_s >= 0.2;
    r.grasp_phase = grasp ? 2 : 1;
    r.grasp_faults = r.t_s >= 1.0 ? 1U : 0U;
    r.squeeze_n = {grasp ? 19.5 : 0.0, grasp ? 20.4 : 0.0};
    r.squeeze_setpoint_n = {20.0, 20.0};
    r.X_BO_hat = {0.6, 0.0, 1.0 + 0.01 * r.t_s, 1.0, 0.0, 0.0, 0.0};
    r.X_BO_true = {0.6, 0.001, 1.0 + 0.01 * r.t_s, 1.0, 0.0, 0.0, 0.0};
    if (operator_cmd) {
      r.sup_state = 6;
      r.X_BO_cmd = {0.6, 0.05 * r.t_s, 1.01, 1.0, 0.0, 0.0, 0.0};
    }
    write_csv_row(f, r);
  }
  std::fclose(f);
}

bool have_gnuplot() { return !find_gnuplot().empty(); }

#define REQUIRE_GNUPLOT()                                                                       \
  do {                                                                                          \
    if (!have_gnuplot()) GTEST_SKIP() << "gnuplot not found on PATH: install gnuplot-nox (scripts/setup.sh)"; \
  } while (false)

// Every src= / href= of the page names a file that exists and is non-empty.
void expect_references_exist(const fs::path& dir) {
  const std::string html = slurp(dir / "index.html");
  const std::regex ref(R"re((?:src|href)="([^"]+)")re");
  int n = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), ref); it != std::sregex_iterator(); ++it) {
    const fs::path f = dir / (*it)[1].str();
    EXPECT_TRUE(fs::exists(f)) << f;
    if (fs::exists(f)) {
      EXPECT_GT(fs::file_size(f), 0U) << f;
    }
    ++n;
  }
  EXPECT_GT(n, 0);
}

TEST(Report, FromAShortLogEveryFigureAndReferenceExists) {
  REQUIRE_GNUPLOT();
  const fs::path d = fresh_dir("short");
  write_log(d / "run.csv");
  RunMetadata m;
  m.scenario = "grasp";
  m.object = "cardboard_box";
  m.seed = 7;
  m.gains = {{"zeta_f", "0.15"}};
  write_run_metadata((d / "run.csv").string(), m);
  ReportOptions o;
  o.log_path = (d / "run.csv").string();
  o.out_dir = (d / "out").string();
  const ReportResult r = write_report(o);
  EXPECT_EQ(r.rows, 600U);
  EXPECT_TRUE(r.has_metadata);
  EXPECT_TRUE(r.warnings.empty());
  for (const char* name : {"joints", "arm_errors", "squeeze", "object_pose", "timing"}) {
    for (const char* ext : {".png", ".svg", ".gp"}) {
      const fs::path f = d / "out" / (std::string(name) + ext);
      ASSERT_TRUE(fs::exists(f)) << f;
      EXPECT_GT(fs::file_size(f), 100U) << f;
    }
  }
  // No obj_cmd_* columns in this log: the operator figure is skipped, and the page says why.
  const std::string html = slurp(d / "out" / "index.html");
  EXPECT_NE(html.find("obj_cmd_"), std::string::npos);
  EXPECT_NE(html.find("cardboard_box"), std::string::npos);
  EXPECT_FALSE(fs::exists(d / "out" / "operator.png"));
  ASSERT_EQ(r.markers.size(), 1U);  // the slip at 1.0 s
  EXPECT_EQ(r.markers[0].label, "slip");
  EXPECT_NEAR(r.markers[0].t_s, 1.0, 1e-9);
  EXPECT_NE(slurp(d / "out" / "squeeze.gp").find("set arrow 1 from 1,"), std::string::npos);
  expect_references_exist(d / "out");
  EXPECT_GT(fs::file_size(d / "out" / "summary.json"), 0U);
}

TEST(Report, AFreeMotionRunFromTheSimulatorIsReportedWithoutGraspFigures) {
  REQUIRE_GNUPLOT();
  const fs::path d = fresh_dir("cli");
  const std::string dir = (d / "rep").string();
  std::vector<std::string> args{"dualarm", "sim", "--scenario", "reach", "--duration-s", "0.6", "--quiet", "--report", dir};
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  const int rc = run_cli(static_cast<int>(argv.size()), argv.data());
  EXPECT_EQ(rc, 1);  // not converged in 0.6 s, but reported
  EXPECT_TRUE(fs::exists(d / "rep" / "run.csv"));
  EXPECT_TRUE(fs::exists(d / "rep" / "run.csv.meta.json"));
  EXPECT_TRUE(fs::exists(d / "rep" / "joints.png"));
  EXPECT_TRUE(fs::exists(d / "rep" / "arm_errors.png"));
  EXPECT_FALSE(fs::exists(d / "rep" / "squeeze.png"));
  const std::string html = slurp(d / "rep" / "index.html");
  EXPECT_NE(html.find("no grasp in this log"), std::string::npos);
  EXPECT_NE(html.find("reach (free motion)"), std::string::npos);
  expect_references_exist(d / "rep");
}

// The operator's columns (sup_state, obj_cmd_*) holding a command: the Fig. 23 figure is made.
TEST(Report, OperatorColumnsGiveTheCommandFigure) {
  REQUIRE_GNUPLOT();
  const fs::path d = fresh_dir("operator");
  write_log(d / "run.csv", 300, true);
  ReportOptions o;
  o.log_path = (d / "run.csv").string();
  o.out_dir = (d / "out").string();
  const ReportResult r = write_report(o);
  EXPECT_TRUE(r.warnings.empty());
  ASSERT_TRUE(fs::exists(d / "out" / "operator.png"));
  EXPECT_GT(fs::file_size(d / "out" / "operator.png"), 1000U);
  EXPECT_TRUE(fs::exists(d / "out" / "operator.svg"));
  expect_references_exist(d / "out");
}

// Only the required columns: the optional figures are skipped, each naming what is missing.
TEST(Report, MissingOptionalGroupsSkipTheirFiguresAndSayWhy) {
  REQUIRE_GNUPLOT();
  const fs::path d = fresh_dir("optional");
  write_log(d / "base.csv", 50);
  const TelemetryTable full = read_telemetry_csv((d / "base.csv").string());
  const std::vector<std::string> keep = required_report_columns();
  {
    std::ofstream out(d / "run.csv");
    for (std::size_t i = 0; i < keep.size(); ++i) out << (i > 0 ? "," : "") << keep[i];
    out << "\n";
    for (std::size_t r = 0; r < full.rows(); ++r) {
      for (std::size_t i = 0; i < keep.size(); ++i) out << (i > 0 ? "," : "") << full.col(keep[i])[r];
      out << "\n";
    }
  }
  ReportOptions o;
  o.log_path = (d / "run.csv").string();
  o.out_dir = (d / "out").string();
  const ReportResult r = write_report(o);
  for (const auto& f : r.figures) {
    const bool required = f.name == "joints" || f.name == "arm_errors";
    EXPECT_EQ(f.made, required) << f.name;
    if (!required) {
      EXPECT_NE(f.note.find("not plotted"), std::string::npos) << f.name;
    }
  }
  EXPECT_NE(slurp(d / "out" / "index.html").find("squeeze_l_n"), std::string::npos);
  expect_references_exist(d / "out");
}

TEST(Report, AMissingRequiredColumnIsNamed) {
  const fs::path d = fresh_dir("missing");
  write_log(d / "run.csv", 20);
  // Rename one required column in the header.
  std::string text = slurp(d / "run.csv");
  const auto at = text.find(",pos_err_r_m,");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 13, ",pos_err_x_m,");
  std::ofstream(d / "run.csv") << text;
  ReportOptions o;
  o.log_path = (d / "run.csv").string();
  o.out_dir = (d / "out").string();
  try {
    (void)write_report(o);
    FAIL() << "expected a ReportInputError";
  } catch (const ReportInputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("pos_err_r_m"), std::string::npos) << msg;
    EXPECT_NE(msg.find("run.csv"), std::string::npos) << msg;
  }
  // Through the command line: exit status 2.
  std::vector<std::string> args{"dualarm", "report", o.log_path, "--out", o.out_dir, "--quiet"};
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  EXPECT_EQ(run_cli(static_cast<int>(argv.size()), argv.data()), 2);
}

TEST(Report, ATruncatedLastRowIsDroppedWithAWarningAndTheRestReported) {
  const fs::path d = fresh_dir("truncated");
  write_log(d / "run.csv", 200);
  std::string text = slurp(d / "run.csv");
  text.resize(text.size() - 300);  // cut the last row in the middle, no newline
  std::ofstream(d / "run.csv") << text;
  const TelemetryTable t = read_telemetry_csv((d / "run.csv").string());
  EXPECT_EQ(t.rows(), 199U);
  ASSERT_EQ(t.warnings.size(), 1U);
  EXPECT_NE(t.warnings[0].find("run.csv:201"), std::string::npos) << t.warnings[0];
  EXPECT_NE(t.warnings[0].find("dropped"), std::string::npos) << t.warnings[0];
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot not found on PATH: install gnuplot-nox (scripts/setup.sh)";
  ReportOptions o;
  o.log_path = (d / "run.csv").string();
  o.out_dir = (d / "out").string();
  const ReportResult r = write_report(o);
  EXPECT_EQ(r.rows, 199U);
  ASSERT_EQ(r.warnings.size(), 1U);
  EXPECT_FALSE(r.has_metadata);
  const std::string html = slurp(d / "out" / "index.html");
  EXPECT_NE(html.find("run.csv:201"), std::string::npos);
  EXPECT_NE(html.find("No metadata"), std::string::npos);
  EXPECT_TRUE(fs::exists(d / "out" / "squeeze.png"));
  expect_references_exist(d / "out");
}

TEST(Report, WithoutGnuplotTheErrorNamesThePackage) {
  const fs::path d = fresh_dir("nognuplot");
  write_log(d / "run.csv", 20);
  ::setenv("DUALARM_GNUPLOT", "/nonexistent/gnuplot", 1);
  ReportOptions o;
  o.log_path = (d / "run.csv").string();
  o.out_dir = (d / "out").string();
  try {
    (void)write_report(o);
    ADD_FAILURE() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("gnuplot-nox"), std::string::npos) << e.what();
  }
  ::unsetenv("DUALARM_GNUPLOT");
}

TEST(Report, AnEmptyOrForeignFileIsAnInputError) {
  const fs::path d = fresh_dir("foreign");
  std::ofstream(d / "a.csv") << "";
  std::ofstream(d / "b.csv") << "time,x\n1,2\n";
  EXPECT_THROW((void)read_telemetry_csv((d / "a.csv").string()), ReportInputError);
  EXPECT_THROW((void)read_telemetry_csv((d / "b.csv").string()), ReportInputError);
}

// `dualarm paper --only fig8`: the fast 1-D experiment (0.2 s). The vision, grasp and whole-scenario
// experiments take minutes; they are run by hand (docs/paper.md).
TEST(Paper, Fig8IsWrittenWithItsTable) {
  REQUIRE_GNUPLOT();
  const fs::path d = fresh_dir("paper");
  std::vector<std::string> args{"dualarm", "paper", "--only", "fig8", "--out", (d / "p").string(), "--quiet"};
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  ASSERT_EQ(run_cli(static_cast<int>(argv.size()), argv.data()), 0);
  EXPECT_GT(fs::file_size(d / "p" / "fig8_zeta_f.png"), 1000U);
  const std::string table = slurp(d / "p" / "table.md");
  EXPECT_NE(table.find("zeta_f = 0.15"), std::string::npos);
  EXPECT_EQ(table.find("Fig. 20"), std::string::npos);  // --only
  expect_references_exist(d / "p");
  // An unknown experiment is refused.
  std::vector<std::string> bad{"dualarm", "paper", "--only", "fig99", "--out", (d / "q").string(), "--quiet"};
  std::vector<char*> bargv;
  for (auto& s : bad) bargv.push_back(s.data());
  EXPECT_NE(run_cli(static_cast<int>(bargv.size()), bargv.data()), 0);
}

}  // namespace
}  // namespace dualarm::firmware
