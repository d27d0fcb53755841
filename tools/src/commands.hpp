#pragma once
// Registration of the `dualarm` subcommands; one file per subcommand (cmd_*.cpp).

namespace CLI {
class App;
}

namespace dualarm::tools {

/// Shared by every subcommand: the callback stores the process exit status here.
struct CommandContext {
  int exit_code = 0;
};

void add_sim_command(CLI::App& app, CommandContext& ctx);
void add_kinematics_command(CLI::App& app, CommandContext& ctx);
void add_jitter_command(CLI::App& app, CommandContext& ctx);
void add_probe_command(CLI::App& app, CommandContext& ctx);
void add_vision_command(CLI::App& app, CommandContext& ctx);
void add_doctor_command(CLI::App& app, CommandContext& ctx);
void add_report_command(CLI::App& app, CommandContext& ctx);
void add_paper_command(CLI::App& app, CommandContext& ctx);
void add_run_command(CLI::App& app, CommandContext& ctx);

}  // namespace dualarm::tools
