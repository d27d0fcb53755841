// `dualarm jitter`: measures the executive's periodic loop against the wall clock.
#include <CLI/CLI.hpp>
#include <dualarm/tools/jitter.hpp>
#include <dualarm/tools/load.hpp>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "commands.hpp"

namespace dualarm::tools {
using namespace dualarm::firmware;
using namespace dualarm::sim;
namespace {

constexpr int kExitBadInput = 2;
constexpr int kExitRefused = 3;
constexpr int kExitFailure = 1;

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);  // safe to store from a signal handler

extern "C" void on_interrupt(int /*signal*/) { g_stop.store(true, std::memory_order_relaxed); }

struct JitterArgs {
  std::int64_t period_us = 2000;
  double duration_s = 0.0;
  int priority = 0;
  int cpu = -1;
  std::string payload = "cycle";
  bool enforce = false;
  std::string histogram_file;
  int histogram_us = 0;
  bool json = false;
  bool quiet = false;
  bool no_mlock = false;
  int prefault_kib = 256;
  bool default_system = false;
  std::string load;  // "" = no load; cpu | io | net
  int load_workers = 0;
  double load_warmup_s = 1.0;
  bool load_only = false;
};

// --load-only: the load alone for --duration-s, to run cyclictest beside it.
int run_load_only(const JitterArgs& args, LoadGenerator& load) {
  g_stop.store(false);
  auto* previous_handler = std::signal(SIGINT, on_interrupt);
  try {
    load.start();
  } catch (const std::exception& e) {
    std::signal(SIGINT, previous_handler);
    std::fprintf(stderr, "dualarm jitter: error: %s\n", e.what());
    return 1;
  }
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(args.duration_s);
  while (std::chrono::steady_clock::now() < end && !g_stop.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  load.stop();
  std::signal(SIGINT, previous_handler);
  std::printf("load %s: %s\n", args.load.c_str(), load.description().c_str());
  return 0;
}

int fail(int code, const std::string& reason) {
  std::fprintf(stderr, "dualarm jitter: %s\n", reason.c_str());
  return code;
}

int run(const JitterArgs& args) {
  JitterOptions options;
  options.period_ns = args.period_us * 1000;
  options.duration_s = args.duration_s;
  options.payload_name = args.payload;
  options.realtime.policy = args.enforce ? RealtimePolicy::kEnforce : RealtimePolicy::kWarn;
  options.realtime.lock_memory = !args.no_mlock;
  options.realtime.priority = args.priority;
  options.realtime.cpu = args.cpu;
  options.realtime.cpu_dma_latency_us = args.default_system ? -1 : 0;
  options.log = stderr;
  options.progress_interval_s = args.quiet || args.duration_s < 2.0 ? 0.0 : 1.0;
  options.stop = &g_stop;

  if (args.period_us <= 0) {
    return fail(kExitBadInput, "error: --period-us must be > 0 (got " + std::to_string(args.period_us) + ")");
  }
  if (args.prefault_kib < 0) {
    return fail(kExitBadInput, "error: --prefault-kib must be >= 0");
  }
  if (args.histogram_us < 0 || args.histogram_us > LatencyHistogram::kBins) {
    return fail(kExitBadInput, "error: --histogram-us must be in [0, " + std::to_string(LatencyHistogram::kBins) + "]");
  }
  options.realtime.prefault_stack_bytes = static_cast<std::size_t>(args.prefault_kib) * 1024;
  if (const std::string reason = validate_jitter_options(options); !reason.empty()) {
    return fail(kExitBadInput, "error: " + reason);
  }

  std::unique_ptr<LoadGenerator> load;
  std::optional<LoadKind> load_kind;
  if (!args.load.empty()) {
    load_kind = parse_load_kind(args.load);
    if (!load_kind) {
      return fail(kExitBadInput, "error: --load must be cpu, io or net (got \"" + args.load + "\")");
    }
    if (args.load_workers < 0 || !(args.load_warmup_s >= 0.0)) {
      return fail(kExitBadInput, "error: --load-workers and --load-warmup-s must be >= 0");
    }
    LoadOptions lo;
    lo.kind = *load_kind;
    lo.workers = args.load_workers;
    lo.timeout_s = args.duration_s + args.load_warmup_s + 5.0;
    try {
      load = make_load(lo);
    } catch (const std::exception& e) {
      return fail(kExitFailure, std::string("error: ") + e.what());
    }
    if (args.load_only) {
      return run_load_only(args, *load);
    }
  } else if (args.load_only) {
    return fail(kExitBadInput, "error: --load-only needs --load cpu|io|net");
  }

  std::unique_ptr<CyclePayload> payload;
  if (args.payload == "cycle") {
    payload = make_simulated_cycle_payload();
  } else if (args.payload == "idle") {
    payload = std::make_unique<IdlePayload>();
  } else {
    return fail(kExitBadInput, "error: --payload must be cycle or idle (got \"" + args.payload + "\")");
  }

  // Open the histogram file before the run, so a bad path does not cost a 30 s measurement.
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> histogram(nullptr, &std::fclose);
  if (!args.histogram_file.empty()) {
    histogram.reset(std::fopen(args.histogram_file.c_str(), "w"));
    if (!histogram) {
      return fail(kExitBadInput, "error: cannot open --histogram file " + args.histogram_file);
    }
  }

  g_stop.store(false);
  auto* previous_handler = std::signal(SIGINT, on_interrupt);
  JitterReport single;
  LoadedJitterReport both;
  try {
    if (load) {
      both = run_jitter_under_load(options, *payload, *load, args.load_warmup_s);
    } else {
      single = run_jitter(options, *payload);
    }
  } catch (const std::exception& e) {
    std::signal(SIGINT, previous_handler);
    return fail(kExitFailure, std::string("error: ") + e.what());
  }
  std::signal(SIGINT, previous_handler);

  // With --load the histogram file gets the loaded run.
  const JitterReport& report = load ? (both.loaded_ran ? both.loaded : both.idle) : single;
  if (load) {
    if (args.json) {
      std::printf("%s\n", format_load_json(both, options, *load_kind, true).c_str());
    } else {
      std::printf("%s", format_load_text(both, options, *load_kind).c_str());
    }
  } else if (args.json) {
    std::printf("%s\n", format_jitter_json(report, options, true).c_str());
  } else {
    std::printf("%s", format_jitter_text(report, options).c_str());
  }
  std::fflush(stdout);
  if (report.refused) {
    return fail(kExitRefused, "refused (--enforce): " + report.realtime.first_failure());
  }
  if (histogram) {
    if (args.histogram_us > 0) {
      write_cyclictest_histogram(histogram.get(), report.stats->wake, args.histogram_us);
    } else {
      write_cyclictest_histogram(histogram.get(), report.stats->wake);
    }
    if (std::fflush(histogram.get()) != 0) {
      return fail(kExitFailure, "error: writing --histogram file " + args.histogram_file + " failed");
    }
  }
  return 0;
}

}  // namespace

void add_jitter_command(CLI::App& app, CommandContext& ctx) {
  auto args = std::make_shared<JitterArgs>();
  CLI::App* cmd = app.add_subcommand(
      "jitter",
      "Measure the real-time loop: a periodic thread (absolute deadlines on CLOCK_MONOTONIC) runs the "
      "payload each cycle and reports wake latency (wake - deadline), compute time and period as "
      "p50/p99/p99.9/max [us], plus missed deadlines and the result of each real-time set-up step "
      "(mlockall, stack prefault, /dev/cpu_dma_latency, SCHED_FIFO, CPU affinity). Compare with "
      "`cyclictest -m -p P -i PERIOD -a CPU -h 1000 -D S -q`. Exit status: 0 ok, 2 bad input, "
      "3 real-time set-up refused under --enforce, 1 other failure. With --load cpu|io|net it runs twice, "
      "idle then beside a generated load (stress-ng, or a loopback UDP flood), and reports both side by side.");
  cmd->add_option("--period-us", args->period_us, "Cycle period [us], > 0")->capture_default_str();
  cmd->add_option("--duration-s", args->duration_s, "Run length [s], > 0")->required();
  cmd->add_option("--priority", args->priority,
                  "SCHED_FIFO priority [1, 99] for the loop thread (default: keep SCHED_OTHER)");
  cmd->add_option("--cpu", args->cpu, "Pin the loop thread to this CPU (default: no pinning)");
  cmd->add_option("--payload", args->payload, "Work per cycle: 'cycle' = the simulated control cycle, 'idle' = nothing")
      ->capture_default_str();
  cmd->add_flag("--enforce", args->enforce,
                "Refuse to run (exit 3) if any real-time set-up step fails; default: warn and continue");
  cmd->add_option("--histogram", args->histogram_file,
                  "Write the wake-latency histogram to FILE in cyclictest's -h layout");
  cmd->add_option("--histogram-us", args->histogram_us,
                  "With --histogram: print bins [0, N) us and count the rest as overflows, exactly like "
                  "`cyclictest -h N` (default 0: up to the last non-empty bin)");
  cmd->add_flag("--json", args->json, "Print a JSON summary (with the histograms) instead of text");
  cmd->add_flag("--quiet", args->quiet, "No progress lines on stderr");
  cmd->add_option("--prefault-kib", args->prefault_kib, "Stack to prefault on the loop thread [KiB], 0 = none")
      ->capture_default_str();
  cmd->add_flag("--no-mlock", args->no_mlock, "Skip mlockall(MCL_CURRENT|MCL_FUTURE)");
  cmd->add_flag("--default-system", args->default_system,
                "Do not hold /dev/cpu_dma_latency at 0 us (as cyclictest --default-system)");
  cmd->add_option("--load", args->load,
                  "Run twice, idle then loaded, each --duration-s: 'cpu' = stress-ng --cpu <online CPUs>, "
                  "'io' = stress-ng --hdd 1 --hdd-bytes 64m --io 1 (in /tmp), 'net' = a loopback UDP flood "
                  "(1 sender + 1 receiver thread); stress-ng is the Debian package stress-ng");
  cmd->add_option("--load-workers", args->load_workers,
                  "stress-ng workers (cpu, io) or flood sender threads (net); 0 = the default above")
      ->capture_default_str();
  cmd->add_option("--load-warmup-s", args->load_warmup_s, "Wait this long [s] after starting the load")
      ->capture_default_str();
  cmd->add_flag("--load-only", args->load_only,
                "Run only the --load for --duration-s, no measurement (to run cyclictest beside the same load)");
  cmd->callback([args, &ctx] { ctx.exit_code = run(*args); });
}

}  // namespace dualarm::tools
