#pragma once
/// @file Run reports (`dualarm report`, `dualarm sim --report`, `dualarm paper`): the telemetry CSV
/// is read by column name, each figure is written as a data file plus a gnuplot script into the
/// output folder, gnuplot (Debian `gnuplot-nox`) renders PNG and SVG, and one index.html plus a
/// summary.json describe the run. The scripts stay in the folder so they can be edited and re-run
/// (`cd DIR && gnuplot FIG.gp`). docs/reports.md lists the figures and the columns they use.
/// Off the cycle: everything here may allocate and throw.

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace dualarm::tools {

inline constexpr const char* kDualarmVersion = "0.1.0";

/// A log or metadata problem the user must fix (a required column missing, an unreadable file):
/// the message names the file and, where it applies, the column. `dualarm report` exits 2 on it.
class ReportInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Cells of one column that were not numbers (read as NaN): one entry per affected column.
struct UnparsableCells {
  std::string column;
  std::size_t count = 0;       ///< unparsable cells in the kept rows
  std::size_t first_line = 0;  ///< 1-based line of the first one
};

/// The telemetry CSV, column-major, read by header name.
struct TelemetryTable {
  std::string path;
  std::vector<std::string> names;            ///< header order
  std::vector<std::vector<double>> columns;  ///< columns[i][row]; unparsable cells are NaN
  std::vector<UnparsableCells> unparsable;   ///< per column with any, in header order
  std::vector<std::string> warnings;  ///< dropped rows (naming the line), then one per column with unparsable cells
  [[nodiscard]] std::size_t rows() const noexcept { return columns.empty() ? 0 : columns.front().size(); }
  [[nodiscard]] bool has(const std::string& name) const noexcept;
  /// The column `name`; throws ReportInputError naming the file and the column if it is missing.
  [[nodiscard]] const std::vector<double>& col(const std::string& name) const;
};

/// Columns a report cannot do without: `cycle`, `t_s`, the joint angles and commands, the task
/// errors, the error norms, `control_status`, `link_status`.
[[nodiscard]] std::vector<std::string> required_report_columns();

/// Reads a telemetry CSV (csv_header() layout, extra columns allowed, optional groups may be
/// missing). A row with fewer or more cells than the header is dropped with a warning naming its
/// line; so is a last row without its newline (a log cut off mid-write: its last number may be cut
/// short). A cell that is not a number (empty, or text; `nan` is a number) is read as NaN and
/// counted: one warning per column (name, count, first line). @throws ReportInputError on an
/// unreadable or empty file.
[[nodiscard]] TelemetryTable read_telemetry_csv(const std::string& path);

/// The run's description, from the sidecar `LOG.meta.json` written by `dualarm sim --log`.
struct RunMetadata {
  std::string scenario = "reach (free motion)";  ///< the --scenario name, "mission", or "reach (free motion)"
  std::string object;                            ///< object name (grasp scenarios)
  std::string mode = "lockstep";                 ///< lockstep | realtime | wire
  std::uint64_t seed = 0;
  std::vector<std::string> faults;                         ///< injected faults as given (kind@T)
  std::vector<std::pair<std::string, std::string>> gains;  ///< name -> value with unit
  std::string version = kDualarmVersion;
  std::string command_line;
};

/// `LOG.meta.json` beside `log_path`.
[[nodiscard]] std::string metadata_path(const std::string& log_path);
/// Writes the sidecar (throws std::runtime_error naming the file if it cannot).
void write_run_metadata(const std::string& log_path, const RunMetadata& meta);
/// Reads the sidecar if it exists (nullopt if absent); @throws ReportInputError if it is malformed.
[[nodiscard]] std::optional<RunMetadata> read_run_metadata(const std::string& log_path);
/// This process's command line from /proc/self/cmdline, shell-quoted where needed.
[[nodiscard]] std::string current_command_line();
/// One line for figure titles: object, scenario, mode, seed, gains.
[[nodiscard]] std::string describe(const RunMetadata& meta);

// ---- gnuplot figures (shared by `report` and `paper`) ----

/// A vertical marker on every time axis of a figure.
struct TimeMarker {
  double t_s = 0.0;  ///< on the log's time axis [s]
  std::string label;
};

/// An injected fault from the metadata sidecar (`kind@T`, T [s]).
struct InjectedMarker {
  double t_s = 0.0;
  std::string kind;
};

/// The injected faults of `meta.faults` (`kind@T`); an entry that is not `kind@T` with a finite
/// T >= 0 is left out and named in `warnings`.
[[nodiscard]] std::vector<InjectedMarker> injected_markers(const std::vector<std::string>& faults,
                                                           std::vector<std::string>* warnings = nullptr);

/// One curve: columns of a data file (1-based, gnuplot's `using x:y`).
struct Series {
  std::string data_file;  ///< relative to the output folder
  int x = 1, y = 2;
  std::string title;
  std::string style = "lines";  ///< gnuplot `with` clause, e.g. "lines dt 2 lw 1.5 lc 1"
};

struct Panel {
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
  bool time_axis = true;                 ///< draws the figure's markers and takes its time range
  std::vector<std::string> extra;        ///< raw gnuplot lines before `plot` (ranges, labels)
  std::string empty_note;                ///< no series: this note is drawn instead
  std::vector<TimeMarker> markers = {};  ///< this panel's own detected-fault markers (beside the figure's)
};

struct Figure {
  std::string name;   ///< file stem: NAME.gp, NAME.png, NAME.svg
  std::string title;  ///< shown above the panels
  std::string subtitle;
  int rows = 1, cols = 1;
  int width_px = 1000, height_px = 600;
  std::vector<Panel> panels;
  std::vector<TimeMarker> markers;         ///< detected faults: red dotted lines, red labels at the top
  std::vector<InjectedMarker> injections;  ///< injected faults: grey dashed lines, "inj: KIND" at the bottom
  /// One x range [s] for every time panel (so a marker sits at one horizontal position in all of
  /// them); NaN = gnuplot's autoscale. Marker labels past 85 % of it are put left of their line.
  double t_min_s = std::numeric_limits<double>::quiet_NaN(), t_max_s = std::numeric_limits<double>::quiet_NaN();
  bool svg = true;
};

/// The gnuplot script of a figure (PNG via pngcairo, then SVG), reading data relative to its folder.
/// Keys go below each panel (outside the plot); all panels get the same left and right margins.
[[nodiscard]] std::string gnuplot_script(const Figure& figure);
/// The gnuplot executable: $DUALARM_GNUPLOT if set, else `gnuplot` on PATH; empty if not found.
[[nodiscard]] std::string find_gnuplot();
/// Writes DIR/NAME.gp and runs gnuplot in DIR (its stderr to DIR/NAME.gnuplot.log).
/// @throws std::runtime_error naming the package if gnuplot is missing, or quoting gnuplot's error.
void render_figure(const std::string& dir, const Figure& figure);

/// Writes `rows` (x, y1, y2, ...) to DIR/name, whitespace-separated, NaN as "NaN", with a header comment.
void write_data_file(const std::string& dir, const std::string& name, const std::string& header,
                     const std::vector<std::vector<double>>& cols);

/// Markers of a log: rising edges of `grasp_faults` bits (named), `control_status` becoming
/// non-ok, `link_status` becoming lost/rejected/error.
[[nodiscard]] std::vector<TimeMarker> fault_markers(const TelemetryTable& table);

/// Pose columns PREFIX_x..PREFIX_qz of a table as x, y, z [mm] and roll, pitch, yaw [deg] (Z-Y-X
/// about B); NaN where the quaternion is zero or the position exactly at the origin (no pose yet).
/// @throws ReportInputError if a column is missing.
[[nodiscard]] std::array<std::vector<double>, 6> pose_mm_deg(const TelemetryTable& table, const std::string& prefix);

/// HTML-escapes text.
[[nodiscard]] std::string html_escape(const std::string& text);

/// Standard base64 (RFC 4648, with `=` padding) of `bytes`.
[[nodiscard]] std::string base64_encode(const std::string& bytes);
/// `data:image/png;base64,...` of the PNG file at `path` (an `<img src>` that needs no file beside
/// the page). @throws std::runtime_error naming the file if it cannot be read.
[[nodiscard]] std::string png_data_uri(const std::string& path);

/// The rows over which the report's squeeze error is measured (docs/reports.md):
///  - a whole-scenario log (`sup_state` reaches lift): rows in lift, home, ready, teleop or pause
///    with `grasp_phase` grasp ("while carried", as `dualarm sim`'s mission summary);
///  - otherwise, from the lift start to the end of the grasp: the first row after contact
///    (`grasp_phase` becomes grasp) at which both |f - f_d| < 1 N have held for 0.3 s, or 4 s
///    after contact (the rule `dualarm sim` uses to start the lift), then every grasp row.
struct SqueezeWindow {
  std::string name;                                             ///< "while_carried" or "after_squeeze_settled"
  std::string rule;                                             ///< one line, for the page and summary.json
  double t_start_s = std::numeric_limits<double>::quiet_NaN();  ///< first row in the window [s]; NaN if none
  std::vector<std::uint8_t> in;                                 ///< per row: 1 = in the window
};
[[nodiscard]] SqueezeWindow squeeze_window(const TelemetryTable& table);

// ---- the per-run report ----

struct ReportOptions {
  std::string log_path;
  std::string out_dir;            ///< created if absent
  std::FILE* progress = nullptr;  ///< one line per figure; null = none
  std::string title;              ///< page title (default: the log's file name)
};

struct ReportFigureInfo {
  std::string name, title;
  bool made = false;
  std::string note;  ///< why it was skipped, or a remark
};

struct ReportResult {
  std::size_t rows = 0;
  double duration_s = 0.0;
  std::vector<ReportFigureInfo> figures;
  std::vector<std::string> warnings;
  std::vector<TimeMarker> markers;
  std::vector<InjectedMarker> injections;  ///< from the metadata sidecar's faults
  /// The squeeze error over squeeze_window() (NaN if the log has no grasp): rms and peak |f - f_d|
  /// of both pads [N].
  std::string squeeze_window;
  double squeeze_error_rms_n = std::numeric_limits<double>::quiet_NaN();
  double squeeze_error_peak_n = std::numeric_limits<double>::quiet_NaN();
  bool has_metadata = false;
  std::string html_path, summary_path;
};

/// Writes the report of one run. @throws ReportInputError on an unusable log (message names the
/// file and column), std::runtime_error if gnuplot is missing or fails.
ReportResult write_report(const ReportOptions& options);

}  // namespace dualarm::tools
