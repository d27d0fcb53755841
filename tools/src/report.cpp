// Run reports: CSV by column name -> data files + gnuplot scripts -> PNG/SVG, index.html, summary.json.
#include <dualarm/tools/report.hpp>

#include <dualarm/control/grasp_monitor.hpp>
#include <dualarm/control/robot_link.hpp>
#include <dualarm/control/status.hpp>
#include <dualarm/control/supervisor.hpp>
#include <dualarm/control/types.hpp>
#include <dualarm/firmware/grasp_cycle.hpp>

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

extern char** environ;

namespace dualarm::tools {
using namespace dualarm::firmware;
namespace {

namespace fs = std::filesystem;

// The log's grasp_phase value while grasping (GraspPhase::kGrasp, written as its number).
constexpr double kGraspPhase = static_cast<double>(static_cast<int>(GraspPhase::kGrasp));
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRad2Deg = 180.0 / std::numbers::pi;

// A gnuplot double-quoted string.
std::string gq(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out.push_back('\\');
    if (c == '\n') {
      out.append("\\n");
      continue;
    }
    out.push_back(c);
  }
  out.push_back('"');
  return out;
}

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

bool any_finite(const std::vector<double>& v) {
  return std::any_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

std::string slurp(std::istream& in) {
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string file_name(const std::string& path) { return fs::path(path).filename().string(); }

struct Stats {
  double p50 = kNaN, p99 = kNaN, max = kNaN;
  std::size_t n = 0;
};

Stats stats_of(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const auto at = [&v](double p) {
    const auto i = static_cast<std::size_t>(std::floor(p / 100.0 * static_cast<double>(v.size() - 1) + 0.5));
    return v[std::min(i, v.size() - 1)];
  };
  s.p50 = at(50.0);
  s.p99 = at(99.0);
  s.max = v.back();
  return s;
}

nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// Histogram of the finite values: (bin centre, count) columns, 40 bins over [min, max].
std::vector<std::vector<double>> histogram(const std::vector<double>& v) {
  std::vector<double> f;
  for (double x : v)
    if (std::isfinite(x)) f.push_back(x);
  if (f.empty()) return {{}, {}};
  const auto [lo_it, hi_it] = std::minmax_element(f.begin(), f.end());
  double lo = *lo_it, hi = *hi_it;
  if (hi - lo < 1e-9) {
    lo -= 0.5;
    hi += 0.5;
  }
  constexpr int kBins = 40;
  const double w = (hi - lo) / kBins;
  std::vector<double> centre(kBins), count(kBins, 0.0);
  for (int i = 0; i < kBins; ++i) centre[static_cast<std::size_t>(i)] = lo + (i + 0.5) * w;
  for (double x : f) {
    const int i = std::clamp(static_cast<int>((x - lo) / w), 0, kBins - 1);
    count[static_cast<std::size_t>(i)] += 1.0;
  }
  return {centre, count};
}

std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_./=:,@%+") ==
                        std::string::npos)
    return s;
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out.append("'\\''");
    else out.push_back(c);
  }
  out.push_back('\'');
  return out;
}

}  // namespace

// ---------------------------------------------------------------- the table

bool TelemetryTable::has(const std::string& name) const noexcept {
  return std::find(names.begin(), names.end(), name) != names.end();
}

const std::vector<double>& TelemetryTable::col(const std::string& name) const {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) throw ReportInputError(path + ": no column '" + name + "' in the header");
  return columns[static_cast<std::size_t>(it - names.begin())];
}

std::vector<std::string> required_report_columns() {
  std::vector<std::string> r{"cycle", "t_s"};
  for (const char* prefix : {"q_meas", "q_cmd"})
    for (int i = 0; i < control::kNumJoints; ++i)
      r.push_back(std::string(prefix).append("_").append(std::to_string(i)));
  for (const char* side : {"l", "r"})
    for (const char* c : {"rx", "ry", "rz", "px", "py", "pz"})
      r.push_back(std::string("e_").append(side).append("_").append(c));
  for (const char* c :
       {"pos_err_l_m", "pos_err_r_m", "rot_err_l_rad", "rot_err_r_rad", "control_status", "link_status"})
    r.emplace_back(c);
  return r;
}

TelemetryTable read_telemetry_csv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ReportInputError(path + ": cannot open the log: " + std::strerror(errno));
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string text = buf.str();
  TelemetryTable t;
  t.path = path;
  std::size_t pos = 0, line_no = 0;
  bool header = true;
  std::vector<double> cells;
  std::vector<std::uint8_t> bad;  // per cell of the current row: 1 = not a number
  std::vector<UnparsableCells> per_column;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    const bool has_newline = end != std::string::npos;
    if (!has_newline) end = text.size();
    std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (header) {
      std::stringstream ss(line);
      std::string name;
      while (std::getline(ss, name, ',')) t.names.push_back(name);
      if (t.names.size() < 2 || t.names.front() != "cycle")
        throw ReportInputError(path + ": line 1 is not a dualarm telemetry header (it must start with 'cycle,t_s')");
      t.columns.assign(t.names.size(), {});
      per_column.assign(t.names.size(), {});
      header = false;
      continue;
    }
    cells.clear();
    bad.clear();
    std::size_t p = 0;
    while (true) {
      const std::size_t c = line.find(',', p);
      const std::string cell = line.substr(p, c == std::string::npos ? std::string::npos : c - p);
      char* e = nullptr;
      const double v = std::strtod(cell.c_str(), &e);
      const bool not_a_number = cell.empty() || e == cell.c_str() || *e != '\0';
      cells.push_back(not_a_number ? kNaN : v);
      bad.push_back(not_a_number ? 1 : 0);
      if (c == std::string::npos) break;
      p = c + 1;
    }
    if (cells.size() != t.names.size()) {
      t.warnings.push_back(path + ":" + std::to_string(line_no) + ": " + std::to_string(cells.size()) +
                           " cells, the header has " + std::to_string(t.names.size()) +
                           (has_newline ? "" : " (the last row, truncated)") + ": row dropped");
      continue;
    }
    if (!has_newline) {
      // Same cell count but no newline: the last number itself may be cut short.
      t.warnings.push_back(path + ":" + std::to_string(line_no) +
                           ": the last row has no newline (the log was cut off mid-row): row dropped");
      continue;
    }
    for (std::size_t i = 0; i < cells.size(); ++i) {
      t.columns[i].push_back(cells[i]);
      if (bad[i] && per_column[i].count++ == 0) per_column[i].first_line = line_no;
    }
  }
  if (header) throw ReportInputError(path + ": empty file (no header line)");
  for (std::size_t i = 0; i < per_column.size(); ++i) {
    if (per_column[i].count == 0) continue;
    per_column[i].column = t.names[i];
    t.unparsable.push_back(per_column[i]);
    t.warnings.push_back(path + ":" + std::to_string(per_column[i].first_line) + ": column '" + t.names[i] + "': " +
                         std::to_string(per_column[i].count) + (per_column[i].count == 1 ? " cell is" : " cells are") +
                         " not a number (the first on this line), read as NaN (gaps in its curves)");
  }
  return t;
}

