// `dualarm report` and `dualarm paper`: a report is made from a short recorded log (every figure is
// embedded in the page as a PNG data: URI, every file it links exists and is non-empty); a log with
// a missing required column, a truncated last row or unparsable cells is reported clearly, not
// crashed on; the squeeze error is measured over dualarm sim's window; injected faults are drawn.
// Skipped (visibly) when gnuplot is not installed.
#include <dualarm/tools/cli.hpp>
#include <dualarm/sim/grasp_sim.hpp>
#include <dualarm/tools/report.hpp>
#include <dualarm/firmware/telemetry.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

namespace dualarm::firmware {
using namespace dualarm::sim;
using namespace dualarm::tools;
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path fresh_report_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("dualarm_test_report_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A short synthetic grasp log from the real csv_header()/write_csv_row(): 1.2 s at 500 Hz, a
// grasp from 0.2 s with squeeze and object poses, and a slip latched at 1.0 s. `tweak` edits each
// row before it is written.
void write_log(const fs::path& path, std::size_t rows = 600, bool operator_cmd = false,
               const std::function<void(TelemetryRow&)>& tweak = {}) {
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
    if (tweak) tweak(r);
    write_csv_row(f, r);
  }
  std::fclose(f);
}

bool have_gnuplot() { return !find_gnuplot().empty(); }

#define REQUIRE_GNUPLOT()                                                                                     \
  do {                                                                                                        \
    if (!have_gnuplot()) GTEST_SKIP() << "gnuplot not found on PATH: install gnuplot-nox (scripts/setup.sh)"; \
  } while (false)

// Standard base64 back to bytes (the test's own decoder; '=' padding ends it).
std::string base64_decode(const std::string& text) {
  const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : text) {
    if (c == '=') break;
    const auto i = alphabet.find(c);
    if (i == std::string::npos) {
      ADD_FAILURE() << "not base64: '" << c << "'";
      return out;
    }
    acc = (acc << 6) | static_cast<std::uint32_t>(i);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((acc >> bits) & 0xFFU));
    }
  }
  return out;
}

// Every <img> of the page is a data:image/png;base64 URI whose bytes are a PNG (so the page shows
// its figures when opened away from its folder), and every other src= / href= names a file beside
// the page that exists and is non-empty. Returns the number of images.
int expect_references_exist(const fs::path& dir) {
  const std::string html = slurp(dir / "index.html");
  // The attribute values, found by hand (std::regex overflows its stack on a MB-long data: URI).
  const auto values = [&html](const std::string& attr) {
    std::vector<std::string> out;
    for (std::size_t at = html.find(attr); at != std::string::npos; at = html.find(attr, at + 1)) {
      const std::size_t b = at + attr.size(), e = html.find('"', b);
      if (e == std::string::npos) break;
      out.push_back(html.substr(b, e - b));
    }
    return out;
  };
  int images = 0;
  for (const std::string& src : values("<img src=\"")) {
    const std::string prefix = "data:image/png;base64,";
    ++images;
    if (src.rfind(prefix, 0) != 0) {
      ADD_FAILURE() << "<img> is not an embedded PNG: " << src.substr(0, 80);
      continue;
    }
    const std::string png = base64_decode(src.substr(prefix.size()));
    EXPECT_GT(png.size(), 1000U);
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << "not a PNG signature";
  }
  std::vector<std::string> refs = values(" src=\"");
  for (const std::string& h : values(" href=\"")) refs.push_back(h);
  int n = 0;
  for (const std::string& target : refs) {
    if (target.rfind("data:", 0) == 0) continue;  // embedded, checked above
    const fs::path f = dir / target;
    EXPECT_TRUE(fs::exists(f)) << f;
    if (fs::exists(f)) {
      EXPECT_GT(fs::file_size(f), 0U) << f;
    }
    ++n;
  }
  EXPECT_GT(n, 0);
  return images;
}

TEST(Report, FromAShortLogEveryFigureAndReferenceExists) {
  REQUIRE_GNUPLOT();
  const fs::path d = fresh_report_dir("short");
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
  EXPECT_EQ(expect_references_exist(d / "out"), 5);  // the five figures made, each embedded
  EXPECT_GT(fs::file_size(d / "out" / "summary.json"), 0U);
  // The SVG, script and data stay files beside the page, linked (not inlined).
  EXPECT_NE(html.find("href=\"squeeze.svg\""), std::string::npos);
  EXPECT_NE(html.find("href=\"squeeze.gp\""), std::string::npos);
  EXPECT_NE(html.find("href=\"squeeze.dat\""), std::string::npos);
  // Every time panel of a figure has the log's one x range (a marker sits at one position).
  const std::string gp = slurp(d / "out" / "arm_errors.gp");
  std::size_t ranges = 0;
  for (std::size_t at = gp.find("set xrange [0:1.198]"); at != std::string::npos;
       at = gp.find("set xrange [0:1.198]", at + 1))
    ++ranges;
  EXPECT_EQ(ranges, 4U) << gp;  // the four panels
}

