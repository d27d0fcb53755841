// `dualarm run --config FILE`: the whole scenario against the real cell (docs/run.md). SIGINT and
// SIGTERM stop the cycle cleanly (the log flushed, the pipelines stopped, a STOP to the robot).
#include "commands.hpp"

#include <dualarm/firmware/run.hpp>
#include <dualarm/firmware/run_config.hpp>

#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>

namespace dualarm::tools {
using namespace dualarm::firmware;
namespace {

std::atomic<bool> g_stop{false};

extern "C" void on_stop_signal(int) { g_stop.store(true, std::memory_order_release); }

struct RunArgs {
  std::string config;
  std::string log;
  bool check = false, no_rt_enforce = false, json = false;
  double max_time_s = 0.0;
};

int run_command(const RunArgs& a) {
  const RunConfig cfg = load_run_config(a.config);  // throws naming the file and field: exit 2
  RunOptions o;
  o.check_only = a.check;
  o.no_rt_enforce = a.no_rt_enforce;
  o.log_override = a.log;
  o.max_time_s = a.max_time_s;
  g_stop.store(false);
  o.stop = &g_stop;
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  struct sigaction old_int {
  }, old_term{};
  const bool install = !a.check;
  if (install) {
    (void)sigaction(SIGINT, &sa, &old_int);
    (void)sigaction(SIGTERM, &sa, &old_term);
  }
  const RunReport r = run_executive(cfg, o);
  if (install) {
    (void)sigaction(SIGINT, &old_int, nullptr);
    (void)sigaction(SIGTERM, &old_term, nullptr);
  }
  if (a.json) std::printf("%s\n", run_report_json(r).c_str());
  else std::fprintf(stderr, "%s", run_report_text(r).c_str());
  return r.exit_code;
}

}  // namespace

void add_run_command(CLI::App& app, CommandContext& ctx) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run",
      "Run the whole scenario on the real robot, sensors and cameras named by a run configuration "
      "(docs/run.md). Exit 0 ok, 1 the run ended in a loop break or stop, 2 a device or the real-time "
      "set-up refused, or the configuration is invalid");
  cmd->add_option("--config", a->config, "the run configuration (YAML; config/run/example.yaml)")->required();
  cmd->add_flag("--check", a->check, "do every start-up check, command no motion, exit (0 all ok, 2 a device refused)");
  cmd->add_flag("--no-rt-enforce", a->no_rt_enforce, "a failed real-time set-up is a warning, not a refusal");
  cmd->add_flag("--json", a->json, "print the start-up steps and the summary as JSON on stdout");
  cmd->add_option("--log", a->log, "telemetry CSV (overrides log.csv)");
  cmd->add_option("--max-time-s", a->max_time_s, "stop after this long cycling [s] (0: until SIGINT/SIGTERM)")
      ->capture_default_str();
  cmd->callback([a, &ctx] { ctx.exit_code = run_command(*a); });
}

}  // namespace dualarm::tools
