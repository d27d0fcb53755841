// `dualarm report LOG.csv [--out DIR]`: plots of one run (docs/reports.md).
#include "commands.hpp"

#include <dualarm/tools/report.hpp>

#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <memory>

namespace dualarm::tools {
namespace {

struct ReportArgs {
  std::string log, out;
  bool quiet = false;
};

int run(const ReportArgs& a) {
  ReportOptions o;
  o.log_path = a.log;
  o.out_dir = a.out.empty() ? std::filesystem::path(a.log).replace_extension("").string() + "_report" : a.out;
  o.progress = a.quiet ? nullptr : stderr;
  const ReportResult r = write_report(o);
  std::printf("dualarm report: %s (%zu rows, %.3f s)\n", r.html_path.c_str(), r.rows, r.duration_s);
  for (const auto& f : r.figures)
    std::printf("  %-12s %s\n", f.name.c_str(),
                f.made ? (f.name + ".png, " + f.name + ".svg").c_str() : f.note.c_str());
  for (const auto& w : r.warnings) std::printf("  warning: %s\n", w.c_str());
  if (!r.has_metadata) std::printf("  no metadata (%s not found)\n", metadata_path(a.log).c_str());
  return 0;
}

}  // namespace

void add_report_command(CLI::App& app, CommandContext& ctx) {
  auto a = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "report",
      "Plot one run from its telemetry CSV with gnuplot: PNG and SVG figures, index.html and summary.json "
      "(docs/reports.md)");
  cmd->add_option("log", a->log,
                  "telemetry CSV written by `dualarm sim --log` (its sidecar LOG.meta.json, e.g. run.csv.meta.json, is "
                  "read if present)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", a->out, "output folder (default: LOG without .csv, plus _report)");
  cmd->add_flag("--quiet", a->quiet, "no progress lines on stderr");
  cmd->callback([a, &ctx] {
    try {
      ctx.exit_code = run(*a);
    } catch (const ReportInputError& e) {
      std::fprintf(stderr, "dualarm report: error: %s\n", e.what());
      ctx.exit_code = 2;
    }
  });
}

}  // namespace dualarm::tools