TEST(Report, AFreeMotionRunFromTheSimulatorIsReportedWithoutGraspFigures) {
  REQUIRE_GNUPLOT();
  const fs::path d = fresh_report_dir("cli");
  const std::string dir = (d / "rep").string();
  std::vector<std::string> args{"dualarm", "sim",     "--scenario", "reach", "--duration-s",
                                "0.6",     "--quiet", "--report",   dir};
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
  const fs::path d = fresh_report_dir("operator");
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
  const fs::path d = fresh_report_dir("optional");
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
  const fs::path d = fresh_report_dir("missing");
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
  const fs::path d = fresh_report_dir("truncated");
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

// A last row with the header's cell count but no newline: its last number may be cut short
// ("0.0012" of "0.00123"), so it is dropped with a warning naming the line, as a short last row.
TEST(Report, ACutOffLastNumberIsDroppedWithAWarningNamingTheLine) {
  const fs::path d = fresh_report_dir("cutnumber");
  write_log(d / "run.csv", 100, false, [](TelemetryRow& r) { r.X_BO_cmd[6] = 0.123; });  // the last column
  std::string text = slurp(d / "run.csv");
  ASSERT_EQ(text.back(), '\n');
  text.pop_back();  // no newline
  const auto last_comma = text.rfind(',');
  ASSERT_GT(text.size() - last_comma, 2U);
  text.pop_back();  // the last number loses its last digit: still a number, the same cell count
  std::ofstream(d / "run.csv") << text;
  const TelemetryTable t = read_telemetry_csv((d / "run.csv").string());
  EXPECT_EQ(t.rows(), 99U);
  ASSERT_EQ(t.warnings.size(), 1U);
  EXPECT_NE(t.warnings[0].find("run.csv:101"), std::string::npos) << t.warnings[0];
  EXPECT_NE(t.warnings[0].find("no newline"), std::string::npos) << t.warnings[0];
  EXPECT_NE(t.warnings[0].find("dropped"), std::string::npos) << t.warnings[0];
  EXPECT_TRUE(t.unparsable.empty());
}

// Cells that are not numbers become NaN, counted per column: one warning per column naming it,
// the count and the first line, on the table, in the page and in summary.json.
TEST(Report, UnparsableCellsAreCountedPerColumnWithOneWarningEach) {
  const fs::path d = fresh_report_dir("badcells");
  write_log(d / "run.csv", 100);
  // Lines 11, 12 and 30: squeeze_l_n is text; line 20: link_status is empty. "nan" (compute_us)
  // is a number, not counted.
  std::stringstream in(slurp(d / "run.csv"));
  std::string line, out;
  const TelemetryTable clean = read_telemetry_csv((d / "run.csv").string());
  const auto index_of = [&](const std::string& c) {
    return static_cast<std::size_t>(std::find(clean.names.begin(), clean.names.end(), c) - clean.names.begin());
  };
  const std::size_t i_sq = index_of("squeeze_l_n"), i_link = index_of("link_status");
  for (int no = 1; std::getline(in, line); ++no) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    std::string c;
    while (std::getline(ls, c, ',')) cells.push_back(c);
    if (line.back() == ',') cells.emplace_back();
    if (no == 11 || no == 12 || no == 30) cells[i_sq] = "19.5N";
    if (no == 20) cells[i_link] = "";
    for (std::size_t k = 0; k < cells.size(); ++k) out.append(k > 0 ? "," : "").append(cells[k]);
    out.push_back('\n');
  }
  std::ofstream(d / "run.csv") << out;
  const TelemetryTable t = read_telemetry_csv((d / "run.csv").string());
  EXPECT_EQ(t.rows(), 100U);
  ASSERT_EQ(t.unparsable.size(), 2U);
  EXPECT_EQ(t.unparsable[0].column, "link_status");  // header order
  EXPECT_EQ(t.unparsable[0].count, 1U);
  EXPECT_EQ(t.unparsable[0].first_line, 20U);
  EXPECT_EQ(t.unparsable[1].column, "squeeze_l_n");
  EXPECT_EQ(t.unparsable[1].count, 3U);
  EXPECT_EQ(t.unparsable[1].first_line, 11U);
  EXPECT_TRUE(std::isnan(t.col("squeeze_l_n")[9]));  // line 11 = row 9
  EXPECT_TRUE(std::isnan(t.col("link_status")[18]));
  ASSERT_EQ(t.warnings.size(), 2U);
  EXPECT_NE(t.warnings[1].find("run.csv:11"), std::string::npos) << t.warnings[1];
  EXPECT_NE(t.warnings[1].find("'squeeze_l_n'"), std::string::npos) << t.warnings[1];
  EXPECT_NE(t.warnings[1].find("3 cells"), std::string::npos) << t.warnings[1];
  EXPECT_NE(t.warnings[0].find("'link_status'"), std::string::npos) << t.warnings[0];
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot not found on PATH: install gnuplot-nox (scripts/setup.sh)";
  ReportOptions o;
  o.log_path = (d / "run.csv").string();
  o.out_dir = (d / "out").string();
  const ReportResult r = write_report(o);
  EXPECT_EQ(r.warnings, t.warnings);
  EXPECT_NE(slurp(d / "out" / "index.html").find("column 'squeeze_l_n'"), std::string::npos);
  const std::string sj = slurp(d / "out" / "summary.json");
  EXPECT_NE(sj.find("\"unparsable_cells\""), std::string::npos);
  EXPECT_NE(sj.find("\"first_line\": 11"), std::string::npos) << sj;
}