// ---------------------------------------------------------------- metadata

std::string metadata_path(const std::string& log_path) { return log_path + ".meta.json"; }

void write_run_metadata(const std::string& log_path, const RunMetadata& m) {
  nlohmann::json j;
  j["scenario"] = m.scenario;
  j["object"] = m.object;
  j["mode"] = m.mode;
  j["seed"] = m.seed;
  j["faults"] = m.faults;
  nlohmann::json g = nlohmann::json::array();
  for (const auto& [k, v] : m.gains) g.push_back({{"name", k}, {"value", v}});
  j["gains"] = g;
  j["dualarm_version"] = m.version;
  j["command_line"] = m.command_line;
  j["log"] = file_name(log_path);
  const std::string p = metadata_path(log_path);
  std::ofstream out(p);
  if (!out) throw std::runtime_error(p + ": cannot write the run metadata: " + std::strerror(errno));
  out << j.dump(2) << "\n";
}

std::optional<RunMetadata> read_run_metadata(const std::string& log_path) {
  const std::string p = metadata_path(log_path);
  std::ifstream in(p);
  if (!in) return std::nullopt;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    RunMetadata m;
    m.scenario = j.value("scenario", m.scenario);
    m.object = j.value("object", std::string());
    m.mode = j.value("mode", m.mode);
    m.seed = j.value("seed", std::uint64_t{0});
    m.faults = j.value("faults", std::vector<std::string>{});
    if (j.contains("gains"))
      for (const auto& g : j.at("gains"))
        m.gains.emplace_back(g.at("name").get<std::string>(), g.at("value").get<std::string>());
    m.version = j.value("dualarm_version", std::string("unknown"));
    m.command_line = j.value("command_line", std::string());
    return m;
  } catch (const nlohmann::json::exception& e) {
    throw ReportInputError(p + ": malformed run metadata: " + e.what());
  }
}

std::string current_command_line() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  const std::string all = slurp(in);
  std::string out;
  std::size_t p = 0;
  while (p < all.size()) {
    const std::size_t e = all.find('\0', p);
    const std::string arg = all.substr(p, e == std::string::npos ? std::string::npos : e - p);
    if (!out.empty()) out.push_back(' ');
    out.append(shell_quote(arg));
    if (e == std::string::npos) break;
    p = e + 1;
  }
  return out;
}

std::string describe(const RunMetadata& m) {
  std::string s;
  if (!m.object.empty()) s.append("object ").append(m.object).append(" | ");
  s.append("scenario ")
      .append(m.scenario)
      .append(" | ")
      .append(m.mode)
      .append(" | seed ")
      .append(std::to_string(m.seed));
  if (!m.faults.empty()) {
    s.append(" | faults");
    for (const auto& f : m.faults) s.append(" ").append(f);
  }
  // Gains on lines of at most ~120 characters (figure titles).
  std::size_t line = 0;
  for (const auto& [k, v] : m.gains) {
    const std::string item = k + " " + v;
    if (line == 0 || line + item.size() > 120) {
      s.append("\n");
      line = 0;
    } else {
      s.append(", ");
    }
    s.append(item);
    line += item.size() + 2;
  }
  return s;
}

// ---------------------------------------------------------------- gnuplot

namespace {

// Marker lines and labels of one time panel. Labels of detected faults sit at the top (red),
// those of injected faults at the bottom (grey), boxed (opaque) so curves do not hide them; a label
// past 85 % of the figure's time range goes left of its line (right-aligned) so it is not clipped
// at the right edge; labels closer than 12 % of the range to the previous one in the same row move
// one row inward.
void append_markers(std::string& s, const Figure& f, const Panel& p) {
  std::vector<TimeMarker> detected = f.markers;
  detected.insert(detected.end(), p.markers.begin(), p.markers.end());
  std::stable_sort(detected.begin(), detected.end(),
                   [](const TimeMarker& a, const TimeMarker& b) { return a.t_s < b.t_s; });
  const bool have_range = std::isfinite(f.t_min_s) && std::isfinite(f.t_max_s) && f.t_max_s > f.t_min_s;
  const auto frac = [&](double t) { return have_range ? (t - f.t_min_s) / (f.t_max_s - f.t_min_s) : 0.0; };
  int tag = 1;
  const auto draw = [&](double t_s, const std::string& label, const char* colour, const char* dash, double y0,
                        double dy, std::vector<double>& last_in_row) {
    s.append("set arrow ")
        .append(std::to_string(tag))
        .append(" from ")
        .append(num(t_s))
        .append(", graph 0 to ")
        .append(num(t_s))
        .append(", graph 1 nohead lc rgb \"")
        .append(colour)
        .append("\" ")
        .append(dash)
        .append(" lw 1\n");
    const double x = frac(t_s);
    std::size_t row = 0;
    while (row < last_in_row.size() && std::abs(x - last_in_row[row]) < 0.12) ++row;
    if (row == last_in_row.size()) last_in_row.push_back(x);
    else last_in_row[row] = x;
    const bool right = have_range && x > 0.85;
    s.append("set label ")
        .append(std::to_string(100 + tag))
        .append(" ")
        .append(gq(label))
        .append(" at ")
        .append(num(t_s))
        .append(", graph ")
        .append(num(y0 + dy * static_cast<double>(row)))
        .append(right ? " right offset -0.5,0" : " left offset 0.5,0")
        .append(" boxed front tc rgb \"")
        .append(colour)
        .append("\" font \",7\"\n");
    ++tag;
  };
  std::vector<double> rows_top, rows_bottom;
  for (const TimeMarker& m : detected) draw(m.t_s, m.label, "#d62728", "dt 3", 0.93, -0.08, rows_top);
  for (const InjectedMarker& m : f.injections)
    draw(m.t_s, "inj: " + m.kind, "#7f7f7f", "dt 2", 0.06, 0.08, rows_bottom);
}

}  // namespace

