#pragma once
/// @file Real-time set-up of the calling thread and process: memory locking, stack prefaulting,
/// the CPU wake-up latency request, SCHED_FIFO and CPU affinity. Start-up only, never on the
/// cycle: these functions allocate (the report's strings) and make system calls.
///
/// Each step returns its own status, like realtime_tools' lock_memory() / configure_sched_fifo()
/// / set_thread_affinity(); apply_realtime() runs the requested steps in a fixed order and
/// collects one entry per step. The policy says what a failure means: with kWarn it is a
/// warning and the caller carries on (a development box without privileges); with kEnforce it is
/// a refusal and the caller must not run the loop (the target), like libfranka's
/// RealtimeConfig::kEnforce / kIgnore.

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace dualarm::firmware {

/// What a failed real-time step means to the caller.
enum class RealtimePolicy {
  kWarn,     ///< report the failure as a warning; the caller continues
  kEnforce,  ///< a failure is a refusal; the caller exits non-zero with the reason
};

/// The set-up steps, in the order apply_realtime() runs them.
enum class RealtimeStep {
  kLockMemory,     ///< mlockall(MCL_CURRENT | MCL_FUTURE), process-wide
  kPrefaultStack,  ///< touch a stack region of the calling thread so it is resident
  kCpuDmaLatency,  ///< hold /dev/cpu_dma_latency at a target (keeps CPUs out of deep C-states)
  kSchedFifo,      ///< SCHED_FIFO at a priority for the calling thread
  kCpuAffinity,    ///< pin the calling thread to one CPU
};

/// Outcome of one step.
enum class StepStatus { kOk, kFailed, kSkipped };

/// One entry of the report.
struct StepResult {
  RealtimeStep step = RealtimeStep::kLockMemory;
  StepStatus status = StepStatus::kSkipped;
  int error = 0;       ///< errno (or the pthread return code) when kFailed, else 0
  std::string detail;  ///< human-readable: what was asked, and the errno text on failure
};

/// What to set up. A step whose field is at its "off" value is reported as kSkipped.
struct RealtimeRequest {
  RealtimePolicy policy = RealtimePolicy::kWarn;
  bool lock_memory = true;                        ///< mlockall(MCL_CURRENT | MCL_FUTURE)
  std::size_t prefault_stack_bytes = 256 * 1024;  ///< [bytes] of stack to touch; 0 = skip
  int cpu_dma_latency_us = -1;                    ///< [us] PM QoS target; -1 = skip
  int priority = 0;                               ///< SCHED_FIFO priority [1, 99]; 0 = skip
  int cpu = -1;                                   ///< CPU index to pin to; -1 = skip
};

/// Keeps /dev/cpu_dma_latency open: the kernel honours the latency target only while the file
/// descriptor is open. Move-only; closes on destruction.
class CpuDmaLatencyHold {
 public:
  CpuDmaLatencyHold() noexcept = default;
  explicit CpuDmaLatencyHold(int fd) noexcept : fd_(fd) {}
  CpuDmaLatencyHold(CpuDmaLatencyHold&& other) noexcept;
  CpuDmaLatencyHold& operator=(CpuDmaLatencyHold&& other) noexcept;
  CpuDmaLatencyHold(const CpuDmaLatencyHold&) = delete;
  CpuDmaLatencyHold& operator=(const CpuDmaLatencyHold&) = delete;
  ~CpuDmaLatencyHold();
  /// @return true while a latency target is held.
  [[nodiscard]] bool held() const noexcept { return fd_ >= 0; }
  void release() noexcept;

 private:
  int fd_ = -1;
};

/// The result of apply_realtime(): one entry per step, in order.
struct RealtimeReport {
  RealtimePolicy policy = RealtimePolicy::kWarn;
  std::vector<StepResult> steps;
  CpuDmaLatencyHold dma_latency;  ///< held for as long as the report lives

  /// @return true if any step failed.
  [[nodiscard]] bool any_failed() const noexcept;
  /// @return true if the policy is kEnforce and a step failed: the caller must not run the loop.
  [[nodiscard]] bool refused() const noexcept;
  /// @return the first failure as one line ("sched_fifo: Operation not permitted (priority 80)"),
  /// or an empty string if nothing failed.
  [[nodiscard]] std::string first_failure() const;
};

/// @return the step's short name, e.g. "sched_fifo".
[[nodiscard]] const char* to_string(RealtimeStep step) noexcept;
/// @return "ok", "failed" or "skipped".
[[nodiscard]] const char* to_string(StepStatus status) noexcept;
/// @return "warn" or "enforce".
[[nodiscard]] const char* to_string(RealtimePolicy policy) noexcept;

/// mlockall(MCL_CURRENT | MCL_FUTURE): every current and future page of the process stays
/// resident, so the cycle never takes a major page fault. Process-wide.
[[nodiscard]] StepResult lock_memory();

/// Touches `bytes` of the calling thread's stack below the current frame (one volatile write per
/// page) so the region is resident before the loop. Precondition: `bytes` is well below the
/// thread's stack size (a std::thread gets RLIMIT_STACK, 8 MiB by default).
[[nodiscard]] StepResult prefault_stack(std::size_t bytes);

/// Opens /dev/cpu_dma_latency and writes `latency_us` [us]; the target holds while `hold` keeps
/// the descriptor open (cyclictest does the same unless given --default-system).
[[nodiscard]] StepResult request_cpu_dma_latency(int latency_us, CpuDmaLatencyHold& hold);

/// SCHED_FIFO at `priority` for the calling thread (pthread_setschedparam).
/// Precondition: none; an out-of-range priority is reported as a failure (EINVAL).
[[nodiscard]] StepResult configure_sched_fifo(int priority);

/// Pins the calling thread to CPU `cpu` (pthread_setaffinity_np). A CPU that does not exist or
/// is not allowed is reported as a failure (EINVAL).
[[nodiscard]] StepResult set_thread_affinity(int cpu);

/// Runs the requested steps in RealtimeStep order on the calling thread; the per-thread steps
/// (stack, SCHED_FIFO, affinity) apply to the calling thread only. Never throws on a failed
/// step: with kWarn every step is attempted; with kEnforce the steps after the first failure
/// are reported as kSkipped ("not attempted"). Start-up only (allocates).
/// @return one entry per step, always RealtimeStep's five entries in order.
[[nodiscard]] RealtimeReport apply_realtime(const RealtimeRequest& request);

/// The cycle thread: starts a thread, applies `request` on it (apply_realtime), calls
/// `body(report)` there and joins it. The report (and the /dev/cpu_dma_latency hold in it) lives
/// until `body` returns. An exception thrown by `body` is rethrown on the calling thread.
/// Start-up only (creates a thread); what `body` runs is the caller's.
void run_on_cycle_thread(const RealtimeRequest& request, const std::function<void(const RealtimeReport&)>& body);

}  // namespace dualarm::firmware
