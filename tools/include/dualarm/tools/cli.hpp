#pragma once
/// @file The `dualarm` command line.
namespace dualarm::tools {
/// Parses the command line and runs the subcommand. @return the process exit status.
int run_cli(int argc, char** argv);
}  // namespace dualarm::tools