std::string gnuplot_script(const Figure& f) {
  std::string s;
  s.append("# ")
      .append(f.name)
      .append(": made by dualarm ")
      .append(kDualarmVersion)
      .append(". Re-run: gnuplot ")
      .append(f.name)
      .append(".gp (in this folder)\n");
  s.append("set datafile missing 'NaN'\n");
  s.append("set style textbox opaque noborder margins 0.5,0.5\n");
  s.append("do for [fmt in ").append(f.svg ? "\"png svg\"" : "\"png\"").append("] {\n");
  s.append("if (fmt eq \"png\") {\n  set terminal pngcairo size ")
      .append(std::to_string(f.width_px))
      .append(",")
      .append(std::to_string(f.height_px))
      .append(" noenhanced font \"sans,9\"\n  set output ")
      .append(gq(f.name + ".png"))
      .append("\n} else {\n  set terminal svg size ")
      .append(std::to_string(f.width_px))
      .append(",")
      .append(std::to_string(f.height_px))
      .append(" noenhanced font \"sans,9\" dynamic\n  set output ")
      .append(gq(f.name + ".svg"))
      .append("\n}\n");
  std::string title = f.title;
  if (!f.subtitle.empty()) title.append("\n").append(f.subtitle);
  s.append("set multiplot layout ")
      .append(std::to_string(f.rows))
      .append(",")
      .append(std::to_string(f.cols))
      .append(" title ")
      .append(gq(title))
      .append("\n");
  const bool have_range = std::isfinite(f.t_min_s) && std::isfinite(f.t_max_s) && f.t_max_s > f.t_min_s;
  // Keys go outside, below the plot, so they cover no curve and no marker label; every panel gets
  // the same left and right margins, so the plot areas of stacked panels line up and a time sits at
  // one horizontal position in each.
  for (const Panel& p : f.panels) {
    s.append(
        "unset arrow; unset label; unset logscale; set autoscale; set border; set tics; set grid; "
        "set key outside below center horizontal font \",8\"; set lmargin 11; set rmargin 4\n");
    s.append("set title ")
        .append(gq(p.title))
        .append("\nset xlabel ")
        .append(gq(p.xlabel))
        .append("\nset ylabel ")
        .append(gq(p.ylabel))
        .append("\n");
    if (p.time_axis) {
      if (have_range) s.append("set xrange [").append(num(f.t_min_s)).append(":").append(num(f.t_max_s)).append("]\n");
      append_markers(s, f, p);
    }
    if (p.series.empty()) {
      s.append("unset border; unset tics; unset grid; set xlabel \"\"; set ylabel \"\"\n");
      s.append("set label 99 ")
          .append(gq(p.empty_note.empty() ? "no data" : p.empty_note))
          .append(" at graph 0.5, graph 0.5 center\nplot [0:1][0:1] 2 notitle\n");
      continue;
    }
    for (const std::string& e : p.extra) s.append(e).append("\n");
    s.append("plot ");
    for (std::size_t i = 0; i < p.series.size(); ++i) {
      const Series& x = p.series[i];
      if (i > 0) s.append(", \\\n     ");
      s.append(gq(x.data_file))
          .append(" using ")
          .append(std::to_string(x.x))
          .append(":")
          .append(std::to_string(x.y))
          .append(" with ")
          .append(x.style)
          .append(x.title.empty() ? " notitle" : " title " + gq(x.title));
    }
    s.append("\n");
  }
  s.append("unset multiplot\nset output\n}\n");
  return s;
}

std::string find_gnuplot() {
  if (const char* env = std::getenv("DUALARM_GNUPLOT"); env != nullptr && *env != '\0')
    return ::access(env, X_OK) == 0 ? std::string(env) : std::string();
  const char* path = std::getenv("PATH");
  std::stringstream ss(path != nullptr ? path : "/usr/bin:/bin");
  std::string d;
  while (std::getline(ss, d, ':')) {
    if (d.empty()) continue;
    const std::string c = d + "/gnuplot";
    if (::access(c.c_str(), X_OK) == 0) return c;
  }
  return {};
}

void render_figure(const std::string& dir, const Figure& figure) {
  const std::string exe = find_gnuplot();
  if (exe.empty())
    throw std::runtime_error(
        "gnuplot not found on PATH (install the Debian package gnuplot-nox: scripts/setup.sh, "
        "or set DUALARM_GNUPLOT); the data files and scripts are in " +
        dir);
  const std::string script = figure.name + ".gp";
  {
    std::ofstream out(fs::path(dir) / script);
    if (!out) throw std::runtime_error((fs::path(dir) / script).string() + ": cannot write");
    out << gnuplot_script(figure);
  }
  const std::string abs_dir = fs::absolute(dir).string();
  const std::string log = (fs::path(abs_dir) / (figure.name + ".gnuplot.log")).string();
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addchdir_np(&fa, abs_dir.c_str());
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::string a0 = exe, a1 = script;
  std::array<char*, 3> argv{a0.data(), a1.data(), nullptr};
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error(exe + ": cannot start gnuplot: " + std::strerror(rc));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  std::ifstream lf(log);
  const std::string msg = slurp(lf);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("gnuplot failed on " + (fs::path(dir) / script).string() + ":\n" + msg);
  if (msg.empty()) fs::remove(log);
}

void write_data_file(const std::string& dir, const std::string& name, const std::string& header,
                     const std::vector<std::vector<double>>& cols) {
  const std::string p = (fs::path(dir) / name).string();
  std::FILE* f = std::fopen(p.c_str(), "w");
  if (f == nullptr) throw std::runtime_error(p + ": cannot write: " + std::strerror(errno));
  std::fprintf(f, "# %s\n", header.c_str());
  const std::size_t n = cols.empty() ? 0 : cols.front().size();
  for (std::size_t r = 0; r < n; ++r) {
    for (std::size_t c = 0; c < cols.size(); ++c) {
      const double v = cols[c][r];
      if (c > 0) std::fputc(' ', f);
      if (std::isfinite(v)) std::fprintf(f, "%.9g", v);
      else std::fputs("NaN", f);
    }
    std::fputc('\n', f);
  }
  std::fclose(f);
}

std::vector<TimeMarker> fault_markers(const TelemetryTable& t) {
  std::vector<TimeMarker> out;
  const auto& time = t.col("t_s");
  const std::size_t n = t.rows();
  if (t.has("grasp_faults")) {
    const auto& gf = t.col("grasp_faults");
    std::uint32_t prev = 0;
    for (std::size_t r = 0; r < n; ++r) {
      if (!std::isfinite(gf[r])) continue;
      const auto bits = static_cast<std::uint32_t>(gf[r]);
      const std::uint32_t rising = bits & ~prev;
      for (std::size_t b = 0; b < control::kNumGraspFaults; ++b)
        if ((rising >> b) & 1U) out.push_back({time[r], control::to_string(static_cast<control::GraspFault>(b))});
      prev = bits;
    }
  }
  const auto& cs = t.col("control_status");
  const auto& ls = t.col("link_status");
  double prev_c = 0.0, prev_l = 0.0;
  for (std::size_t r = 0; r < n; ++r) {
    if (std::isfinite(cs[r]) && cs[r] != prev_c) {
      if (cs[r] != 0.0)
        out.push_back(
            {time[r], std::string("control ")
                          .append(control::to_string(static_cast<control::Status>(static_cast<int>(cs[r]))))});
      prev_c = cs[r];
    }
    if (std::isfinite(ls[r]) && ls[r] != prev_l) {
      const auto s = static_cast<control::LinkStatus>(static_cast<int>(ls[r]));
      if (s == control::LinkStatus::kLost || s == control::LinkStatus::kRejected || s == control::LinkStatus::kError)
        out.push_back({time[r], std::string("link ").append(control::to_string(s))});
      prev_l = ls[r];
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const TimeMarker& a, const TimeMarker& b) { return a.t_s < b.t_s; });
  return out;
}

std::string html_escape(const std::string& text) {
  std::string o;
  for (char c : text) {
    switch (c) {
      case '&': o.append("&amp;"); break;
      case '<': o.append("&lt;"); break;
      case '>': o.append("&gt;"); break;
      case '"': o.append("&quot;"); break;
      default: o.push_back(c);
    }
  }
  return o;
}

