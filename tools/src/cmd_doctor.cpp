// `dualarm doctor`: checks this host for running the 500 Hz cycle (docs/realtime.md).
#include <CLI/CLI.hpp>
#include <dualarm/tools/doctor.hpp>
#include <dualarm/firmware/run_config.hpp>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"

namespace dualarm::tools {
using namespace dualarm::firmware;
using namespace dualarm::sim;
namespace {

struct DoctorArgs {
  DoctorOptions options;
  std::string root = "/";
  std::string config;  ///< a run configuration (docs/run.md): its values unless given on the command line
  bool json = false;
  CLI::Option *priority = nullptr, *cpu = nullptr, *robot_iface = nullptr, *can_iface = nullptr, *budget_p99 = nullptr,
              *budget_max = nullptr;
};

int run(const DoctorArgs& args) {
  DoctorOptions opt = args.options;
  if (!args.config.empty()) {
    const RunConfig c = load_run_config(args.config);  // throws naming the file and field: exit 2
    if (args.priority->count() == 0) opt.priority = c.realtime.priority;
    if (args.cpu->count() == 0) opt.cpu = c.realtime.cpu;
    if (args.robot_iface->count() == 0) opt.robot_iface = c.hsc.interface_name;
    opt.config_path = args.config;
    opt.ft_transport = c.ft.transport;
    if (args.can_iface->count() == 0 && c.ft.transport == "can") {
      opt.can_ifaces.clear();
      for (const auto& sensor : c.ft.sensors)  // one bus for both wrists, or one bus each
        if (!sensor.interface_name.empty() &&
            std::find(opt.can_ifaces.begin(), opt.can_ifaces.end(), sensor.interface_name) == opt.can_ifaces.end())
          opt.can_ifaces.push_back(sensor.interface_name);
    }
    if (args.budget_p99->count() == 0) opt.budget_p99_us = c.realtime.wake_budget_p99_us;
    if (args.budget_max->count() == 0) opt.budget_max_us = c.realtime.wake_budget_max_us;
  }
  if (opt.priority < 1 || opt.priority > 99) {
    std::fprintf(stderr, "dualarm doctor: error: --priority must be in [1, 99] (got %d)\n", opt.priority);
    return 2;
  }
  if (opt.cpu < -1) {
    std::fprintf(stderr, "dualarm doctor: error: --cpu must be >= 0 (got %d)\n", opt.cpu);
    return 2;
  }
  if (!(opt.jitter_s >= 0.0) || opt.jitter_s > 3600.0) {
    std::fprintf(stderr, "dualarm doctor: error: --jitter-s must be in [0, 3600]\n");
    return 2;
  }
  if (!(opt.budget_p99_us > 0.0) || !(opt.budget_max_us > 0.0)) {
    std::fprintf(stderr, "dualarm doctor: error: --budget-p99-us and --budget-max-us must be > 0\n");
    return 2;
  }
  DoctorInputs in;
  in.root = args.root;
  const DoctorReport report = run_doctor(in, opt, args.json ? nullptr : stderr);
  if (args.json) {
    std::printf("%s\n", format_doctor_json(report, in, opt).c_str());
  } else {
    std::printf("%s", format_doctor_text(report, in, opt).c_str());
  }
  std::fflush(stdout);
  return report.exit_status();
}

}  // namespace

void add_doctor_command(CLI::App& app, CommandContext& ctx) {
  auto args = std::make_shared<DoctorArgs>();
  CLI::App* cmd = app.add_subcommand(
      "doctor",
      "Check this host for the 500 Hz cycle: PREEMPT_RT kernel, high-resolution timers, clock source; "
      "SCHED_FIFO at the cycle priority, RLIMIT_RTPRIO, RLIMIT_MEMLOCK, mlockall; isolated CPUs "
      "(isolcpus, nohz_full, rcu_nocbs), the cycle CPU, governor, deep C-states, SMT sibling; IRQ affinity "
      "and IRQ-thread priority of the robot NIC and the CAN interface; the NIC's and CAN's state, CAN "
      "bitrate and restart-ms; a short `dualarm jitter` run against a budget. One line per check: "
      "pass / warn / fail / skip, what was found, the fix. A skip is a check that cannot be made here; "
      "it counts as a warning only for a device you named (--robot-iface, --can-iface, or one the --config "
      "file should name). "
      "Exit status: 0 all pass, 1 warnings only, 2 any failure (or bad input). See docs/realtime.md.");
  cmd->add_flag("--json", args->json, "Print a JSON object (settings, checks, summary, exit_status) instead of text");
  cmd->add_option("--root", args->root,
                  "Read /sys, /proc, /etc and /dev under DIR instead of / (a fake tree for tests; the "
                  "system calls, uname, getrlimit, SCHED_FIFO, mlockall, interface flags, stay real)")
      ->capture_default_str();
  cmd->add_option("--config", args->config,
                  "Take --priority, --cpu, --robot-iface, --can-iface and the budgets from a `dualarm run` "
                  "configuration (realtime.priority, realtime.cpu, robot.hsc.interface, ft.left.interface, "
                  "realtime.wake_budget_p99_us, realtime.wake_budget_max_us); options given here win");
  args->priority = cmd->add_option("--priority", args->options.priority, "The cycle's SCHED_FIFO priority [1, 99]")
                       ->capture_default_str();
  args->cpu = cmd->add_option("--cpu", args->options.cpu, "The cycle CPU (default: not given, a warning)");
  args->robot_iface = cmd->add_option("--robot-iface", args->options.robot_iface,
                                      "The network interface that faces the robot");
  args->can_iface = cmd->add_option("--can-iface", args->options.can_ifaces,
                                    "The wrists' CAN interface (ATI NETCANOEM); give it twice for one bus per wrist")
                        ->allow_extra_args(false);
  cmd->add_option("--jitter-s", args->options.jitter_s,
                  "Length of the `dualarm jitter` run [s] (idle payload, --priority, --cpu); 0 skips it")
      ->capture_default_str();
  cmd->add_option("--period-us", args->options.period_us, "Period of the jitter run [us]")->capture_default_str();
  args->budget_p99 = cmd->add_option("--budget-p99-us", args->options.budget_p99_us,
                                     "Wake-latency p99 budget [us]: over it, or any missed deadline, fails")
                         ->capture_default_str();
  args->budget_max = cmd->add_option("--budget-max-us", args->options.budget_max_us,
                                     "Wake-latency max budget [us]: over it warns")
                         ->capture_default_str();
  cmd->callback([args, &ctx] { ctx.exit_code = run(*args); });
}

}  // namespace dualarm::tools