// The squeeze error of summary.json is measured from the lift start (dualarm sim's rule: both
// |f - f_d| < 1 N held 0.3 s after contact), not over the contact cycles at 0 N: a log with a
// 0 N contact transient (error -20 N) then a small error reports the small error's peak.
TEST(Report, TheSqueezeErrorSkipsTheContactTransient) {
  const fs::path d = fresh_report_dir("squeezewindow");
  // Contact at 0.2 s; 0 N until 0.3 s; then 19.8 / 20.2 N (error 0.2 N), with one 0.6 N blip at 1.0 s.
  write_log(d / "run.csv", 600, false, [](TelemetryRow& r) {
    r.grasp_faults = 0;
    if (r.t_s < 0.2) return;
    const bool contact = r.t_s < 0.3;
    const bool blip = std::abs(r.t_s - 1.0) < 1e-9;
    r.squeeze_n = {contact ? 0.0 : 19.8, contact ? 0.0 : (blip ? 20.6 : 20.2)};
  });
  const TelemetryTable t = read_telemetry_csv((d / "run.csv").string());
  const SqueezeWindow w = squeeze_window(t);
  EXPECT_EQ(w.name, "after_squeeze_settled");
  EXPECT_NEAR(w.t_start_s, 0.6, 1e-9);  // settled from 0.3 s, held 0.3 s
  if (!have_gnuplot()) GTEST_SKIP() << "gnuplot not found on PATH: install gnuplot-nox (scripts/setup.sh)";
  ReportOptions o;
  o.log_path = (d / "run.csv").string();
  o.out_dir = (d / "out").string();
  const ReportResult r = write_report(o);
  EXPECT_EQ(r.squeeze_window, "after_squeeze_settled");
  EXPECT_NEAR(r.squeeze_error_peak_n, 0.6, 1e-9);  // not the 20 N of the contact cycles
  EXPECT_GT(r.squeeze_error_rms_n, 0.19);
  EXPECT_LT(r.squeeze_error_rms_n, 0.22);
  const std::string sj = slurp(d / "out" / "summary.json");
  EXPECT_NE(sj.find("\"window\": \"after_squeeze_settled\""), std::string::npos) << sj;
  EXPECT_EQ(sj.find("squeeze_error_while_grasping"), std::string::npos);
  // The error panel plots the same window, and says so.
  EXPECT_NE(slurp(d / "out" / "squeeze.gp").find("from the lift start"), std::string::npos);
}

// The report's window starts where dualarm sim started the lift: the rule is the same, read from
// the log's columns (a real grasp run of the Large Ball, lockstep).
TEST(Report, TheSqueezeWindowStartsAtTheSimulatorsLiftStart) {
  const fs::path d = fresh_report_dir("simwindow");
  const control::DualArmModel model(control::sda10_params());
  GraspSimOptions g;
  g.scenario = "grasp";
  g.object = config::built_in_object("large_ball");
  g.cycle.squeeze.gain_m_s_n = 8e-4;
  g.log_path = (d / "run.csv").string();
  const GraspSimSummary s = run_grasp_sim(model, g);
  ASSERT_GT(s.t_lift_s, 0.0);
  const SqueezeWindow w = squeeze_window(read_telemetry_csv(g.log_path));
  EXPECT_NEAR(w.t_start_s, s.t_lift_s, 1e-9);
}