std::string base64_encode(const std::string& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t v = (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i])) << 16) |
                            (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i + 1])) << 8) |
                            static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i + 2]));
    for (int k = 3; k >= 0; --k) out.push_back(kAlphabet[(v >> (6 * k)) & 0x3FU]);
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    std::uint32_t v = static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i])) << 16;
    if (rest == 2) v |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i + 1])) << 8;
    out.push_back(kAlphabet[(v >> 18) & 0x3FU]);
    out.push_back(kAlphabet[(v >> 12) & 0x3FU]);
    out.push_back(rest == 2 ? kAlphabet[(v >> 6) & 0x3FU] : '=');
    out.push_back('=');
  }
  return out;
}

std::string png_data_uri(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read the figure to embed it in the page: " + std::strerror(errno));
  return "data:image/png;base64," + base64_encode(slurp(in));
}

std::vector<InjectedMarker> injected_markers(const std::vector<std::string>& faults,
                                             std::vector<std::string>* warnings) {
  std::vector<InjectedMarker> out;
  for (const std::string& f : faults) {
    const auto at = f.rfind('@');
    const std::string t = at == std::string::npos ? std::string() : f.substr(at + 1);
    char* end = nullptr;
    const double t_s = t.empty() ? kNaN : std::strtod(t.c_str(), &end);
    if (at == std::string::npos || at == 0 || t.empty() || *end != '\0' || !std::isfinite(t_s) || t_s < 0.0) {
      if (warnings != nullptr)
        warnings->push_back("metadata fault '" + f +
                            "' is not KIND@T (T in seconds): not drawn as an injection marker");
      continue;
    }
    out.push_back({t_s, f.substr(0, at)});
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const InjectedMarker& a, const InjectedMarker& b) { return a.t_s < b.t_s; });
  return out;
}

SqueezeWindow squeeze_window(const TelemetryTable& t) {
  SqueezeWindow w;
  const std::size_t n = t.rows();
  w.in.assign(n, 0);
  for (const char* c : {"grasp_phase", "squeeze_l_n", "squeeze_r_n", "squeeze_setpoint_l_n", "squeeze_setpoint_r_n"})
    if (!t.has(c)) return w;
  const auto& time = t.col("t_s");
  const auto& ph = t.col("grasp_phase");
  // Whole scenario: the supervisor's states while the object is carried (mission.cpp's statistics).
  bool mission = false;
  if (t.has("sup_state")) {
    const auto& st = t.col("sup_state");
    mission = std::any_of(st.begin(), st.end(), [](double v) {
      return v == static_cast<double>(static_cast<int>(control::MissionState::kLift));
    });
    if (mission) {
      w.name = "while_carried";
      w.rule =
          "while carried: supervisor state lift, home, ready, teleop or pause, grasp phase grasp (as dualarm sim's "
          "whole-scenario summary)";
      for (std::size_t r = 0; r < n; ++r) {
        const double v = st[r];
        const bool carried = ph[r] == kGraspPhase &&
                             v >= static_cast<double>(static_cast<int>(control::MissionState::kLift)) &&
                             v <= static_cast<double>(static_cast<int>(control::MissionState::kPause));
        w.in[r] = carried ? 1 : 0;
      }
    }
  }
  if (!mission) {
    w.name = "after_squeeze_settled";
    w.rule =
        "from the lift start (both |f - f_d| < 1 N held 0.3 s after contact, or 4 s after contact: dualarm sim's "
        "lift rule) to the end of the grasp phase";
    const auto& fL = t.col("squeeze_l_n");
    const auto& fR = t.col("squeeze_r_n");
    const auto& sL = t.col("squeeze_setpoint_l_n");
    const auto& sR = t.col("squeeze_setpoint_r_n");
    double t_contact = kNaN, settle_since = kNaN;
    bool started = false;
    for (std::size_t r = 0; r < n; ++r) {
      if (ph[r] != kGraspPhase) {
        if (started) break;  // the grasp ended (release, fault): the window ends with it
        t_contact = settle_since = kNaN;
        continue;
      }
      if (!std::isfinite(t_contact)) t_contact = time[r];
      if (!started) {
        const bool ok = std::abs(fL[r] - sL[r]) < 1.0 && std::abs(fR[r] - sR[r]) < 1.0;
        settle_since = ok ? (std::isfinite(settle_since) ? settle_since : time[r]) : kNaN;
        // The tolerance keeps 0.3 s of 2 ms rows (150 of them) from missing by a rounding.
        started = (std::isfinite(settle_since) && time[r] - settle_since >= 0.3 - 1e-9) || time[r] - t_contact > 4.0;
      }
      w.in[r] = started ? 1 : 0;
    }
  }
  for (std::size_t r = 0; r < n; ++r)
    if (w.in[r]) {
      w.t_start_s = time[r];
      break;
    }
  return w;
}

// ---------------------------------------------------------------- the per-run report

namespace {

struct Built {
  Figure figure;
  ReportFigureInfo info;
  std::vector<std::string> data_files;
};

// Euler angles (Z-Y-X: yaw about z_B, then pitch, then roll) of a w,x,y,z quaternion [deg]; NaN if zero.
std::array<double, 3> rpy_deg(double w, double x, double y, double z) {
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  if (!(n > 1e-9)) return {kNaN, kNaN, kNaN};
  w /= n, x /= n, y /= n, z /= n;
  const double roll = std::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
  const double pitch = std::asin(std::clamp(2.0 * (w * y - z * x), -1.0, 1.0));
  const double yaw = std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
  return {roll * kRad2Deg, pitch * kRad2Deg, yaw * kRad2Deg};
}

// Pose columns (prefix_x.. prefix_qz) -> x,y,z [mm], roll,pitch,yaw [deg]; all NaN where the
// quaternion is zero (no estimate yet).
}  // namespace

std::array<std::vector<double>, 6> pose_mm_deg(const TelemetryTable& t, const std::string& prefix) {
  std::array<std::vector<double>, 6> out;
  const auto& px = t.col(prefix + "_x");
  const auto& py = t.col(prefix + "_y");
  const auto& pz = t.col(prefix + "_z");
  const auto& qw = t.col(prefix + "_qw");
  const auto& qx = t.col(prefix + "_qx");
  const auto& qy = t.col(prefix + "_qy");
  const auto& qz = t.col(prefix + "_qz");
  for (std::size_t r = 0; r < t.rows(); ++r) {
    // A zero quaternion, or a position exactly at the origin, is "no pose yet" (before the grasp).
    auto e = rpy_deg(qw[r], qx[r], qy[r], qz[r]);
    const bool ok = std::isfinite(e[0]) && !(px[r] == 0.0 && py[r] == 0.0 && pz[r] == 0.0);
    if (!ok) e = {kNaN, kNaN, kNaN};
    out[0].push_back(ok ? px[r] * 1e3 : kNaN);
    out[1].push_back(ok ? py[r] * 1e3 : kNaN);
    out[2].push_back(ok ? pz[r] * 1e3 : kNaN);
    for (std::size_t k = 0; k < 3; ++k) out[3 + k].push_back(e[k]);
  }
  return out;
}

