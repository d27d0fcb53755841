#include <dualarm/tools/cli.hpp>

#include "commands.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>

namespace dualarm::tools {

int run_cli(int argc, char** argv) {
  CLI::App app{
      "dualarm: a hard-real-time controller for human-directed dual-arm manipulation "
      "(Motoman SDA10 and other dual-arm robots)",
      "dualarm"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "dualarm 0.1.0");
  CommandContext ctx;
  add_sim_command(app, ctx);
  add_kinematics_command(app, ctx);
  add_jitter_command(app, ctx);
  add_probe_command(app, ctx);
  add_vision_command(app, ctx);
  add_doctor_command(app, ctx);
  add_report_command(app, ctx);
  add_paper_command(app, ctx);
  add_run_command(app, ctx);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    // Start-up errors (bad files, bad parameters): one line, non-zero.
    std::fprintf(stderr, "dualarm: error: %s\n", e.what());
    return 2;
  }
  return ctx.exit_code;
}

}  // namespace dualarm::tools
