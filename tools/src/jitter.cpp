#include <dualarm/tools/jitter.hpp>

#include <sys/utsname.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

namespace dualarm::tools {
using namespace dualarm::firmware;
using namespace dualarm::sim;
namespace {

constexpr double kNsPerUs = 1e3;
constexpr double kNsPerS = 1e9;

enum Phase : int { kSettingUp = 0, kRunning = 1, kDone = 2 };

// Published by the loop thread with relaxed stores, read by the progress printer.
struct LoopShared {
  std::atomic<int> phase{kSettingUp};
  std::atomic<std::uint64_t> cycles{0};
  std::atomic<std::uint64_t> misses{0};
  std::atomic<std::int64_t> max_wake_ns{0};
};
static_assert(std::atomic<std::uint64_t>::is_always_lock_free);
static_assert(std::atomic<std::int64_t>::is_always_lock_free);

// The measured loop. Everything it touches exists before the first cycle.
void run_loop(const JitterOptions& options, CyclePayload& payload, TimingStats& stats, LoopShared& shared,
              JitterReport& report) noexcept {
  const auto duration_ns = static_cast<std::int64_t>(std::llround(options.duration_s * kNsPerS));
  PeriodicTimer timer(options.period_ns);
  timer.start();
  const std::int64_t start_ns = timer.start_ns();  // deadline k = start + k * period
  const std::int64_t end_ns = start_ns + duration_ns;
  std::int64_t last_wake_ns = start_ns;
  std::uint64_t cycles = 0;
  for (;;) {
    const CycleTiming t = timer.wait_next();
    const std::int64_t compute_start = monotonic_now_ns();
    payload.run_once();
    const std::int64_t compute_end = monotonic_now_ns();

    stats.wake.add(t.wake_latency_ns);
    stats.compute.add(compute_end - compute_start);
    if (t.index > 0) {
      stats.period.add(t.period_ns);
    }
    // Finished after the next deadline: this cycle's output was late (TimingStats::late).
    if (compute_end - t.deadline_ns > options.period_ns) {
      ++stats.late;
    }
    ++cycles;
    last_wake_ns = t.deadline_ns + t.wake_latency_ns;
    shared.cycles.store(cycles, std::memory_order_relaxed);
    shared.misses.store(timer.missed_total(), std::memory_order_relaxed);
    shared.max_wake_ns.store(stats.wake.max_ns(), std::memory_order_relaxed);

    if (options.stop != nullptr && options.stop->load(std::memory_order_relaxed)) {
      report.stopped_early = true;
      break;
    }
    if (t.deadline_ns >= end_ns) {
      break;
    }
  }
  stats.misses = timer.missed_total() + stats.late;  // TimingStats: misses = skipped + late
  report.skipped = timer.missed_total();
  report.cycles = cycles;
  report.elapsed_s = static_cast<double>(last_wake_ns - start_ns) / kNsPerS;
}

void print_warnings(const JitterReport& report, std::FILE* log) {
  if (log == nullptr) {
    return;
  }
  for (const StepResult& s : report.realtime.steps) {
    if (s.status == StepStatus::kFailed) {
      std::fprintf(log, "warning: real-time set-up step %s failed: %s; continuing (--enforce refuses)\n",
                   to_string(s.step), s.detail.c_str());
    }
  }
  std::fflush(log);
}

std::string kernel_description() {
  utsname u{};
  if (uname(&u) != 0) {
    return "unknown";
  }
  return std::string(u.sysname) + " " + u.release + " " + u.version;
}

bool kernel_is_preempt_rt() {
  std::ifstream f("/sys/kernel/realtime");
  int value = 0;
  return (f >> value) && value == 1;
}

double us(std::int64_t ns) { return static_cast<double>(ns) / kNsPerUs; }

// A bin's upper edge and the exact max are both upper bounds of the p-th sample; report the
// tighter one, so a percentile never reads above the max.
double pct(const LatencyHistogram& h, double p) { return std::min(h.percentile_us(p), us(h.max_ns())); }

}  // namespace

std::string validate_jitter_options(const JitterOptions& options) {
  if (options.period_ns <= 0) {
    return "--period-us must be > 0 (got " + std::to_string(options.period_ns / 1000) + ")";
  }
  if (!(options.duration_s > 0.0) || !std::isfinite(options.duration_s)) {
    return "--duration-s must be a finite number > 0";
  }
  if (options.duration_s * kNsPerS / static_cast<double>(options.period_ns) > 1e10) {
    return "--duration-s / --period-us gives more than 1e10 cycles";
  }
  const int p = options.realtime.priority;
  if (p != 0 && (p < 1 || p > 99)) {
    return "--priority must be in [1, 99] (got " + std::to_string(p) + ")";
  }
  if (options.realtime.cpu < -1) {
    return "--cpu must be >= 0 (got " + std::to_string(options.realtime.cpu) + ")";
  }
  return {};
}

JitterReport run_jitter(const JitterOptions& options, CyclePayload& payload) {
  JitterReport report;
  report.stats = std::make_unique<TimingStats>();
  LoopShared shared;

  std::thread loop([&] {
    report.realtime = apply_realtime(options.realtime);
    if (report.realtime.refused()) {
      report.refused = true;
      shared.phase.store(kDone, std::memory_order_release);
      return;
    }
    report.stats->reset();  // touches every bin, after mlockall
    shared.phase.store(kRunning, std::memory_order_release);
    run_loop(options, payload, *report.stats, shared, report);
    shared.phase.store(kDone, std::memory_order_release);
  });

  // The calling thread reports; it never touches the loop's data until the loop is done.
  bool warned = false;
  const auto poll = std::chrono::milliseconds(50);
  std::chrono::steady_clock::time_point run_start{};
  double next_progress_s = options.progress_interval_s;
  for (int phase = shared.phase.load(std::memory_order_acquire); phase != kDone;
       phase = shared.phase.load(std::memory_order_acquire)) {
    std::this_thread::sleep_for(poll);
    if (phase == kRunning && !warned) {
      print_warnings(report, options.log);  // report.realtime is complete once kRunning is seen
      warned = true;
      run_start = std::chrono::steady_clock::now();
    }
    if (warned && options.log != nullptr && options.progress_interval_s > 0.0) {
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - run_start).count();
      if (elapsed >= next_progress_s && elapsed < options.duration_s) {
        std::fprintf(options.log, "jitter: %.0f/%.0f s, %llu cycles, wake max %.1f us, misses %llu\n", elapsed,
                     options.duration_s, static_cast<unsigned long long>(shared.cycles.load(std::memory_order_relaxed)),
                     us(shared.max_wake_ns.load(std::memory_order_relaxed)),
                     static_cast<unsigned long long>(shared.misses.load(std::memory_order_relaxed)));
        std::fflush(options.log);
        next_progress_s += options.progress_interval_s;
      }
    }
  }
  loop.join();
  if (!warned && !report.refused) {
    print_warnings(report, options.log);
  }
  return report;
}

