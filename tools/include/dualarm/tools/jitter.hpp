#pragma once
/// @file The jitter measurement behind `dualarm jitter`: a periodic loop against the wall clock on
/// a dedicated thread with the real-time set-up applied to that thread, calling a payload each
/// cycle and measuring wake latency, compute time and period into histograms.

#include <dualarm/sim/payload.hpp>
#include <dualarm/firmware/realtime.hpp>
#include <dualarm/firmware/timing.hpp>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

namespace dualarm::tools {

/// What run_jitter() does. Validate with validate_jitter_options() first.
struct JitterOptions {
  std::int64_t period_ns = 2'000'000;  ///< [ns] cycle period, > 0
  double duration_s = 10.0;            ///< [s] run length, > 0
  firmware::RealtimeRequest realtime;  ///< applied on the loop thread before the first cycle
  std::string payload_name = "idle";   ///< for the report only
  std::FILE* log = nullptr;            ///< warnings and progress go here (stderr); null = silent
  double progress_interval_s = 1.0;    ///< [s] between progress lines; <= 0 = no progress
  /// Set to true (e.g. from a SIGINT handler) to stop the loop early; may be null.
  const std::atomic<bool>* stop = nullptr;
};

/// @return an empty string if the options are usable, else a one-line reason naming the field.
[[nodiscard]] std::string validate_jitter_options(const JitterOptions& options);

/// The outcome of a run.
struct JitterReport {
  firmware::RealtimeReport realtime;             ///< the set-up done on the loop thread
  bool refused = false;                          ///< the set-up failed under kEnforce: no cycle ran
  bool stopped_early = false;                    ///< JitterOptions::stop was raised
  std::uint64_t cycles = 0;                      ///< wakes measured
  std::uint64_t skipped = 0;                     ///< deadlines skipped by the timer; cycles + skipped =
                                                 ///< deadlines run (stats->misses = skipped + stats->late)
  double elapsed_s = 0.0;                        ///< [s] from the timer's start to the last wake
  std::unique_ptr<firmware::TimingStats> stats;  ///< always non-null after run_jitter()
};

/// Runs the loop: starts a thread, applies `options.realtime` on it, then for duration_s:
/// wait_next(), run the payload, record wake latency, compute time and period, all without
/// allocation. The calling thread prints warnings and progress to `options.log` and joins.
/// Start-up allocates (the stats, the thread); the loop does not.
/// Precondition: validate_jitter_options(options) is empty.
/// @throws std::system_error if the thread cannot be started.
[[nodiscard]] JitterReport run_jitter(const JitterOptions& options, sim::CyclePayload& payload);

/// A payload that does nothing (`--payload idle`).
class IdlePayload final : public sim::CyclePayload {
 public:
  /// @note Real-time safe: no allocation, no locks, no throw.
  void run_once() noexcept override {}
};

/// @return the report as human-readable text (several lines, each ending in '\n').
[[nodiscard]] std::string format_jitter_text(const JitterReport& report, const JitterOptions& options);

/// @return the report as a JSON object: config, realtime, cycles, misses, wake_latency_us,
/// compute_us, period_us and (if `with_histogram`) the non-empty wake-latency bins.
[[nodiscard]] std::string format_jitter_json(const JitterReport& report, const JitterOptions& options,
                                             bool with_histogram);

}  // namespace dualarm::tools