namespace {

std::array<std::vector<double>, 6> pose_columns(const TelemetryTable& t, const std::string& prefix) {
  return pose_mm_deg(t, prefix);
}

bool has_all(const TelemetryTable& t, const std::string& prefix) {
  for (const char* c : {"x", "y", "z", "qw", "qx", "qy", "qz"})
    if (!t.has(prefix + "_" + c)) return false;
  return true;
}

std::string style(int color, bool dashed = false) {
  return std::string("lines lw 1.2 lc ").append(std::to_string(color)).append(dashed ? " dt 2" : "");
}

}  // namespace

ReportResult write_report(const ReportOptions& o) {
  ReportResult res;
  const TelemetryTable t = read_telemetry_csv(o.log_path);
  for (const std::string& c : required_report_columns())
    if (!t.has(c)) throw ReportInputError(o.log_path + ": required column '" + c + "' is missing from the header");
  if (t.rows() == 0) throw ReportInputError(o.log_path + ": no complete data rows");
  res.warnings = t.warnings;
  for (const auto& w : t.warnings)
    if (o.progress != nullptr) std::fprintf(o.progress, "dualarm report: warning: %s\n", w.c_str());
  res.rows = t.rows();
  const std::optional<RunMetadata> meta = read_run_metadata(o.log_path);
  res.has_metadata = meta.has_value();
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) throw std::runtime_error(o.out_dir + ": cannot create the report folder: " + ec.message());

  const auto& time = t.col("t_s");
  res.duration_s = time.back() - time.front();
  res.markers = fault_markers(t);
  if (meta) {
    std::vector<std::string> w;
    res.injections = injected_markers(meta->faults, &w);
    for (const auto& x : w) {
      res.warnings.push_back(metadata_path(o.log_path) + ": " + x);
      if (o.progress != nullptr) std::fprintf(o.progress, "dualarm report: warning: %s\n", res.warnings.back().c_str());
    }
  }
  const SqueezeWindow sq_window = squeeze_window(t);
  const std::string subtitle =
      meta ? describe(*meta)
           : std::string("no metadata (").append(file_name(metadata_path(o.log_path))).append(" not found)");
  const std::size_t n = t.rows();
  // Dense curves (15 joints) are thinned to at most ~20000 points; forces and poses keep every row.
  const std::size_t stride = std::max<std::size_t>(1, (n + 19999) / 20000);
  const auto thin = [&](const std::vector<double>& v, double scale) {
    std::vector<double> out;
    for (std::size_t r = 0; r < n; r += stride) out.push_back(v[r] * scale);
    return out;
  };
  std::vector<Built> figs;
  const auto base = [&](const std::string& name, const std::string& title, int rows, int cols, int h) {
    Built b;
    b.figure.name = name;
    b.figure.title = title;
    b.figure.subtitle = subtitle;
    b.figure.rows = rows;
    b.figure.cols = cols;
    b.figure.height_px = h;
    b.figure.markers = res.markers;
    b.figure.injections = res.injections;
    b.figure.t_min_s = time.front();
    b.figure.t_max_s = time.back();
    b.info.name = name;
    b.info.title = title;
    return b;
  };

  // 1. Joints.
  {
    Built b = base("joints", "Joint angles: measured (solid) and commanded (dashed)", 3, 1, 900);
    std::vector<std::vector<double>> cols{thin(time, 1.0)};
    std::string header = "t_s";
    for (const char* prefix : {"q_meas", "q_cmd"})
      for (int i = 0; i < control::kNumJoints; ++i) {
        const std::string c = std::string(prefix).append("_").append(std::to_string(i));
        cols.push_back(thin(t.col(c), kRad2Deg));
        header.append(" ").append(c).append("_deg");
      }
    write_data_file(o.out_dir, "joints.dat", header, cols);
    b.data_files.push_back("joints.dat");
    const std::array<const char*, 7> jn{"S", "L", "E", "U", "R", "B", "T"};
    Panel torso{"torso", "time [s]", "angle [deg]", {}, true, {}, {}};
    torso.series.push_back({"joints.dat", 1, 2, "torso", style(1)});
    torso.series.push_back({"joints.dat", 1, 2 + control::kNumJoints, "", style(1, true)});
    b.figure.panels.push_back(torso);
    for (int arm = 0; arm < 2; ++arm) {
      Panel p{arm == 0 ? "left arm" : "right arm", "time [s]", "angle [deg]", {}, true, {}, {}};
      for (int j = 0; j < 7; ++j) {
        const int qi = 1 + arm * 7 + j;
        p.series.push_back({"joints.dat", 1, 2 + qi, jn[static_cast<std::size_t>(j)], style(j + 1)});
        p.series.push_back({"joints.dat", 1, 2 + control::kNumJoints + qi, "", style(j + 1, true)});
      }
      b.figure.panels.push_back(p);
    }
    b.info.made = true;
    figs.push_back(b);
  }

  // 2. Per-arm position and orientation error (Figs. 17, 18 layout).
  {
    Built b = base("arm_errors", "Tool pose error per arm (the layout of the paper's Figs. 17, 18)", 2, 2, 700);
    std::vector<std::vector<double>> cols{thin(time, 1.0)};
    std::string header = "t_s";
    for (const char* side : {"l", "r"}) {
      for (const char* c : {"px", "py", "pz"}) {
        cols.push_back(thin(t.col(std::string("e_").append(side).append("_").append(c)), 1e3));
        header.append(" e_").append(side).append("_").append(c).append("_mm");
      }
      for (const char* c : {"rx", "ry", "rz"}) {
        cols.push_back(thin(t.col(std::string("e_").append(side).append("_").append(c)), 2.0));
        header.append(" 2sigma_").append(side).append("_").append(c).append("_rad");
      }
    }
    for (const char* c : {"pos_err_l_m", "pos_err_r_m"}) {
      cols.push_back(thin(t.col(c), 1e3));
      header.append(" ").append(c).append("_mm");
    }
    for (const char* c : {"rot_err_l_rad", "rot_err_r_rad"}) {
      cols.push_back(thin(t.col(c), 1.0));
      header.append(" ").append(c);
    }
    write_data_file(o.out_dir, "arm_errors.dat", header, cols);
    b.data_files.push_back("arm_errors.dat");
    for (int arm = 0; arm < 2; ++arm) {
      const int c0 = 2 + arm * 6;
      const char* name = arm == 0 ? "left" : "right";
      Panel pos{std::string(name).append(" tool: position error"), "time [s]", "error [mm]", {}, true, {}, {}};
      pos.series = {{"arm_errors.dat", 1, c0, "x", style(1)},
                    {"arm_errors.dat", 1, c0 + 1, "y", style(2)},
                    {"arm_errors.dat", 1, c0 + 2, "z", style(3)},
                    {"arm_errors.dat", 1, 14 + arm, "|e_p|", style(8, true)}};
      Panel rot{std::string(name).append(" tool: orientation error"),
                "time [s]",
                "2 sigma ~ rotation vector [rad]",
                {},
                true,
                {},
                {}};
      rot.series = {{"arm_errors.dat", 1, c0 + 3, "x", style(1)},
                    {"arm_errors.dat", 1, c0 + 4, "y", style(2)},
                    {"arm_errors.dat", 1, c0 + 5, "z", style(3)},
                    {"arm_errors.dat", 1, 16 + arm, "angle", style(8, true)}};
      b.figure.panels.push_back(pos);
      b.figure.panels.push_back(rot);
    }
    b.info.made = true;
    figs.push_back(b);
  }

  // 3. Squeeze (Figs. 20-22).
  {
    Built b = base("squeeze", "Squeeze forces against their set-points, and the squeeze error (Figs. 20-22)", 2, 1,
                   700);
    const std::vector<std::string> need{"grasp_phase", "squeeze_l_n", "squeeze_r_n", "squeeze_setpoint_l_n",
                                        "squeeze_setpoint_r_n"};
    std::string missing;
    for (const auto& c : need)
      if (!t.has(c)) missing.append(missing.empty() ? "" : ", ").append(c);
    if (!missing.empty()) {
      b.info.note = "not plotted: the log has no squeeze columns (" + missing + ")";
    } else {
      const auto& ph = t.col("grasp_phase");
      bool grasping = false;
      for (double v : ph) grasping = grasping || v == kGraspPhase;
      if (!grasping) {
        b.info.note = "not plotted: no grasp in this log (grasp_phase never reaches grasp): a free-motion run";
      } else {
        std::vector<double> eL(n), eR(n);
        const auto& fL = t.col("squeeze_l_n");
        const auto& fR = t.col("squeeze_r_n");
        const auto& sL = t.col("squeeze_setpoint_l_n");
        const auto& sR = t.col("squeeze_setpoint_r_n");
        std::vector<double> sLg(n), sRg(n);
        // The error is plotted over summary.json's window (the contact transient is in the force
        // panel); if the window is empty, over the whole grasp.
        const bool windowed = std::isfinite(sq_window.t_start_s);
        for (std::size_t r = 0; r < n; ++r) {
          const bool g = ph[r] == kGraspPhase;
          const bool e = windowed ? sq_window.in[r] : g;
          eL[r] = e ? fL[r] - sL[r] : kNaN;
          eR[r] = e ? fR[r] - sR[r] : kNaN;
          sLg[r] = g ? sL[r] : kNaN;
          sRg[r] = g ? sR[r] : kNaN;
        }
        write_data_file(
            o.out_dir, "squeeze.dat",
            "t_s f_L_n f_L_setpoint_n f_R_n f_R_setpoint_n e_L_n e_R_n (set-points while grasping; errors " +
                (windowed ? "over the window: " + sq_window.rule : std::string("while grasping")) + ")",
            {time, fL, sLg, fR, sRg, eL, eR});
        b.data_files.push_back("squeeze.dat");
        Panel f{"squeeze force per pad", "time [s]", "force [N]", {}, true, {}, {}};
        f.series = {{"squeeze.dat", 1, 2, "f_L", style(1)},
                    {"squeeze.dat", 1, 3, "f_L set-point", style(1, true)},
                    {"squeeze.dat", 1, 4, "f_R", style(2)},
                    {"squeeze.dat", 1, 5, "f_R set-point", style(2, true)}};
        Panel e{windowed ? (sq_window.name == "while_carried"
                                ? "squeeze error f - f_d while carried (lift to release), from t = "
                                : "squeeze error f - f_d from the lift start (the squeeze settled) at t = ") +
                               num(sq_window.t_start_s) + " s: the window of summary.json"
                         : std::string("squeeze error f - f_d while grasping (the squeeze never settled)"),
                "time [s]",
                "error [N]",
                {},
                true,
                {},
                {}};
        e.series = {{"squeeze.dat", 1, 6, "e_L", style(1)}, {"squeeze.dat", 1, 7, "e_R", style(2)}};
        b.figure.panels = {f, e};
        b.info.made = true;
      }
    }
    figs.push_back(b);
  }

  // 4. The object's pose, true against estimated.
  {
    Built b = base("object_pose", "Object pose in B: true (solid) against estimated (dashed)", 2, 3, 700);
    if (!has_all(t, "obj_est") || !has_all(t, "obj_true")) {
      b.info.note = "not plotted: the log has no obj_est_* / obj_true_* columns";
    } else {
      const auto est = pose_columns(t, "obj_est");
      const auto tru = pose_columns(t, "obj_true");
      bool any = false;
      for (const auto& v : est) any = any || any_finite(v);
      for (const auto& v : tru) any = any || any_finite(v);
      if (!any) {
        b.info.note = "not plotted: no object pose in this log (no grasp: the object columns are zero)";
      } else {
        std::vector<std::vector<double>> cols{time};
        for (const auto& v : tru) cols.push_back(v);
        for (const auto& v : est) cols.push_back(v);
        write_data_file(o.out_dir, "object_pose.dat",
                        "t_s true_x_mm true_y_mm true_z_mm true_roll_deg true_pitch_deg true_yaw_deg est_x_mm est_y_mm "
                        "est_z_mm est_roll_deg est_pitch_deg est_yaw_deg (yaw-pitch-roll about z_B, y, x)",
                        cols);
        b.data_files.push_back("object_pose.dat");
        const std::array<const char*, 6> ax{"x", "y", "z", "roll", "pitch", "yaw"};
        for (int k = 0; k < 6; ++k) {
          Panel p{
              ax[static_cast<std::size_t>(k)], "time [s]", k < 3 ? "position [mm]" : "angle [deg]", {}, true, {}, {}};
          if (any_finite(tru[static_cast<std::size_t>(k)]))
            p.series.push_back({"object_pose.dat", 1, 2 + k, "true", style(1)});
          if (any_finite(est[static_cast<std::size_t>(k)]))
            p.series.push_back({"object_pose.dat", 1, 8 + k, "estimated", style(2, true)});
          b.figure.panels.push_back(p);
        }
        b.info.made = true;
      }
    }
    figs.push_back(b);
  }

  // 5. The operator's command against the object (Fig. 23).
  {
    Built b = base("operator", "Operator command (dashed) against the object (solid) (Fig. 23)", 2, 3, 700);
    if (!has_all(t, "obj_cmd")) {
      b.info.note =
          "not plotted: the log has no obj_cmd_* columns (the operator's commanded object pose; logs of "
          "runs with the operator have them)";
    } else {
      const auto cmd = pose_columns(t, "obj_cmd");
      std::array<std::vector<double>, 6> obj;
      std::string which = "true";
      if (has_all(t, "obj_true")) obj = pose_columns(t, "obj_true");
      if (!any_finite(obj[0]) && has_all(t, "obj_est")) {
        obj = pose_columns(t, "obj_est");
        which = "estimated";
      }
      bool any = false;
      for (const auto& v : cmd) any = any || any_finite(v);
      if (!any) {
        b.info.note = "not plotted: the obj_cmd_* columns hold no command (all zero)";
      } else {
        std::vector<std::vector<double>> cols{time};
        for (const auto& v : cmd) cols.push_back(v);
        for (const auto& v : obj) cols.push_back(v);
        write_data_file(o.out_dir, "operator.dat",
                        "t_s cmd_x_mm cmd_y_mm cmd_z_mm cmd_roll_deg cmd_pitch_deg cmd_yaw_deg obj_x_mm obj_y_mm "
                        "obj_z_mm obj_roll_deg obj_pitch_deg obj_yaw_deg (object: " +
                            which + ")",
                        cols);
        b.data_files.push_back("operator.dat");
        const std::array<const char*, 6> ax{"x", "y", "z", "roll", "pitch", "yaw"};
        for (int k = 0; k < 6; ++k) {
          Panel p{
              ax[static_cast<std::size_t>(k)], "time [s]", k < 3 ? "position [mm]" : "angle [deg]", {}, true, {}, {}};
          if (any_finite(obj[static_cast<std::size_t>(k)]))
            p.series.push_back({"operator.dat", 1, 8 + k, "object (" + which + ")", style(1)});
          if (any_finite(cmd[static_cast<std::size_t>(k)]))
            p.series.push_back({"operator.dat", 1, 2 + k, "command", style(2, true)});
          b.figure.panels.push_back(p);
        }
        b.info.made = true;
      }
    }
    figs.push_back(b);
  }

  // 6. Cycle timing.
  nlohmann::json timing_json;
  {
    Built b = base("timing", "Cycle timing", 2, 2, 700);
    const std::vector<std::string> need{"wake_latency_us", "period_us", "compute_us", "missed"};
    std::string missing;
    for (const auto& c : need)
      if (!t.has(c)) missing.append(missing.empty() ? "" : ", ").append(c);
    if (!missing.empty()) {
      b.info.note = "not plotted: the log has no timing columns (" + missing + ")";
    } else {
      const auto& missed = t.col("missed");
      std::vector<double> cum(n);
      double total = 0.0;
      for (std::size_t r = 0; r < n; ++r) {
        if (std::isfinite(missed[r])) total += missed[r];
        cum[r] = total;
      }
      bool wall = false;
      for (double v : t.col("wake_latency_us")) wall = wall || (std::isfinite(v) && v != 0.0);
      const std::array<const char*, 3> names{"wake_latency_us", "compute_us", "period_us"};
      const std::array<const char*, 3> titles{"wake latency (wake - deadline)", "compute time per cycle",
                                              "period (wake - previous wake)"};
      const std::array<const char*, 3> xlabels{"wake latency [us]", "compute time [us]", "period [us]"};
      for (std::size_t k = 0; k < 3; ++k) {
        const auto h = histogram(t.col(names[k]));
        const std::string file = std::string("timing_").append(names[k]).append(".dat");
        Panel p{titles[k],
                xlabels[k],
                "cycles",
                {},
                false,
                {"set style fill solid 0.6", "set boxwidth 0.9 relative", "set logscale y", "set yrange [0.8:*]"},
                {}};
        const Stats st = stats_of(t.col(names[k]));
        timing_json[names[k]] = {{"p50", finite_or_null(st.p50)},
                                 {"p99", finite_or_null(st.p99)},
                                 {"max", finite_or_null(st.max)},
                                 {"n", st.n}};
        if (h[0].empty()) {
          p.empty_note = std::string(names[k]).append(
              ": not measured\n(lockstep runs have no wall-clock compute time)");
        } else {
          write_data_file(o.out_dir, file, std::string("bin_centre_us cycles (").append(names[k]).append(")"), h);
          b.data_files.push_back(file);
          // The numbers go in the panel title (a key this long overflows the panel).
          p.title.append("\np50 ")
              .append(num(st.p50))
              .append(", p99 ")
              .append(num(st.p99))
              .append(", max ")
              .append(num(st.max))
              .append(" us");
          if (!wall && k != 1) p.title.append(" (lockstep: simulated clock)");
          p.series.push_back({file, 1, 2, "", "boxes lc 3"});
        }
        b.figure.panels.push_back(p);
      }
      write_data_file(o.out_dir, "timing_missed.dat", "t_s cumulative_missed_deadlines",
                      {thin(time, 1.0), thin(cum, 1.0)});
      b.data_files.push_back("timing_missed.dat");
      // No miss: a flat zero line, and an explicit range (gnuplot warns about an empty one).
      Panel m{"missed deadlines (cumulative): " + num(total),          "time [s]", "deadlines missed", {}, true,
              {total > 0.0 ? "set yrange [0:*]" : "set yrange [0:1]"}, {}};
      m.series.push_back({"timing_missed.dat", 1, 2, "", "steps lw 1.5 lc 7"});
      b.figure.panels.push_back(m);
      timing_json["missed_total"] = total;
      timing_json["clock"] = wall ? "wall" : "simulated (lockstep)";
      b.info.made = true;
    }
    figs.push_back(b);
  }

  for (Built& b : figs) {
    if (!b.info.made) {
      if (o.progress != nullptr)
        std::fprintf(o.progress, "dualarm report: %s: %s\n", b.info.name.c_str(), b.info.note.c_str());
      continue;
    }
    render_figure(o.out_dir, b.figure);
    if (o.progress != nullptr)
      std::fprintf(o.progress, "dualarm report: %s.png, %s.svg\n", b.info.name.c_str(), b.info.name.c_str());
  }
  for (const Built& b : figs) res.figures.push_back(b.info);

  // Summary numbers.
  nlohmann::json sj;
  sj["log"] = o.log_path;
  sj["rows"] = res.rows;
  sj["duration_s"] = res.duration_s;
  sj["warnings"] = res.warnings;
  sj["metadata"] = nullptr;
  if (meta) {
    sj["metadata"] = {{"scenario", meta->scenario},
                      {"object", meta->object},
                      {"mode", meta->mode},
                      {"seed", meta->seed},
                      {"faults", meta->faults},
                      {"dualarm_version", meta->version},
                      {"command_line", meta->command_line}};
    for (const auto& [k, v] : meta->gains) sj["metadata"]["gains"][k] = v;
  }
  nlohmann::json mk = nlohmann::json::array();
  for (const auto& m : res.markers) mk.push_back({{"t_s", m.t_s}, {"event", m.label}});
  sj["fault_markers"] = mk;
  nlohmann::json fj = nlohmann::json::array();
  for (const auto& f : res.figures) fj.push_back({{"name", f.name}, {"made", f.made}, {"note", f.note}});
  sj["figures"] = fj;
  sj["final_error"] = {{"left_position_mm", t.col("pos_err_l_m").back() * 1e3},
                       {"right_position_mm", t.col("pos_err_r_m").back() * 1e3},
                       {"left_rotation_rad", t.col("rot_err_l_rad").back()},
                       {"right_rotation_rad", t.col("rot_err_r_rad").back()}};
  if (std::isfinite(sq_window.t_start_s)) {
    double s2 = 0.0, mx = 0.0;
    std::size_t k = 0;
    const std::array<std::pair<const std::vector<double>*, const std::vector<double>*>, 2> pads{
        {{&t.col("squeeze_l_n"), &t.col("squeeze_setpoint_l_n")},
         {&t.col("squeeze_r_n"), &t.col("squeeze_setpoint_r_n")}}};
    for (std::size_t r = 0; r < n; ++r) {
      if (!sq_window.in[r]) continue;
      for (const auto& [f, d] : pads) {
        const double e = (*f)[r] - (*d)[r];
        if (!std::isfinite(e)) continue;
        s2 += e * e;
        mx = std::max(mx, std::abs(e));
        ++k;
      }
    }
    if (k > 0) {
      res.squeeze_window = sq_window.name;
      res.squeeze_error_rms_n = std::sqrt(s2 / static_cast<double>(k));
      res.squeeze_error_peak_n = mx;
      sj["squeeze_error"] = {{"window", sq_window.name},         {"rule", sq_window.rule},
                             {"t_start_s", sq_window.t_start_s}, {"samples", k},
                             {"rms_n", res.squeeze_error_rms_n}, {"peak_n", mx}};
    }
  }
  nlohmann::json uc = nlohmann::json::array();
  for (const auto& u : t.unparsable)
    uc.push_back({{"column", u.column}, {"count", u.count}, {"first_line", u.first_line}});
  sj["unparsable_cells"] = uc;
  nlohmann::json inj = nlohmann::json::array();
  for (const auto& m : res.injections) inj.push_back({{"t_s", m.t_s}, {"kind", m.kind}});
  sj["injected_faults"] = inj;
  if (!timing_json.is_null()) sj["timing_us"] = timing_json;
  res.summary_path = (fs::path(o.out_dir) / "summary.json").string();
  {
    std::ofstream out(res.summary_path);
    if (!out) throw std::runtime_error(res.summary_path + ": cannot write");
    out << sj.dump(2) << "\n";
  }

  // The page.
  const std::string title = o.title.empty() ? "dualarm run report: " + file_name(o.log_path) : o.title;
  std::string h;
  h.append("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>")
      .append(html_escape(title))
      .append(
          "</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}"
          "img{max-width:100%;border:1px solid #ccc}table{border-collapse:collapse}td,th{border:1px solid #ccc;"
          "padding:2px 8px;text-align:left}.skip{color:#a40}.warn{color:#b00}</style></head><body>\n");
  h.append("<h1>")
      .append(html_escape(title))
      .append("</h1>\n<p>Log <code>")
      .append(html_escape(o.log_path))
      .append("</code>: ")
      .append(std::to_string(res.rows))
      .append(" rows, ")
      .append(num(res.duration_s))
      .append(" s. Made by dualarm ")
      .append(kDualarmVersion)
      .append(
          " (<code>dualarm report</code>); numbers in <a href=\"summary.json\">summary.json</a>. "
          "The figures are embedded in this page; their SVG, gnuplot scripts and data are files beside it.</p>\n");
  if (meta) {
    h.append("<table><tr><th>scenario</th><td>")
        .append(html_escape(meta->scenario))
        .append("</td></tr><tr><th>object</th><td>")
        .append(html_escape(meta->object.empty() ? "-" : meta->object))
        .append("</td></tr><tr><th>mode</th><td>")
        .append(html_escape(meta->mode))
        .append("</td></tr><tr><th>seed</th><td>")
        .append(std::to_string(meta->seed))
        .append("</td></tr><tr><th>faults</th><td>");
    for (const auto& f : meta->faults) h.append(html_escape(f)).append(" ");
    if (meta->faults.empty()) h.append("none");
    h.append("</td></tr>");
    for (const auto& [k, v] : meta->gains)
      h.append("<tr><th>").append(html_escape(k)).append("</th><td>").append(html_escape(v)).append("</td></tr>");
    h.append("<tr><th>command</th><td><code>")
        .append(html_escape(meta->command_line))
        .append("</code></td></tr><tr><th>version</th><td>")
        .append(html_escape(meta->version))
        .append("</td></tr></table>\n");
  } else {
    h.append("<p class=\"skip\">No metadata: <code>")
        .append(html_escape(metadata_path(o.log_path)))
        .append(
            "</code> not found (it is written by <code>dualarm sim --log</code>); object, scenario, gains and seed "
            "unknown.</p>\n");
  }
  for (const auto& w : res.warnings) h.append("<p class=\"warn\">Warning: ").append(html_escape(w)).append("</p>\n");
  h.append("<h2>Fault markers</h2>\n");
  if (res.markers.empty()) {
    h.append("<p>Detected: none (no grasp fault latched, control and link stayed ok).</p>\n");
  } else {
    h.append(
        "<p>Detected faults, drawn as red dotted lines (labels at the top) on every time axis.</p><table><tr><th>t "
        "[s]</th><th>event</th></tr>");
    for (const auto& m : res.markers)
      h.append("<tr><td>").append(num(m.t_s)).append("</td><td>").append(html_escape(m.label)).append("</td></tr>");
    h.append("</table>\n");
  }
  if (!res.injections.empty()) {
    h.append(
        "<p>Injected faults (the metadata's <code>faults</code>), drawn as grey dashed lines labelled <code>inj: "
        "KIND</code> "
        "(labels at the bottom) on every time axis.</p><table><tr><th>t [s]</th><th>injected</th></tr>");
    for (const auto& m : res.injections)
      h.append("<tr><td>").append(num(m.t_s)).append("</td><td>").append(html_escape(m.kind)).append("</td></tr>");
    h.append("</table>\n");
  }
  if (std::isfinite(res.squeeze_error_rms_n))
    h.append("<p>Squeeze error ")
        .append(html_escape(sq_window.rule))
        .append(" (from t = ")
        .append(num(sq_window.t_start_s))
        .append(" s): rms ")
        .append(num(res.squeeze_error_rms_n))
        .append(" N, peak ")
        .append(num(res.squeeze_error_peak_n))
        .append(" N.</p>\n");
  for (const Built& b : figs) {
    h.append("<h2>").append(html_escape(b.info.title)).append("</h2>\n");
    if (!b.info.made) {
      h.append("<p class=\"skip\">").append(html_escape(b.info.note)).append("</p>\n");
      continue;
    }
    // The PNG is embedded (the page shows its figures away from its folder); the SVG, the script
    // and the data are links to the files beside it.
    h.append("<img src=\"")
        .append(png_data_uri((fs::path(o.out_dir) / (b.info.name + ".png")).string()))
        .append("\" alt=\"")
        .append(html_escape(b.info.title))
        .append("\">\n<p><a href=\"")
        .append(b.info.name)
        .append(".svg\">SVG</a> &middot; <a href=\"")
        .append(b.info.name)
        .append(".gp\">gnuplot script</a>");
    for (const auto& d : b.data_files)
      h.append(" &middot; <a href=\"").append(d).append("\">").append(d).append("</a>");
    h.append("</p>\n");
  }
  h.append("</body></html>\n");
  res.html_path = (fs::path(o.out_dir) / "index.html").string();
  std::ofstream out(res.html_path);
  if (!out) throw std::runtime_error(res.html_path + ": cannot write");
  out << h;
  return res;
}

}  // namespace dualarm::tools