std::string format_jitter_text(const JitterReport& report, const JitterOptions& options) {
  std::ostringstream o;
  char line[256];
  std::snprintf(line, sizeof line, "dualarm jitter: period %.1f us, %.1f s requested, payload %s\n",
                us(options.period_ns), options.duration_s, options.payload_name.c_str());
  o << line;
  o << "kernel: " << kernel_description() << (kernel_is_preempt_rt() ? " (PREEMPT_RT)" : " (not PREEMPT_RT)") << "\n";
  o << "real-time set-up (policy " << to_string(report.realtime.policy) << "):\n";
  for (const StepResult& s : report.realtime.steps) {
    std::snprintf(line, sizeof line, "  %-16s %-8s %s\n", to_string(s.step), to_string(s.status), s.detail.c_str());
    o << line;
  }
  if (report.refused) {
    o << "refused: " << report.realtime.first_failure() << "\n";
    return o.str();
  }
  const TimingStats& st = *report.stats;
  std::snprintf(line, sizeof line, "cycles: %llu in %.3f s%s\n", static_cast<unsigned long long>(report.cycles),
                report.elapsed_s, report.stopped_early ? " (stopped early)" : "");
  o << line;
  std::snprintf(line, sizeof line,
                "wake latency [us]: p50 %.0f  p99 %.0f  p99.9 %.0f  max %.1f  (min %.1f, mean %.1f, >%d us: %llu)\n",
                pct(st.wake, 50), pct(st.wake, 99), pct(st.wake, 99.9), us(st.wake.max_ns()), us(st.wake.min_ns()),
                st.wake.mean_ns() / kNsPerUs, LatencyHistogram::kBins,
                static_cast<unsigned long long>(st.wake.overflows()));
  o << line;
  std::snprintf(line, sizeof line, "compute      [us]: p50 %.0f  p99 %.0f  max %.1f  (mean %.1f)\n",
                pct(st.compute, 50), pct(st.compute, 99), us(st.compute.max_ns()), st.compute.mean_ns() / kNsPerUs);
  o << line;
  std::snprintf(line, sizeof line, "period       [us]: min %.1f  max %.1f  (mean %.1f)\n", us(st.period.min_ns()),
                us(st.period.max_ns()), st.period.mean_ns() / kNsPerUs);
  o << line;
  std::snprintf(line, sizeof line,
                "misses: %llu (deadlines skipped %llu, cycles finished after the next deadline %llu)\n",
                static_cast<unsigned long long>(st.misses), static_cast<unsigned long long>(report.skipped),
                static_cast<unsigned long long>(st.late));
  o << line;
  o << "(percentile = upper edge of its 1 us bin, capped at the exact max; min/max/mean exact)\n";
  return o.str();
}