// An injected fault of the sidecar (kind@T) is drawn on every time axis as its own marker (grey
// dashed, "inj: KIND"), whether or not the monitor detected it; a label near the right edge goes
// left of its line.
TEST(Report, InjectedFaultsFromTheSidecarAreDrawn) {
  REQUIRE_GNUPLOT();
  const fs::path d = fresh_report_dir("injected");
  write_log(d / "run.csv", 600, false, [](TelemetryRow& r) { r.grasp_faults = 0; });  // nothing detected
  RunMetadata m;
  m.scenario = "grasp";
  m.faults = {"slip@0.4", "ft-stale@1.15", "bogus"};
  write_run_metadata((d / "run.csv").string(), m);
  ReportOptions o;
  o.log_path = (d / "run.csv").string();
  o.out_dir = (d / "out").string();
  const ReportResult r = write_report(o);
  EXPECT_TRUE(r.markers.empty());
  ASSERT_EQ(r.injections.size(), 2U);
  EXPECT_EQ(r.injections[0].kind, "slip");
  EXPECT_NEAR(r.injections[0].t_s, 0.4, 1e-12);
  ASSERT_EQ(r.warnings.size(), 1U);  // "bogus" is named
  EXPECT_NE(r.warnings[0].find("bogus"), std::string::npos);
  for (const char* fig : {"joints", "arm_errors", "squeeze", "object_pose"}) {
    const std::string gp = slurp(d / "out" / (std::string(fig) + ".gp"));
    EXPECT_NE(gp.find("set arrow 1 from 0.4, graph 0 to 0.4, graph 1 nohead lc rgb \"#7f7f7f\" dt 2"),
              std::string::npos)
        << fig;
    EXPECT_NE(gp.find("\"inj: slip\" at 0.4, graph 0.06 left"), std::string::npos) << fig;
    EXPECT_NE(gp.find("\"inj: ft-stale\" at 1.15, graph 0.06 right"), std::string::npos) << fig;  // 96 % of the range
  }
  // Not on the histograms (no time axis).
  const std::string timing = slurp(d / "out" / "timing.gp");
  std::size_t in_timing = 0;
  for (std::size_t at = timing.find("inj: slip"); at != std::string::npos; at = timing.find("inj: slip", at + 1))
    ++in_timing;
  EXPECT_EQ(in_timing, 1U);  // the missed-deadline panel only
  EXPECT_NE(slurp(d / "out" / "index.html").find("inj: KIND"), std::string::npos);
}

TEST(Report, WithoutGnuplotTheErrorNamesThePackage) {
  const fs::path d = fresh_report_dir("nognuplot");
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
  const fs::path d = fresh_report_dir("foreign");
  std::ofstream(d / "a.csv") << "";
  std::ofstream(d / "b.csv") << "time,x\n1,2\n";
  EXPECT_THROW((void)read_telemetry_csv((d / "a.csv").string()), ReportInputError);
  EXPECT_THROW((void)read_telemetry_csv((d / "b.csv").string()), ReportInputError);
}

// `dualarm paper --only fig8`: the fast 1-D experiment (0.2 s). The whole `dualarm paper` (the
// vision, grasp and whole-scenario experiments) takes about 25 s of wall time; it is run by hand
// (docs/paper.md).
TEST(Paper, Fig8IsWrittenWithItsTable) {
  REQUIRE_GNUPLOT();
  const fs::path d = fresh_report_dir("paper");
  std::vector<std::string> args{"dualarm", "paper", "--only", "fig8", "--out", (d / "p").string(), "--quiet"};
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  ASSERT_EQ(run_cli(static_cast<int>(argv.size()), argv.data()), 0);
  EXPECT_GT(fs::file_size(d / "p" / "fig8_zeta_f.png"), 1000U);
  // The table has the three zeta_f rows and no others (--only).
  std::stringstream table(slurp(d / "p" / "table.md"));
  std::string line;
  std::vector<std::string> rows;
  for (int no = 0; std::getline(table, line); ++no)
    if (no >= 2) rows.push_back(line);  // after the header and the |---| line
  ASSERT_EQ(rows.size(), 3U);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].rfind("| Fig. 8 | zeta_f = ", 0), 0U) << rows[i];
    EXPECT_NE(rows[i].find(i == 0 ? "0.10" : i == 1 ? "0.15" : "0.20"), std::string::npos) << rows[i];
  }
  EXPECT_EQ(expect_references_exist(d / "p"), 1);
  // An unknown experiment is refused.
  std::vector<std::string> bad{"dualarm", "paper", "--only", "fig99", "--out", (d / "q").string(), "--quiet"};
  std::vector<char*> bargv;
  for (auto& s : bad) bargv.push_back(s.data());
  EXPECT_NE(run_cli(static_cast<int>(bargv.size()), bargv.data()), 0);
}

}  // namespace
}  // namespace dualarm::firmware
