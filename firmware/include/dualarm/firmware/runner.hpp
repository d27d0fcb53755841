#pragma once
/// @file The two runners of the 500 Hz cycle. Every cycle of the program, on the robot and in the
/// simulator, runs through one of them: `run_lockstep` on a simulated clock (t = n * period, no
/// sleeping; as fast as the host allows, bit-for-bit deterministic), `run_realtime` against the
/// wall clock on absolute deadlines (PeriodicTimer), counting every missed deadline.
///
/// A runner calls `step(const CycleClock&)` once per period; `step` returns false to stop after
/// that cycle. The step is the caller's: a phase's step() plus whatever the caller does around
/// it (a simulator's world, a script, statistics). On the real-time runner it must be real-time
/// safe (no allocation, no locks, no exceptions, no blocking calls): the tests in tests/rt hold
/// the runners' own code to that.

#include <dualarm/firmware/cycle_core.hpp>
#include <dualarm/firmware/telemetry.hpp>
#include <dualarm/firmware/timing.hpp>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <thread>

namespace dualarm::firmware {

struct LockstepRunOptions {
  double period_s = 0.002;  ///< [s], > 0
  std::uint64_t max_cycles = std::numeric_limits<std::uint64_t>::max();
  /// With a ring: before each cycle the runner (never the cycle) waits while it is full, so a
  /// lockstep log is complete and deterministic.
  const TelemetryRing* ring = nullptr;
};

/// Runs `step` on a simulated clock: cycle n at t = n * period_s (wake latency 0, period exact).
/// @return the number of cycles run (the one that returned false included).
template <typename Step>
std::uint64_t run_lockstep(const LockstepRunOptions& o, Step&& step) {
  CycleClock clock;
  clock.period_us = o.period_s * 1e6;
  const auto period_ns = static_cast<std::int64_t>(std::llround(o.period_s * 1e9));
  std::uint64_t n = 0;
  while (n < o.max_cycles) {
    while (o.ring != nullptr && o.ring->size() >= TelemetryRing::capacity()) std::this_thread::yield();
    clock.n = n;
    clock.t_s = static_cast<double>(n) * o.period_s;
    clock.t_ns = static_cast<std::int64_t>(n) * period_ns;
    ++n;
    if (!step(static_cast<const CycleClock&>(clock))) break;
  }
  return n;
}

struct RealtimeRunOptions {
  double period_s = 0.002;  ///< [s], > 0
  std::uint64_t max_cycles = std::numeric_limits<std::uint64_t>::max();
  /// Checked after every wake, before the step: set (by a signal handler) to stop cleanly.
  const std::atomic<bool>* stop = nullptr;
};

/// Runs `step` against the wall clock on the calling thread (which the caller has set up for real
/// time, apply_realtime()). Cycle n serves the n-th deadline: clock.t_ns = deadline - start, the
/// wake latency, the period since the previous wake and the deadlines skipped before it. Into
/// `stats`: wake latency, period (first wake excluded), misses (skipped deadlines and late
/// cycles) and late (cycles that finished after the next deadline). Nothing is skipped silently.
/// @return the number of cycles run. @note Real-time safe itself (the PeriodicTimer and the
/// histograms are preallocated).
template <typename Step>
std::uint64_t run_realtime(const RealtimeRunOptions& o, TimingStats& stats, Step&& step) {
  PeriodicTimer timer(static_cast<std::int64_t>(std::llround(o.period_s * 1e9)));
  std::uint64_t n = 0;
  timer.start();
  CycleClock clock;
  while (n < o.max_cycles) {
    const CycleTiming t = timer.wait_next();
    if (o.stop != nullptr && o.stop->load(std::memory_order_acquire)) break;
    stats.wake.add(t.wake_latency_ns);
    if (n > 0) stats.period.add(t.period_ns);
    stats.misses += t.missed;
    clock.n = n;
    clock.t_ns = t.deadline_ns - timer.start_ns();
    clock.t_s = static_cast<double>(clock.t_ns) * 1e-9;
    clock.wake_latency_us = static_cast<double>(t.wake_latency_ns) * 1e-3;
    clock.period_us = static_cast<double>(t.period_ns) * 1e-3;
    clock.missed = t.missed;
    const bool go = step(static_cast<const CycleClock&>(clock));
    // A cycle that finishes after the next deadline missed its own: count it (the skipped
    // deadlines above are counted separately, both go into misses).
    if (monotonic_now_ns() - t.deadline_ns > timer.period_ns()) {
      ++stats.late;
      ++stats.misses;
    }
    ++n;
    if (!go) break;
  }
  return n;
}

}  // namespace dualarm::firmware