std::string format_jitter_json(const JitterReport& report, const JitterOptions& options, bool with_histogram) {
  using nlohmann::json;
  json j;
  j["tool"] = "dualarm jitter";
  j["kernel"] = kernel_description();
  j["preempt_rt"] = kernel_is_preempt_rt();
  j["config"] = {{"period_us", us(options.period_ns)},
                 {"duration_s", options.duration_s},
                 {"payload", options.payload_name},
                 {"priority", options.realtime.priority},
                 {"cpu", options.realtime.cpu},
                 {"policy", to_string(options.realtime.policy)},
                 {"lock_memory", options.realtime.lock_memory},
                 {"prefault_stack_bytes", options.realtime.prefault_stack_bytes},
                 {"cpu_dma_latency_us", options.realtime.cpu_dma_latency_us}};
  json steps = json::array();
  for (const StepResult& s : report.realtime.steps) {
    steps.push_back(
        {{"step", to_string(s.step)}, {"status", to_string(s.status)}, {"errno", s.error}, {"detail", s.detail}});
  }
  j["realtime"] = steps;
  j["refused"] = report.refused;
  if (report.refused) {
    j["reason"] = report.realtime.first_failure();
    return j.dump(2);
  }
  const TimingStats& st = *report.stats;
  j["stopped_early"] = report.stopped_early;
  j["cycles"] = report.cycles;
  j["elapsed_s"] = report.elapsed_s;
  j["misses"] = st.misses;
  j["skipped"] = report.skipped;
  j["late"] = st.late;
  j["wake_latency_us"] = {{"p50", pct(st.wake, 50)},         {"p99", pct(st.wake, 99)},
                          {"p99_9", pct(st.wake, 99.9)},     {"max", us(st.wake.max_ns())},
                          {"min", us(st.wake.min_ns())},     {"mean", st.wake.mean_ns() / kNsPerUs},
                          {"overflows", st.wake.overflows()}};
  j["compute_us"] = {{"p50", pct(st.compute, 50)},
                     {"p99", pct(st.compute, 99)},
                     {"max", us(st.compute.max_ns())},
                     {"min", us(st.compute.min_ns())},
                     {"mean", st.compute.mean_ns() / kNsPerUs}};
  j["period_us"] = {
      {"min", us(st.period.min_ns())}, {"max", us(st.period.max_ns())}, {"mean", st.period.mean_ns() / kNsPerUs}};
  if (with_histogram) {
    const auto sparse = [](const LatencyHistogram& h) {
      json bins = json::array();
      for (int i = 0; i <= h.last_nonempty_bin(); ++i) {
        if (h.bin(i) != 0) {
          bins.push_back({i, h.bin(i)});
        }
      }
      return json{{"bin_width_us", 1}, {"bins", bins}, {"overflows", h.overflows()}, {"count", h.count()}};
    };
    j["histogram"] = {{"format", "[bin lower edge us, count], non-empty bins only"},
                      {"wake_latency", sparse(st.wake)},
                      {"compute", sparse(st.compute)}};
  }
  return j.dump(2);
}

}  // namespace dualarm::tools
